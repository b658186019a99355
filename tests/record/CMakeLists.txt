# Recording format: byte layout, writer policy and errors, recovery of cut
# and damaged files, SIGKILL durability, CSV and HDF5 exports, the time-order
# check analyses share.
find_package(HDF5 REQUIRED COMPONENTS C)
imulab_add_test(test_record
  SOURCES test_format.cpp test_recovery.cpp test_writer.cpp test_export.cpp test_rotation.cpp test_time_order.cpp
  LIBS imulab_record HDF5::HDF5 LABELS unit)
imulab_add_test(test_record_durability
  SOURCES test_durability.cpp
  LIBS imulab_record imulab_sim imulab_adxl345 imulab_hmc5883l imulab_itg3200 LABELS unit)
