imulab_add_test(test_wmm SOURCES test_wmm.cpp test_wmm_site.cpp LIBS imulab_wmm LABELS unit)
target_compile_definitions(test_wmm PRIVATE
  IMULAB_WMM_TEST_VALUES_FILE="${IMULAB_SHARED_DATA_DIR}/wmm/WMM2025_TEST_VALUES.txt")
imulab_add_test(test_physics SOURCES test_physics.cpp test_stick_config.cpp test_cli_specs.cpp LIBS imulab_sim LABELS unit)
imulab_add_test(test_stick SOURCES test_stick_truth.cpp test_thesis_orders.cpp
  LIBS imulab_sim imulab_adxl345 imulab_hmc5883l imulab_itg3200 LABELS unit)
