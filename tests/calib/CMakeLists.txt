imulab_add_test(test_calib_accel SOURCES test_accel_calibration.cpp test_accel_reference.cpp
  LIBS imulab_calib imulab_sim imulab_adxl345 LABELS unit)
imulab_add_test(test_calib_mag SOURCES test_mag_calibration.cpp
  LIBS imulab_calib imulab_sim imulab_hmc5883l LABELS unit data)
imulab_add_test(test_calib_files SOURCES test_calibration_file.cpp test_csv_import.cpp
  LIBS imulab_calib LABELS unit data)
imulab_add_test(test_calib_gyro SOURCES test_gyro_calibration.cpp
  LIBS imulab_calib imulab_sim imulab_itg3200 LABELS unit)
imulab_add_test(test_calib_recording SOURCES test_calib_recording.cpp
  LIBS imulab_calib_record imulab_record imulab_sim imulab_adxl345 imulab_hmc5883l imulab_itg3200 LABELS unit)
imulab_add_test(test_calibrate_cli SOURCES test_calibrate_cli.cpp
  LIBS imulab_test_run imulab_calib imulab_record imulab_sim imulab_adxl345 imulab_hmc5883l imulab_itg3200
       nlohmann_json::nlohmann_json LABELS e2e)
add_dependencies(test_calibrate_cli imulab)
imulab_add_test(test_calibrate_csv_cli SOURCES test_calibrate_csv_cli.cpp
  LIBS imulab_test_run imulab_calib nlohmann_json::nlohmann_json LABELS e2e data)
add_dependencies(test_calibrate_csv_cli imulab)
