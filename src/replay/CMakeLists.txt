# Replay of a recording through the drivers: the recording's chips on an
# emulated bus serving the recorded counts (the chip emulators with a
# SampleSource), re-acquired by runtime::Acquisition in virtual time.
# Depends on: imulab_runtime (and the drivers through it), imulab_record
# (the header and sample types), the four chip emulators.
add_library(imulab_replay STATIC replay.cpp replay_bus.cpp chip_description.cpp)
target_link_libraries(imulab_replay
  PUBLIC imulab_runtime imulab_record imulab_emulator
  PRIVATE imulab_emulator_adxl345 imulab_emulator_hmc5883l imulab_emulator_qmc5883l imulab_emulator_itg3200)
