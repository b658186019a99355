# The program run_command puts between a test and the program it runs, to
# measure that program's own peak memory (measure_child.cpp says why). An
# instrument, so built without the sanitizers of a sanitized build: their
# runtime would add its own pages to every measurement.
add_executable(imulab_test_measure measure_child.cpp)
target_compile_options(imulab_test_measure PRIVATE -fno-sanitize=all)
target_link_options(imulab_test_measure PRIVATE -fno-sanitize=all)

add_library(imulab_test_run STATIC run_command.cpp)
target_compile_definitions(imulab_test_run PRIVATE IMULAB_BINARY_DIR="${PROJECT_BINARY_DIR}"
  IMULAB_TEST_MEASURE_PATH="$<TARGET_FILE:imulab_test_measure>")
target_include_directories(imulab_test_run PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
add_dependencies(imulab_test_run imulab_test_measure)

# A child of known peak memory for test_run_command (unsanitized too: the
# test bounds its peak at 16 MiB above what it touches).
add_executable(imulab_test_touch_memory touch_memory.cpp)
target_compile_options(imulab_test_touch_memory PRIVATE -fno-sanitize=all)
target_link_options(imulab_test_touch_memory PRIVATE -fno-sanitize=all)
imulab_add_test(test_run_command SOURCES test_run_command.cpp LIBS imulab_test_run LABELS e2e)
target_compile_definitions(test_run_command PRIVATE
  IMULAB_TEST_TOUCH_MEMORY_PATH="$<TARGET_FILE:imulab_test_touch_memory>")
add_dependencies(test_run_command imulab_test_touch_memory)

imulab_add_test(test_cli SOURCES test_cli.cpp LIBS imulab_test_run imulab_core nlohmann_json::nlohmann_json LABELS e2e)
add_dependencies(test_cli imulab)

imulab_add_test(test_record_rotation SOURCES test_record_rotation.cpp
  LIBS imulab_test_run imulab_record LABELS e2e)
add_dependencies(test_record_rotation imulab)

imulab_add_test(test_bad_inputs SOURCES test_bad_inputs.cpp LIBS imulab_test_run imulab_record nlohmann_json::nlohmann_json LABELS e2e)
add_dependencies(test_bad_inputs imulab)
