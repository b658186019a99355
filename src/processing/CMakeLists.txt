# The one processing path for live and replayed samples: calibration
# (src/calib's file sections) then estimation (src/estimation), and the
# text/JSON form of its output (README.md here).
add_library(imulab_processing STATIC processor.cpp output.cpp)
target_link_libraries(imulab_processing
  PUBLIC imulab_core imulab_estimation imulab_calib imulab_fusion nlohmann_json::nlohmann_json
  PRIVATE fmt::fmt)
