add_library(imulab_core STATIC number_list.cpp result.cpp text_file.cpp time.cpp)
target_include_directories(imulab_core PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(imulab_core PUBLIC Eigen3::Eigen)

# The TOML reader shared by the calibration files and the emulator's configuration.
add_library(imulab_toml STATIC toml_reader.cpp)
target_link_libraries(imulab_toml PUBLIC imulab_core PkgConfig::TOMLPP)
