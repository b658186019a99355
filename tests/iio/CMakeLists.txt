imulab_add_test(test_iio SOURCES test_iio.cpp LIBS imulab_iio imulab_stick imulab_sim LABELS unit)
