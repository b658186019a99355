# The kernel side of /dev/i2c-1 (i2c-dev + SMBus emulation + the bcm2835
# controller's limits) over any I2cBus: a library of its own so the tests
# exercise it in-process, without LD_PRELOAD.
add_library(imulab_i2cdev_emulation STATIC emulated_i2c_dev.cpp)
target_link_libraries(imulab_i2cdev_emulation PUBLIC imulab_bus)

# LD_PRELOAD=libimulab_preload.so PROGRAM: PROGRAM finds the emulated sensor
# stick on /dev/i2c-1. Only the interposed libc symbols are exported
# (exports.map); everything it links stays inside.
add_library(imulab_preload SHARED preload.cpp)
target_link_libraries(imulab_preload PRIVATE imulab_i2cdev_emulation imulab_sim ${CMAKE_DL_LIBS})
target_link_options(imulab_preload PRIVATE
  "LINKER:--version-script=${CMAKE_CURRENT_SOURCE_DIR}/exports.map"
  "LINKER:--no-undefined")
set_target_properties(imulab_preload PROPERTIES
  LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/exports.map
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
install(TARGETS imulab_preload LIBRARY DESTINATION lib/imulab)

# find_preload_library() / run_emulated() for `imulab emulate`.
add_library(imulab_launcher STATIC launcher.cpp launcher.hpp)
target_link_libraries(imulab_launcher PUBLIC imulab_core)
target_compile_definitions(imulab_launcher PRIVATE IMULAB_PRELOAD_BUILD_PATH="$<TARGET_FILE:imulab_preload>"
  IMULAB_SANITIZER_RUNTIME="${IMULAB_SANITIZER_RUNTIME}")  # empty unless sanitized (cmake/Sanitizers.cmake)
# Whoever links the launcher needs the library it launches.
add_dependencies(imulab_launcher imulab_preload)
