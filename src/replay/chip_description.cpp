#include "replay/chip_description.hpp"

#include <array>
#include <cstdio>

#include "bus/register_io.hpp"
#include "core/units.hpp"

namespace imulab::replay {
namespace {

// The chip's registers first..last as they stand (unreadable ones left out).
std::vector<std::pair<uint8_t, uint8_t>> snapshot(bus::I2cBus& bus, uint16_t address, uint8_t first, uint8_t last) {
  std::vector<std::pair<uint8_t, uint8_t>> out;
  bus::RegisterIo io(bus, address, "snapshot");
  for (unsigned r = first; r <= last; ++r) {
    auto v = io.read_u8(static_cast<uint8_t>(r));
    if (v) out.emplace_back(static_cast<uint8_t>(r), *v);
  }
  return out;
}

// The identification registers as read, in hex: "E5", "483433", "68".
std::string id_string(const devices::ProbedChip& c) {
  std::string s;
  for (const auto& r : c.id_registers)
    for (uint8_t b : r.bytes) {
      char h[4];
      std::snprintf(h, sizeof h, "%02X", b);
      s += h;
    }
  return s;
}

}  // namespace

std::vector<record::ChipInfo> describe_chips(bus::I2cBus& bus, const devices::ProbeReport& probe,
                                             devices::SensorStick& stick) {
  std::vector<record::ChipInfo> chips;
  for (const auto& c : probe.chips) {
    if (!c.address || (c.verdict != devices::Verdict::Genuine && c.verdict != devices::Verdict::Clone)) continue;
    record::ChipInfo info;
    info.part = c.found_part;
    info.chip_id = id_string(c);
    info.bus = bus.name();
    info.address = *c.address;
    if (c.role == "accelerometer" && stick.accel()) {
      info.sensor = record::SensorId::Accel;
      info.lsb_per_unit.fill(stick.accel()->lsb_per_g() / units::kStandardGravity_mps2);  // per m/s²
      info.output_rate_hz = 1.0 / to_seconds(stick.accel()->sample_period());
      info.registers = snapshot(bus, info.address, 0x1D, 0x39);  // THRESH_TAP .. FIFO_STATUS
    } else if (c.role == "magnetometer" && stick.hmc5883l()) {
      info.sensor = record::SensorId::Mag;
      info.lsb_per_unit.fill(stick.hmc5883l()->lsb_per_gauss() / units::kMicroteslaPerGauss);  // per µT
      info.output_rate_hz = devices::hmc5883l::output_rate_hz(stick.hmc5883l()->config().rate);
      info.registers = snapshot(bus, info.address, 0x00, 0x02);  // CRA, CRB, MR
      std::array<uint8_t, 6> release{};  // DXRA .. DYRB: unlock the data registers (see the header)
      (void)bus::RegisterIo(bus, info.address, "snapshot").read(0x03, release);
    } else if (c.role == "magnetometer" && stick.qmc5883l()) {
      info.sensor = record::SensorId::Mag;
      info.registers = snapshot(bus, info.address, 0x09, 0x0D);
    } else if (c.role == "gyroscope" && stick.gyro()) {
      info.sensor = record::SensorId::Gyro;
      info.lsb_per_unit.fill(devices::itg3200::kSensitivity_lsb_per_dps * units::kDegPerRad);  // per rad/s
      info.output_rate_hz = stick.gyro()->config().output_rate_hz();
      info.registers = snapshot(bus, info.address, 0x15, 0x17);
      for (auto r : snapshot(bus, info.address, 0x3E, 0x3E)) info.registers.push_back(r);
    } else {
      continue;
    }
    chips.push_back(std::move(info));
  }
  return chips;
}

}  // namespace imulab::replay
