imulab_add_test(test_iio SOURCES test_iio.cpp LIBS imulab_iio imulab_stick imulab_sim LABELS unit)
imulab_add_test(test_auto_bus SOURCES test_auto_bus.cpp LIBS imulab_auto_bus imulab_sim LABELS unit)
# imulab record/run --bus iio on the constructed tree (the binary, end to end).
imulab_add_test(test_iio_record SOURCES test_iio_record.cpp
  LIBS imulab_test_run imulab_record imulab_stick imulab_sim nlohmann_json::nlohmann_json LABELS e2e)
add_dependencies(test_iio_record imulab)
