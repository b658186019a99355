# The kernel-side semantics in-process (no LD_PRELOAD).
imulab_add_test(test_i2cdev_emulation SOURCES test_i2cdev_emulation.cpp LIBS imulab_i2cdev_emulation LABELS unit)

# Runs under LD_PRELOAD, started by test_preload; not a test of its own.
add_executable(preload_probe preload_probe.cpp)
target_link_libraries(preload_probe PRIVATE imulab_sim imulab_i2cdev_emulation GTest::gtest GTest::gtest_main)

# Calls the launcher API from wherever test_launcher copies it.
add_executable(preload_launcher_helper launcher_helper.cpp)
target_link_libraries(preload_launcher_helper PRIVATE imulab_launcher)

set(preload_paths
  IMULAB_PRELOAD_LIB_PATH="$<TARGET_FILE:imulab_preload>"
  IMULAB_PRELOAD_PROBE_PATH="$<TARGET_FILE:preload_probe>"
  IMULAB_LAUNCHER_HELPER_PATH="$<TARGET_FILE:preload_launcher_helper>"
  IMULAB_SANITIZER_RUNTIME="${IMULAB_SANITIZER_RUNTIME}")

# Unmodified i2c-tools and the Linux backend under the preload.
imulab_add_test(test_preload SOURCES test_preload_tools.cpp LIBS imulab_core LABELS e2e)
target_compile_definitions(test_preload PRIVATE ${preload_paths})
add_dependencies(test_preload imulab_preload preload_probe)

imulab_add_test(test_launcher SOURCES test_launcher.cpp LIBS imulab_core LABELS e2e)
target_compile_definitions(test_launcher PRIVATE ${preload_paths})
add_dependencies(test_launcher imulab_preload preload_launcher_helper)
