# Regression tests for what the fuzz harnesses (fuzz/) found: each input
# that crashed a harness, fed to the same parser in the normal suite.
imulab_add_test(test_fuzz_regressions SOURCES test_fuzz_regressions.cpp
  LIBS imulab_calib imulab_sim imulab_fusion imulab_eval imulab_record LABELS unit)
