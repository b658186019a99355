#include "iio/auto_bus.hpp"

#include <cerrno>

namespace imulab::iio {

std::vector<std::string> default_adapters(int count) {
  std::vector<std::string> out;
  for (int i = 0; i < count; ++i) out.push_back("/dev/i2c-" + std::to_string(i));
  return out;
}

namespace {
int chips_found(const devices::ProbeReport& r) {
  int n = 0;
  for (const auto& c : r.chips)
    if (c.verdict == devices::Verdict::Genuine || c.verdict == devices::Verdict::Clone) ++n;
  return n;
}
}  // namespace

Result<AutoBus> find_stick_bus(const std::vector<std::string>& adapters, const AdapterOpener& open) {
  AutoBus best;
  int best_n = 0;
  int existing = 0, refused = 0;
  for (const auto& name : adapters) {
    auto bus = open(name);
    if (!bus.ok()) {
      if (bus.error().errno_value == ENOENT) continue;  // no such adapter: not worth a line
      ++existing;
      if (bus.error().errno_value == EACCES || bus.error().errno_value == EPERM) ++refused;
      best.tried.push_back(name + ": " + bus.error().to_string());
      continue;
    }
    ++existing;
    devices::ProbeReport report = devices::probe_sensor_stick(*bus.value());
    const int n = chips_found(report);
    best.tried.push_back(name + ": " + std::to_string(n) + " of the stick's 3 chips");
    if (n > best_n) {
      best_n = n;
      best.bus = std::move(bus).value();
      best.probe = std::move(report);
      if (n == 3) break;  // the whole stick: look no further
    }
  }
  if (best_n == 0) {
    std::string range = adapters.empty() ? std::string("(none)")
                                         : adapters.front() + (adapters.size() > 1 ? ".." + adapters.back() : "");
    std::string msg = "no chips found on " + range + " (" + std::to_string(existing) + " adapters present";
    if (refused > 0) msg += ", " + std::to_string(refused) + " refused: permissions? add the user to group i2c";
    else msg += "; permissions? is I2C enabled (dtparam=i2c_arm=on)?";
    msg += ")";
    for (const auto& t : best.tried) msg += "; " + t;
    Error e = make_error(ErrorKind::Nack, msg);
    e.device = "--bus auto";
    return e;
  }
  return best;
}

}  // namespace imulab::iio
