# Calibration: the thesis's methods (six-position offsets, min/max iron)
# and the product's (least-squares pose fits, ellipsoid fit, gyro bias vs
# temperature), rest detection, calibration files (TOML) and CSV import.
# Depends on core (Eigen, toml++) and, for the gyroscope's rest detection
# and temperature polynomial, on estimation.
add_library(imulab_calib STATIC
  accel_calibration.cpp
  calibration_file.cpp
  csv_import.cpp
  gyro_calibration.cpp
  least_squares.cpp
  mag_calibration.cpp)

target_link_libraries(imulab_calib PUBLIC imulab_core imulab_estimation PRIVATE imulab_toml fmt::fmt)

# Calibration inputs from a recording (imulab record): the record format,
# and the emulator's scenario for an emulated recording's site.
add_library(imulab_calib_record STATIC recording_import.cpp)
target_link_libraries(imulab_calib_record PUBLIC imulab_calib PRIVATE imulab_record imulab_sim fmt::fmt)
