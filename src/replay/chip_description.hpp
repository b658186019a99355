// The chips of a recording's header (record::ChipInfo), read off the stick
// as it stands: part and ID registers from the probe, scales and output
// rates from the drivers, and every configuration register as read back
// from the bus — what `imulab record` writes and what a replay serves
// (driver_setup in replay_bus.hpp rebuilds the drivers' configuration
// from these snapshots). One function for both, so they cannot drift.
#pragma once

#include <vector>

#include "bus/i2c_bus.hpp"
#include "devices/probe/probe.hpp"
#include "devices/stick/sensor_stick.hpp"
#include "record/recording.hpp"

namespace imulab::replay {

// One ChipInfo per usable chip (verdict genuine or clone, driver open).
// Reading the HMC5883L's MR locks its data registers until all six are read
// (datasheet p.16): the snapshot reads them after MR, as the driver's own
// read-back does, or a set not ready yet would stay locked out for good.
std::vector<record::ChipInfo> describe_chips(bus::I2cBus& bus, const devices::ProbeReport& probe,
                                             devices::SensorStick& stick);

}  // namespace imulab::replay
