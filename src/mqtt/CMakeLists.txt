# MQTT streaming (PAYLOAD.md): the payload codec (JSON and binary), the
# mqtt:// URL, and a publisher/subscriber over libmosquitto (Debian's
# libmosquitto-dev). The binary sample reuses the recording's sample record
# (src/record codec), so a subscriber writes exactly what a recorder would.
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(MOSQUITTO REQUIRED IMPORTED_TARGET libmosquitto)
add_library(imulab_mqtt STATIC payload.cpp client.cpp stream.cpp)
target_link_libraries(imulab_mqtt
  PUBLIC imulab_core imulab_record imulab_processing
  PRIVATE PkgConfig::MOSQUITTO nlohmann_json::nlohmann_json Threads::Threads)
