add_library(imulab_iio STATIC iio.cpp)
target_link_libraries(imulab_iio PUBLIC imulab_core)
