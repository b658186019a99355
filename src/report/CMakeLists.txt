# Reports as data (document.hpp) rendered to self-contained HTML with the
# bundled web/src/report figures, to JSON and to CSV tables.
add_library(imulab_report STATIC document.cpp)
target_link_libraries(imulab_report PUBLIC imulab_core nlohmann_json::nlohmann_json PRIVATE imulab_web_assets fmt::fmt)
