#include "calib/recording_import.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>

#include "core/units.hpp"
#include "record/codec.hpp"
#include "record/reader.hpp"
#include "record/time_order.hpp"
#include "sim/physics.hpp"
#include "sim/stick.hpp"
#include "sim/wmm/wmm.hpp"

namespace imulab::calib {

std::string chip_id_text(const std::string& part, const std::string& id_hex) {
  // The names are the datasheets' identification registers (the probe's).
  if (part == "ADXL345") return part + " DEVID=0x" + id_hex;
  if (part == "ITG-3200") return part + " WHO_AM_I=0x" + id_hex;
  if (part == "HMC5883L" && id_hex.size() % 2 == 0) {
    // Identification A..C hold ASCII "H43" (datasheet Table 17).
    std::string ascii;
    for (size_t i = 0; i < id_hex.size(); i += 2) {
      const int c = std::stoi(id_hex.substr(i, 2), nullptr, 16);
      if (!std::isprint(c)) return part + " ID=0x" + id_hex;
      ascii += static_cast<char>(c);
    }
    return part + " ID=" + ascii;
  }
  return part + " ID=0x" + id_hex;
}

bool is_recording_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::array<char, record::codec::kMagic.size()> head{};
  if (!in.read(head.data(), head.size())) return false;
  return std::equal(head.begin(), head.end(), record::codec::kMagic.begin(),
                    [](char a, uint8_t b) { return static_cast<uint8_t>(a) == b; });
}

Result<RecordingInputs> load_recording_inputs(const std::string& path) {
  IMULAB_TRY_ASSIGN(const auto reader, record::RecordingReader::open(path));
  RecordingInputs in;
  in.path = path;
  if (!reader.recovery().complete()) in.recovery = reader.recovery().to_string();
  const record::Header& h = reader.header();
  const auto id = [&h](record::SensorId s) {
    const record::ChipInfo* c = h.chip(s);
    return c == nullptr ? std::string() : chip_id_text(c->part, c->chip_id);
  };
  in.accel_chip_id = id(record::SensorId::Accel);
  in.mag_chip_id = id(record::SensorId::Mag);
  in.gyro_chip_id = id(record::SensorId::Gyro);
  // Each sensor's samples must come one after another in time: the rest
  // detection and the fits' time windows take them in file order, so time
  // going back or standing still (a broken or edited file) is refused with
  // the sample named (its index among that sensor's samples).
  std::array<record::TimeOrderCheck, 3> order{record::TimeOrderCheck(record::SensorId::Accel),
                                               record::TimeOrderCheck(record::SensorId::Mag),
                                               record::TimeOrderCheck(record::SensorId::Gyro)};
  for (const auto& r : reader.samples()) {
    Status in_order = order[record::sensor_index(r.sensor)].next(r.sample.t);
    if (!in_order) return std::move(in_order.error()).with_device(path);
  }
  std::vector<TimedVector> field, gravity;
  for (const auto& r : reader.samples()) {
    const double t_s = to_seconds(r.sample.t);
    switch (r.sensor) {
      case record::SensorId::Accel:
        if (r.sample.saturated()) {
          ++in.accel_saturated;
          break;
        }
        in.accel.push_back({t_s, r.sample.value});
        gravity.push_back({t_s, r.sample.value});
        break;
      case record::SensorId::Mag:
        if ((r.sample.flags & devices::kOverflow) || !r.sample.value.allFinite()) {
          ++in.mag_skipped;
        } else {
          in.mag_uT.push_back(r.sample.value);
          field.push_back({t_s, r.sample.value});
        }
        break;
      case record::SensorId::Gyro:
        if (r.sample.saturated()) {
          ++in.gyro_saturated;
        } else if (r.temperature_c) {
          in.gyro.push_back({t_s, r.sample.value, *r.temperature_c});
        } else {
          ++in.gyro_skipped;
        }
        break;
    }
  }
  // The gyro's rests must be rests of the board: what the other sensors saw.
  const auto by_time = [](const TimedVector& a, const TimedVector& b) { return a.t_s < b.t_s; };
  std::stable_sort(field.begin(), field.end(), by_time);
  std::stable_sort(gravity.begin(), gravity.end(), by_time);
  mark_motion(in.gyro, field, 1.0);
  mark_motion(in.gyro, gravity, 5.0);
  if (h.emulated && !h.scenario_toml.empty()) {
    IMULAB_TRY_ASSIGN(const sim::StickConfig scenario,
                      sim::parse_stick_config(h.scenario_toml, path + " (emulator scenario)"));
    const sim::Site& site = scenario.site;
    in.gravity_mps2 = sim::normal_gravity_mps2(site.latitude_deg, site.height_m);
    auto field = sim::WorldMagneticModel::wmm2025().field(
        {site.latitude_deg, site.longitude_deg, site.height_m / 1000.0}, site.decimal_year);
    if (field) {
      in.field_uT = field->total_nT / units::kNanoteslaPerMicrotesla;
      in.horizontal_field_uT = field->horizontal_nT / units::kNanoteslaPerMicrotesla;
    }
  }
  return in;
}

}  // namespace imulab::calib
