// --bus auto: the adapter the sensor stick is on. Each /dev/i2c-N in turn
// is opened and probed with the same probe as `imulab probe` (the known
// addresses and their ID registers, devices/probe); the adapter where most
// of the stick's chips answer with a genuine or known-clone ID wins, the
// lowest number on a tie. No emulator fallback: auto means hardware.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "bus/i2c_bus.hpp"
#include "core/result.hpp"
#include "devices/probe/probe.hpp"

namespace imulab::iio {

// /dev/i2c-0 .. /dev/i2c-(count-1).
std::vector<std::string> default_adapters(int count = 32);

struct AutoBus {
  std::unique_ptr<bus::I2cBus> bus;
  devices::ProbeReport probe;
  std::vector<std::string> tried;  // one line per adapter: opened? how many chips?
};

// `open` opens one adapter (bus::LinuxI2cDev::open on hardware; tests give
// an emulated bus for one name). Fails when no adapter has any of the
// chips, saying which were tried and why (missing, permission, no chips).
using AdapterOpener = std::function<Result<std::unique_ptr<bus::I2cBus>>(const std::string&)>;
Result<AutoBus> find_stick_bus(const std::vector<std::string>& adapters, const AdapterOpener& open);

}  // namespace imulab::iio
