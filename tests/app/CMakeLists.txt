add_library(imulab_test_run STATIC run_command.cpp)
target_compile_definitions(imulab_test_run PRIVATE IMULAB_BINARY_DIR="${PROJECT_BINARY_DIR}")
target_include_directories(imulab_test_run PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

imulab_add_test(test_cli SOURCES test_cli.cpp LIBS imulab_test_run imulab_core nlohmann_json::nlohmann_json LABELS e2e)
add_dependencies(test_cli imulab)

imulab_add_test(test_record_rotation SOURCES test_record_rotation.cpp
  LIBS imulab_test_run imulab_record LABELS e2e)
add_dependencies(test_record_rotation imulab)

imulab_add_test(test_bad_inputs SOURCES test_bad_inputs.cpp LIBS imulab_test_run imulab_record LABELS e2e)
add_dependencies(test_bad_inputs imulab)
