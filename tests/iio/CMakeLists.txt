imulab_add_test(test_iio SOURCES test_iio.cpp LIBS imulab_iio imulab_stick imulab_sim LABELS unit)
imulab_add_test(test_auto_bus SOURCES test_auto_bus.cpp LIBS imulab_auto_bus imulab_sim LABELS unit)
