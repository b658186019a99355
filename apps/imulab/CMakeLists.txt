add_executable(imulab main.cpp session.cpp cmd_probe.cpp cmd_read.cpp cmd_selftest.cpp cmd_angles.cpp cmd_record.cpp cmd_replay.cpp cmd_calibrate.cpp cmd_calibrate_live.cpp cmd_emulate.cpp cmd_eval.cpp cmd_allan.cpp cmd_study.cpp cmd_serve.cpp)
target_link_libraries(imulab PRIVATE imulab_sim imulab_mqtt imulab_probe imulab_stick imulab_launcher imulab_estimation imulab_runtime imulab_record imulab_calib imulab_processing imulab_replay imulab_calib_record imulab_fusion imulab_eval imulab_stats imulab_study imulab_serve imulab_iio imulab_auto_bus
                      CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt)
install(TARGETS imulab RUNTIME DESTINATION bin)
