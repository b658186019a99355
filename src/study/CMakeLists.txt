# imulab study (issue 6): the thesis's experiments on a virtual rig, recorded
# crash-safely, analysed with the corrected statistics into a report.
add_library(imulab_study STATIC plan.cpp acquire.cpp thesis.cpp experiment.cpp exp_calibration.cpp exp_accel.cpp
            exp_mag.cpp exp_gyro.cpp exp_noise.cpp study.cpp guided.cpp)
target_link_libraries(imulab_study
  PUBLIC imulab_core imulab_sim imulab_record imulab_report imulab_processing imulab_stats imulab_calib nlohmann_json::nlohmann_json
  PRIVATE imulab_probe imulab_stick imulab_runtime imulab_replay imulab_fusion imulab_estimation fmt::fmt)
