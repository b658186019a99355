#include "calib/calibration_file.hpp"

#include <charconv>
#include <cmath>
#include <ctime>
#include <fstream>
#include <regex>
#include <sstream>

#include "core/text_file.hpp"
#include "core/toml_reader.hpp"

namespace imulab::calib {
namespace {

constexpr const char* kFormatName = "imulab-calibration";

// ---- writing ----

std::string num(double v) {
  char buf[64];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);  // shortest text that reads back exactly
  std::string s(buf, ec == std::errc() ? end : buf);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";  // TOML: a float needs a point
  return s;
}
std::string vec(const Vec3& v) { return "[" + num(v.x()) + ", " + num(v.y()) + ", " + num(v.z()) + "]"; }
std::string mat(const Mat3& m) {
  return "[" + vec(m.row(0).transpose()) + ", " + vec(m.row(1).transpose()) + ", " + vec(m.row(2).transpose()) + "]";
}
// A TOML string as toml++ quotes it: every control character escaped (TOML
// 1.0 §String), which a hand-written quoting had missed for \r (found by
// fuzz_calibration).
std::string str(const std::string& s) {
  std::ostringstream out;
  out << toml::value<std::string>(s);
  return out.str();
}

// ---- reading ----

constexpr auto kRequired = TomlReader::Need::Required;
constexpr auto kOptional = TomlReader::Need::Optional;

TomlReader reader(const toml::table& t, const std::string& src, const std::string& prefix) {
  return TomlReader(t, src, prefix, TomlReader::Names::Quoted);
}

Status integer(TomlReader& r, const char* key, int& out) {
  int64_t v = 0;
  IMULAB_TRY(r.integer(key, v, kRequired, INT32_MIN, INT32_MAX));
  out = static_cast<int>(v);
  return {};
}

Result<AccelSection> read_accel(const toml::table& t, const std::string& src, int version) {
  TomlReader r = reader(t, src, "accel.");
  AccelSection s;
  IMULAB_TRY(r.string("chip_id", s.chip_id, kRequired));
  IMULAB_TRY(r.string("method", s.method, kRequired));
  IMULAB_TRY(r.vec3("bias_mps2", s.bias_mps2, kRequired));
  IMULAB_TRY(r.vec3("bias_sigma_mps2", s.bias_sigma_mps2, kRequired));
  IMULAB_TRY(r.vec3("scale", s.scale, kRequired));
  IMULAB_TRY(r.vec3("scale_sigma", s.scale_sigma, kRequired));
  IMULAB_TRY(r.vec3("misalignment_rad", s.misalignment_rad, kRequired));
  IMULAB_TRY(r.vec3("misalignment_sigma_rad", s.misalignment_sigma_rad, kRequired));
  IMULAB_TRY(r.number("gravity_mps2", s.gravity_mps2, kRequired));
  if (version >= 2 && r.has("sensitivity")) {
    AccelFullMatrix m;
    IMULAB_TRY(r.mat3("sensitivity", m.sensitivity, kRequired));
    IMULAB_TRY(r.mat3("sensitivity_sigma", m.sensitivity_sigma, kRequired));
    IMULAB_TRY(r.vec3("mounting_rotation_rad", m.mounting_rotation_rad, kRequired));
    IMULAB_TRY(r.vec3("mounting_rotation_sigma_rad", m.mounting_rotation_sigma_rad, kRequired));
    s.full_matrix = m;
  }
  IMULAB_TRY_ASSIGN(const toml::table* q, r.table("quality", kRequired));
  TomlReader rq = reader(*q, src, "accel.quality.");
  IMULAB_TRY(rq.number("residual_rms_mps2", s.residual_rms_mps2, kRequired));
  IMULAB_TRY(rq.number("residual_max_mps2", s.residual_max_mps2, kRequired));
  IMULAB_TRY(integer(rq, "poses", s.poses));
  IMULAB_TRY(rq.no_unknown_keys());
  IMULAB_TRY(r.no_unknown_keys());
  return s;
}

Result<MagSection> read_mag(const toml::table& t, const std::string& src) {
  TomlReader r = reader(t, src, "mag.");
  MagSection s;
  IMULAB_TRY(r.string("chip_id", s.chip_id, kRequired));
  IMULAB_TRY(r.string("method", s.method, kRequired));
  IMULAB_TRY(r.vec3("hard_iron_uT", s.hard_iron_uT, kRequired));
  IMULAB_TRY(r.vec3("hard_iron_sigma_uT", s.hard_iron_sigma_uT, kRequired));
  IMULAB_TRY(r.mat3("soft_iron", s.soft_iron, kRequired));
  IMULAB_TRY(r.mat3("soft_iron_sigma", s.soft_iron_sigma, kRequired));
  IMULAB_TRY(r.number("radius_uT", s.radius_uT, kRequired));
  IMULAB_TRY_ASSIGN(const toml::table* q, r.table("quality", kRequired));
  TomlReader rq = reader(*q, src, "mag.quality.");
  IMULAB_TRY(rq.number("residual_rms_uT", s.residual_rms_uT, kRequired));
  IMULAB_TRY(rq.number("residual_percent", s.residual_percent, kRequired));
  IMULAB_TRY(rq.number("raw_field_uT", s.raw_field_uT, kRequired));
  if (rq.has("expected_field_uT")) {
    double expected = 0.0;
    IMULAB_TRY(rq.number("expected_field_uT", expected, kOptional));
    s.expected_field_uT = expected;
  }
  IMULAB_TRY(rq.number("coverage", s.coverage, kRequired));
  IMULAB_TRY(rq.number("heading_error_deg", s.heading_error_deg, kRequired));
  IMULAB_TRY(integer(rq, "samples", s.samples));
  IMULAB_TRY(rq.no_unknown_keys());
  IMULAB_TRY(r.no_unknown_keys());
  return s;
}

Result<GyroBiasModel> read_gyro(const toml::table& t, const std::string& src, int version) {
  TomlReader r = reader(t, src, "gyro.");
  GyroBiasModel s;
  IMULAB_TRY(r.string("chip_id", s.chip_id, kRequired));
  IMULAB_TRY(r.string("method", s.method, kRequired));
  IMULAB_TRY(r.number("reference_temperature_c", s.reference_temperature_c, kRequired));
  IMULAB_TRY(r.vec3("bias_rad_s", s.bias_rad_s, kRequired));
  IMULAB_TRY(r.vec3("bias_sigma_rad_s", s.bias_sigma_rad_s, kRequired));
  IMULAB_TRY(r.vec3_list("temperature_coefficients", s.temperature_coefficients, kRequired));
  if (version >= 2) {
    // Absent: unknown (a file rewritten from version 1, which had none);
    // present: one per coefficient.
    IMULAB_TRY(r.vec3_list("temperature_coefficients_sigma", s.temperature_coefficients_sigma, kOptional));
    if (r.has("temperature_coefficients_sigma") &&
        s.temperature_coefficients_sigma.size() != s.temperature_coefficients.size()) {
      return r.bad(*r.node("temperature_coefficients_sigma"), "temperature_coefficients_sigma",
                   "has " + std::to_string(s.temperature_coefficients_sigma.size()) +
                       " entries, 'gyro.temperature_coefficients' " +
                       std::to_string(s.temperature_coefficients.size()));
    }
  }
  // Version 3: the quality figures; absent = unknown (a file rewritten from
  // an older version). Before it the table is an unknown key.
  if (version >= 3 && r.has("quality")) {
    IMULAB_TRY_ASSIGN(const toml::table* q, r.table("quality", kRequired));
    TomlReader rq = reader(*q, src, "gyro.quality.");
    GyroQuality g;
    IMULAB_TRY(integer(rq, "samples", g.samples));
    IMULAB_TRY(rq.number("duration_s", g.duration_s, kRequired));
    IMULAB_TRY(rq.number("rest_s", g.rest_s, kRequired));
    IMULAB_TRY(rq.number("still_fraction", g.still_fraction, kRequired));
    IMULAB_TRY(rq.number("temperature_min_c", g.temperature_min_c, kRequired));
    IMULAB_TRY(rq.number("temperature_max_c", g.temperature_max_c, kRequired));
    IMULAB_TRY(rq.vec3("residual_rms_rad_s", g.residual_rms_rad_s, kRequired));
    IMULAB_TRY(rq.no_unknown_keys());
    s.quality = g;
  }
  IMULAB_TRY(r.no_unknown_keys());
  return s;
}

}  // namespace

Vec3 AccelSection::apply(const Vec3& raw_mps2) const {
  const Mat3 sensitivity =
      full_matrix ? full_matrix->sensitivity : Mat3(Mat3(scale.asDiagonal()) * cross_axis_matrix(misalignment_rad));
  return sensitivity.inverse() * (raw_mps2 - bias_mps2);
}

Vec3 GyroBiasModel::bias_at(double temperature_c) const {
  return temperature_polynomial_bias(bias_rad_s, temperature_coefficients, reference_temperature_c, temperature_c);
}

AccelSection to_section(const AccelCalibration& cal, std::string chip_id, std::string method) {
  AccelSection s;
  s.chip_id = std::move(chip_id);
  s.method = std::move(method);
  s.bias_mps2 = cal.bias_mps2;
  s.bias_sigma_mps2 = cal.bias_sigma_mps2;
  s.scale = cal.scale;
  s.scale_sigma = cal.scale_sigma;
  s.misalignment_rad = cal.misalignment_rad;
  s.misalignment_sigma_rad = cal.misalignment_sigma_rad;
  s.gravity_mps2 = cal.gravity_mps2;
  s.residual_rms_mps2 = cal.residual_rms_mps2;
  s.residual_max_mps2 = cal.residual_max_mps2;
  s.poses = static_cast<int>(cal.poses);
  return s;
}

AccelSection to_section(const AccelReferenceCalibration& cal, std::string chip_id) {
  AccelSection s;
  s.chip_id = std::move(chip_id);
  s.method = "least-squares-12";
  s.bias_mps2 = cal.bias_mps2;
  s.bias_sigma_mps2 = cal.bias_sigma_mps2;
  s.scale = cal.parts.scale;
  s.scale_sigma = cal.parts_sigma.scale;
  s.misalignment_rad = cal.parts.misalignment_rad;
  s.misalignment_sigma_rad = cal.parts_sigma.misalignment_rad;
  s.gravity_mps2 = cal.gravity_mps2;
  s.residual_rms_mps2 = cal.magnitude_residual_rms_mps2;
  s.residual_max_mps2 = cal.magnitude_residual_max_mps2;
  s.poses = static_cast<int>(cal.poses);
  s.full_matrix = AccelFullMatrix{cal.sensitivity, cal.sensitivity_sigma, cal.parts.mounting_rotation_rad,
                                  cal.parts_sigma.mounting_rotation_rad};
  return s;
}

GyroBiasModel to_section(const GyroCalibration& cal, std::string chip_id) {
  GyroBiasModel g;
  g.chip_id = std::move(chip_id);
  g.method = cal.method;
  g.reference_temperature_c = cal.reference_temperature_c;
  g.bias_rad_s = cal.bias_rad_s;
  g.bias_sigma_rad_s = cal.bias_sigma_rad_s;
  g.temperature_coefficients = cal.temperature_coefficients;
  g.temperature_coefficients_sigma = cal.temperature_coefficients_sigma;
  g.quality = GyroQuality{static_cast<int>(cal.samples), cal.duration_s,       cal.rest_s,           cal.still_fraction,
                          cal.min_temperature_c,         cal.max_temperature_c, cal.residual_rms_rad_s};
  return g;
}

MagSection to_section(const MagCalibration& cal, std::string chip_id) {
  MagSection s;
  s.chip_id = std::move(chip_id);
  s.method = to_string(cal.method);
  s.hard_iron_uT = cal.hard_iron_uT;
  s.hard_iron_sigma_uT = cal.hard_iron_sigma_uT;
  s.soft_iron = cal.soft_iron;
  s.soft_iron_sigma = cal.soft_iron_sigma;
  s.radius_uT = cal.radius_uT;
  s.residual_rms_uT = cal.quality.residual_rms_uT;
  s.residual_percent = cal.quality.residual_percent;
  s.raw_field_uT = cal.quality.raw_field_uT;
  s.expected_field_uT = cal.quality.expected_field_uT;
  s.coverage = cal.quality.coverage;
  s.heading_error_deg = cal.quality.heading_error_deg;
  s.samples = static_cast<int>(cal.quality.samples);
  return s;
}

std::string iso8601_now_utc() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return buf;
}

bool is_iso8601(const std::string& text) {
  static const std::regex re(
      R"(\d{4}-(0[1-9]|1[0-2])-(0[1-9]|[12]\d|3[01])(T([01]\d|2[0-3]):[0-5]\d(:[0-5]\d(\.\d+)?)?(Z|[+-]([01]\d|2[0-3]):[0-5]\d)?)?)");
  return std::regex_match(text, re);
}

std::string to_toml(const CalibrationFile& f) {
  std::ostringstream o;
  o << "# imulab calibration file (format: src/calib/README.md)\n";
  o << "format = " << str(kFormatName) << "\n";
  o << "version = " << kCalibrationFormatVersion << "\n";  // always the current format
  o << "created = " << str(f.created) << "\n";
  if (f.accel) {
    const auto& a = *f.accel;
    o << "\n# calibrated = M (raw - bias), M = inverse(diag(scale) (I + K)), K symmetric, zero diagonal,\n"
         "# misalignment_rad = [K_xy, K_xz, K_yz]; m/s², chip axes; *_sigma = standard uncertainty\n";
    o << "[accel]\n";
    o << "chip_id = " << str(a.chip_id) << "\nmethod = " << str(a.method) << "\n";
    o << "bias_mps2 = " << vec(a.bias_mps2) << "\nbias_sigma_mps2 = " << vec(a.bias_sigma_mps2) << "\n";
    o << "scale = " << vec(a.scale) << "\nscale_sigma = " << vec(a.scale_sigma) << "\n";
    o << "misalignment_rad = " << vec(a.misalignment_rad)
      << "\nmisalignment_sigma_rad = " << vec(a.misalignment_sigma_rad) << "\n";
    o << "gravity_mps2 = " << num(a.gravity_mps2) << "\n";
    if (a.full_matrix) {
      const auto& m = *a.full_matrix;
      o << "# least-squares-12: raw = A f + bias, A = sensitivity (rows first) = diag(scale) (I + K) R(theta)^T,\n"
           "# theta = mounting_rotation_rad; calibrated = inverse(A) (raw - bias) is in the BOARD frame\n";
      o << "sensitivity = " << mat(m.sensitivity) << "\nsensitivity_sigma = " << mat(m.sensitivity_sigma) << "\n";
      o << "mounting_rotation_rad = " << vec(m.mounting_rotation_rad)
        << "\nmounting_rotation_sigma_rad = " << vec(m.mounting_rotation_sigma_rad) << "\n";
    }
    o << "\n[accel.quality]\n";
    o << "residual_rms_mps2 = " << num(a.residual_rms_mps2) << "\nresidual_max_mps2 = " << num(a.residual_max_mps2)
      << "\nposes = " << a.poses << "\n";
  }
  if (f.mag) {
    const auto& m = *f.mag;
    o << "\n# calibrated = soft_iron (raw - hard_iron); µT, chip axes; soft_iron rows first\n";
    o << "[mag]\n";
    o << "chip_id = " << str(m.chip_id) << "\nmethod = " << str(m.method) << "\n";
    o << "hard_iron_uT = " << vec(m.hard_iron_uT) << "\nhard_iron_sigma_uT = " << vec(m.hard_iron_sigma_uT) << "\n";
    o << "soft_iron = " << mat(m.soft_iron) << "\nsoft_iron_sigma = " << mat(m.soft_iron_sigma) << "\n";
    o << "radius_uT = " << num(m.radius_uT) << "\n";
    o << "\n[mag.quality]\n";
    o << "residual_rms_uT = " << num(m.residual_rms_uT) << "\nresidual_percent = " << num(m.residual_percent)
      << "\nraw_field_uT = " << num(m.raw_field_uT) << "\n";
    if (m.expected_field_uT) o << "expected_field_uT = " << num(*m.expected_field_uT) << "\n";
    o << "coverage = " << num(m.coverage) << "\nheading_error_deg = " << num(m.heading_error_deg)
      << "\nsamples = " << m.samples << "\n";
  }
  if (f.gyro) {
    const auto& g = *f.gyro;
    o << "\n# bias(T) = bias_rad_s + sum_k temperature_coefficients[k-1] (T - reference_temperature_c)^k; rad/s\n";
    o << "[gyro]\n";
    o << "chip_id = " << str(g.chip_id) << "\nmethod = " << str(g.method) << "\n";
    o << "reference_temperature_c = " << num(g.reference_temperature_c) << "\n";
    o << "bias_rad_s = " << vec(g.bias_rad_s) << "\nbias_sigma_rad_s = " << vec(g.bias_sigma_rad_s) << "\n";
    const auto list = [&o](const char* key, const std::vector<Vec3>& values) {
      o << key << " = [";
      for (size_t i = 0; i < values.size(); ++i) o << (i ? ", " : "") << vec(values[i]);
      o << "]\n";
    };
    list("temperature_coefficients", g.temperature_coefficients);
    // Unknown uncertainties (read from a version 1 file) are left out, not
    // written as an empty list the reader would refuse.
    if (!g.temperature_coefficients_sigma.empty() || g.temperature_coefficients.empty())
      list("temperature_coefficients_sigma", g.temperature_coefficients_sigma);
    if (g.quality) {
      const GyroQuality& q = *g.quality;
      o << "\n[gyro.quality]\n";
      o << "samples = " << q.samples << "\nduration_s = " << num(q.duration_s) << "\nrest_s = " << num(q.rest_s)
        << "\nstill_fraction = " << num(q.still_fraction) << "\ntemperature_min_c = " << num(q.temperature_min_c)
        << "\ntemperature_max_c = " << num(q.temperature_max_c)
        << "\nresidual_rms_rad_s = " << vec(q.residual_rms_rad_s) << "\n";
    }
  }
  return o.str();
}

Result<CalibrationFile> parse_calibration(const std::string& text, const std::string& src) {
  IMULAB_TRY_ASSIGN(const toml::table root, parse_toml(text, src));
  TomlReader r = reader(root, src, "");
  CalibrationFile f;
  std::string format;
  IMULAB_TRY(r.string("format", format, kRequired));
  if (format != kFormatName) {
    return r.bad(*r.node("format"), "format", "is \"" + format + "\", not \"" + kFormatName + "\"");
  }
  IMULAB_TRY(integer(r, "version", f.version));
  if (f.version < kOldestCalibrationFormatVersion || f.version > kCalibrationFormatVersion) {
    return r.bad(*r.node("version"), "version",
                 "is " + std::to_string(f.version) + ", this program reads versions " +
                     std::to_string(kOldestCalibrationFormatVersion) + " to " + std::to_string(kCalibrationFormatVersion));
  }
  IMULAB_TRY(r.string("created", f.created, kRequired));
  if (!is_iso8601(f.created)) {
    return r.bad(*r.node("created"), "created",
                 "= \"" + f.created + "\" is not an ISO 8601 date (2026-03-01T12:30:00Z)");
  }
  IMULAB_TRY_ASSIGN(const toml::table* accel, r.table("accel", kOptional));
  if (accel) {
    IMULAB_TRY_ASSIGN(f.accel, read_accel(*accel, src, f.version));
  }
  IMULAB_TRY_ASSIGN(const toml::table* mag, r.table("mag", kOptional));
  if (mag) {
    IMULAB_TRY_ASSIGN(f.mag, read_mag(*mag, src));
  }
  IMULAB_TRY_ASSIGN(const toml::table* gyro, r.table("gyro", kOptional));
  if (gyro) {
    IMULAB_TRY_ASSIGN(f.gyro, read_gyro(*gyro, src, f.version));
  }
  IMULAB_TRY(r.no_unknown_keys());
  return f;
}

Result<CalibrationFile> load_calibration(const std::string& path) {
  IMULAB_TRY_ASSIGN(const std::string text, read_text_file(path, "the calibration file"));
  return parse_calibration(text, path);
}

Status save_calibration(const std::string& path, const CalibrationFile& file) {
  std::ofstream out(path);
  if (out) out << to_toml(file);
  if (!out) {
    Error e = make_error(ErrorKind::Io, "cannot write the calibration file", errno);
    e.device = path;
    return e;
  }
  return {};
}

}  // namespace imulab::calib
