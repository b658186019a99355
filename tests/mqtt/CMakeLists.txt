imulab_add_test(test_mqtt_payload SOURCES test_payload.cpp LIBS imulab_mqtt LABELS unit)
# A real mosquitto broker on loopback (Debian's mosquitto, scripts/install-deps).
imulab_add_test(test_mqtt_e2e SOURCES test_mqtt_e2e.cpp LIBS imulab_record imulab_core nlohmann_json::nlohmann_json LABELS e2e)
add_dependencies(test_mqtt_e2e imulab)
