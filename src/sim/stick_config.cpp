// The emulator's configuration file: a small TOML table.
//
//   seed = 7
//   roll_deg = 0.0        # board attitude, see StickConfig
//   pitch_deg = 0.0
//   heading_deg = 0.0
//   accelerometer = true
//   magnetometer = "hmc5883l"   # "qmc5883l" (GY-85 clone at 0x0D) or "none"
//   gyroscope = true
//   accel_address = 0x53        # or 0x1D
//   gyro_address = 0x68         # or 0x69
//   ideal = false               # true: perfect sensors (no bias, scale, noise, iron)
//   [site]
//   latitude_deg = 40.412
//   longitude_deg = -1.106
//   height_m = 915
//   decimal_year = 2026.0
//   [errors]
//   hard_iron_uT = [-10.9, -5.3, 3.0]
//   vibration_mps2 = 0.0
//   accel_noise_scale = 1.0     # multiplies the default noise densities
//   mag_noise_scale = 1.0
//   gyro_noise_scale = 1.0
//   gyro_bias_dps = [1.0, -2.0, 0.5]   # fixed turn-on bias instead of a random draw
//   accel_mounting_deg = [0.0, 0.0, 0.0] # ADXL345 turned on the board (rotation vector, each ±10)
#include <cctype>
#include <cmath>
#include <sstream>

#include "core/number_list.hpp"
#include "core/text_file.hpp"
#include "core/toml_reader.hpp"
#include "sim/stick.hpp"

namespace imulab::sim {
namespace {

constexpr auto kOptional = TomlReader::Need::Optional;  // every key: absent = the default

TomlReader reader(const toml::table& t, const std::string& source, const std::string& prefix) {
  return TomlReader(t, source, prefix, TomlReader::Names::Bare);
}

Status optional_vec3(TomlReader& r, const char* key, std::optional<Vec3>& out, double lo = -INFINITY,
                     double hi = INFINITY) {
  if (!r.has(key)) return {};
  Vec3 v;
  IMULAB_TRY(r.vec3(key, v, kOptional, lo, hi));
  out = v;
  return {};
}

}  // namespace

Result<StickConfig> parse_stick_config(const std::string& toml_text, const std::string& source_name) {
  IMULAB_TRY_ASSIGN(const toml::table root, parse_toml(toml_text, source_name));
  StickConfig c;
  TomlReader r = reader(root, source_name, "");
  int64_t seed = 1;
  IMULAB_TRY(r.integer("seed", seed, kOptional, 0, INT64_MAX));
  c.seed = static_cast<uint64_t>(seed);
  IMULAB_TRY(r.number("roll_deg", c.roll_deg, kOptional, -180.0, 180.0));
  IMULAB_TRY(r.number("pitch_deg", c.pitch_deg, kOptional, -90.0, 90.0));
  IMULAB_TRY(r.number("heading_deg", c.yaw_deg, kOptional, -360.0, 360.0));
  IMULAB_TRY(r.boolean("accelerometer", c.accel_present, kOptional));
  IMULAB_TRY(r.boolean("gyroscope", c.gyro_present, kOptional));
  if (r.has("magnetometer")) {
    std::string mag;
    IMULAB_TRY(r.string("magnetometer", mag, kOptional));
    auto part = parse_magnetometer_choice(mag);
    if (!part) return toml_error(source_name, r.node("magnetometer")->source(), part.error().message);
    c.mag_present = part->has_value();
    if (*part) c.magnetometer = **part;
  }
  int64_t accel_address = c.accel_address, gyro_address = c.gyro_address;
  IMULAB_TRY(r.integer("accel_address", accel_address, kOptional, 0, 0x7F));
  IMULAB_TRY(r.integer("gyro_address", gyro_address, kOptional, 0, 0x7F));
  if (accel_address != 0x53 && accel_address != 0x1D)
    return r.bad(*r.node("accel_address"), "accel_address", "must be 0x53 (ALT ADDRESS low) or 0x1D (high)");
  if (gyro_address != 0x68 && gyro_address != 0x69)
    return r.bad(*r.node("gyro_address"), "gyro_address", "must be 0x68 (AD0 low) or 0x69 (AD0 high)");
  c.accel_address = static_cast<uint16_t>(accel_address);
  c.gyro_address = static_cast<uint16_t>(gyro_address);
  IMULAB_TRY(r.boolean("ideal", c.errors.ideal, kOptional));

  IMULAB_TRY_ASSIGN(const toml::table* site, r.table("site", kOptional));
  if (site != nullptr) {
    TomlReader s = reader(*site, source_name, "site.");
    IMULAB_TRY(s.number("latitude_deg", c.site.latitude_deg, kOptional, -90.0, 90.0));
    IMULAB_TRY(s.number("longitude_deg", c.site.longitude_deg, kOptional, -180.0, 360.0));
    IMULAB_TRY(s.number("height_m", c.site.height_m, kOptional, -1000.0, 20000.0));
    IMULAB_TRY(s.number("decimal_year", c.site.decimal_year, kOptional, 2025.0, 2030.0));  // WMM2025 validity
    IMULAB_TRY(s.no_unknown_keys());
  }
  IMULAB_TRY_ASSIGN(const toml::table* errors, r.table("errors", kOptional));
  if (errors != nullptr) {
    TomlReader e = reader(*errors, source_name, "errors.");
    IMULAB_TRY(optional_vec3(e, "hard_iron_uT", c.errors.hard_iron_uT));
    IMULAB_TRY(e.number("vibration_mps2", c.errors.vibration_mps2, kOptional, 0.0, 100.0));
    IMULAB_TRY(e.number("accel_noise_scale", c.errors.accel_noise_scale, kOptional, 0.0, 1000.0));
    IMULAB_TRY(e.number("mag_noise_scale", c.errors.mag_noise_scale, kOptional, 0.0, 1000.0));
    IMULAB_TRY(e.number("gyro_noise_scale", c.errors.gyro_noise_scale, kOptional, 0.0, 1000.0));
    IMULAB_TRY(optional_vec3(e, "gyro_bias_dps", c.errors.gyro_bias_dps));
    IMULAB_TRY(optional_vec3(e, "accel_mounting_deg", c.errors.accel_mounting_deg, -10.0, 10.0));
    IMULAB_TRY(e.no_unknown_keys());
  }
  IMULAB_TRY(r.no_unknown_keys());
  return c;
}

Result<StickConfig> load_stick_config(const std::string& path) {
  IMULAB_TRY_ASSIGN(const std::string text, read_text_file(path, "the emulator configuration"));
  return parse_stick_config(text, path);
}

Result<std::optional<MagnetometerPart>> parse_magnetometer_choice(const std::string& name) {
  if (name == "hmc5883l") return std::optional<MagnetometerPart>(MagnetometerPart::Hmc5883l);
  if (name == "qmc5883l") return std::optional<MagnetometerPart>(MagnetometerPart::Qmc5883l);
  if (name == "none") return std::optional<MagnetometerPart>();
  return make_error(ErrorKind::InvalidArgument,
                    "magnetometer '" + name + "' is not one of hmc5883l, qmc5883l, none");
}

Result<Attitude> parse_attitude(const std::string& text) {
  const auto bad = [&text](const std::string& why) {
    return make_error(ErrorKind::InvalidArgument, "--attitude '" + text + "' " + why);
  };
  const auto v = parse_number_list(text);
  if (!v || v->size() != 3) return bad("must be ROLL,PITCH,HEADING in degrees, e.g. 0,-30,90");
  const Attitude a{(*v)[0], (*v)[1], (*v)[2]};
  if (a.roll_deg < -180.0 || a.roll_deg > 180.0 || a.pitch_deg < -90.0 || a.pitch_deg > 90.0 ||
      a.heading_deg < -360.0 || a.heading_deg > 360.0)
    return bad("out of range: roll must be in [-180, 180], pitch in [-90, 90], heading in [-360, 360] degrees");
  return a;
}

Result<Turn> parse_turn(const std::string& text) {
  const auto bad = [&text](const std::string& why) {
    return make_error(ErrorKind::InvalidArgument, "--turn '" + text + "' " + why);
  };
  const auto f = split_fields(text);
  const auto rate = f.size() >= 2 ? parse_finite_number(f[1]) : std::nullopt;
  const auto start = f.size() == 3 ? parse_finite_number(f[2]) : std::optional<double>(0.0);
  if (f.size() < 2 || f.size() > 3 || f[0].size() != 1 || !rate || !start)
    return bad("must be AXIS,DPS[,START_S]: a board axis x, y or z, a rate in °/s, a start time in s, e.g. z,40,12");
  Turn t;
  t.axis = static_cast<char>(std::tolower(static_cast<unsigned char>(f[0][0])));
  if (t.axis != 'x' && t.axis != 'y' && t.axis != 'z') return bad("names no board axis: use x, y or z");
  t.board_axis = t.axis == 'x' ? Vec3::UnitX() : t.axis == 'y' ? Vec3::UnitY() : Vec3::UnitZ();
  t.rate_dps = *rate;
  t.start_s = *start;
  if (std::abs(t.rate_dps) > kMaxTurnRate_dps) return bad("rate must be within ±2000 °/s (the gyroscope's full scale)");
  if (t.start_s < 0.0 || t.start_s > kMaxTurnStart_s) return bad("start time must be in [0, 1e8] s");
  return t;
}

std::string to_toml(const StickConfig& c) {
  std::ostringstream o;
  o.precision(17);
  o << "seed = " << c.seed << "\n"
    << "roll_deg = " << c.roll_deg << "\npitch_deg = " << c.pitch_deg << "\nheading_deg = " << c.yaw_deg << "\n"
    << "accelerometer = " << (c.accel_present ? "true" : "false") << "\n"
    << "magnetometer = \""
    << (!c.mag_present ? "none" : c.magnetometer == MagnetometerPart::Qmc5883l ? "qmc5883l" : "hmc5883l") << "\"\n"
    << "gyroscope = " << (c.gyro_present ? "true" : "false") << "\n"
    << "accel_address = " << c.accel_address << "\ngyro_address = " << c.gyro_address << "\n"
    << "ideal = " << (c.errors.ideal ? "true" : "false") << "\n"
    << "[site]\nlatitude_deg = " << c.site.latitude_deg << "\nlongitude_deg = " << c.site.longitude_deg
    << "\nheight_m = " << c.site.height_m << "\ndecimal_year = " << c.site.decimal_year << "\n";
  const auto vec = [&o](const char* key, const Vec3& v) {
    o << key << " = [" << v.x() << ", " << v.y() << ", " << v.z() << "]\n";
  };
  o << "[errors]\nvibration_mps2 = " << c.errors.vibration_mps2 << "\naccel_noise_scale = " << c.errors.accel_noise_scale
    << "\nmag_noise_scale = " << c.errors.mag_noise_scale << "\ngyro_noise_scale = " << c.errors.gyro_noise_scale << "\n";
  if (c.errors.hard_iron_uT) vec("hard_iron_uT", *c.errors.hard_iron_uT);
  if (c.errors.gyro_bias_dps) vec("gyro_bias_dps", *c.errors.gyro_bias_dps);
  if (c.errors.accel_mounting_deg) vec("accel_mounting_deg", *c.errors.accel_mounting_deg);
  return o.str();
}

}  // namespace imulab::sim
