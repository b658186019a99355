add_library(imulab_iio STATIC iio.cpp)
target_link_libraries(imulab_iio PUBLIC imulab_core)
# --bus auto: probes each /dev/i2c-N with the stick's probe.
add_library(imulab_auto_bus STATIC auto_bus.cpp)
target_link_libraries(imulab_auto_bus PUBLIC imulab_probe imulab_bus)
