#include "processing/output.hpp"

#include <fmt/format.h>

#include <iterator>

#include "core/units.hpp"

namespace imulab::processing {
namespace {

nlohmann::json opt(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); }
nlohmann::json opt(const std::optional<Vec3>& v) {
  return v ? nlohmann::json{v->x(), v->y(), v->z()} : nlohmann::json(nullptr);
}

// A number right-aligned in `width` with `precision` decimals, or "-" when absent.
void cell(std::string& out, const std::optional<double>& v, int width, int precision) {
  if (v) fmt::format_to(std::back_inserter(out), " {:{}.{}f}", *v, width, precision);
  else fmt::format_to(std::back_inserter(out), " {:>{}}", "-", width);
}
void cells(std::string& out, const std::optional<Vec3>& v, double scale, int width, int precision) {
  for (int i = 0; i < 3; ++i) cell(out, v ? std::optional<double>((*v)[i] * scale) : std::nullopt, width, precision);
}

std::string values_line(const Estimate& e) {
  std::string out = fmt::format("{:8.3f} |", to_seconds(e.t));
  cells(out, e.accel_mps2, 1.0, 8, 4);
  out += "      |";
  cells(out, e.mag_uT, 1.0, 8, 3);
  out += "    |";
  cells(out, e.gyro_rad_s, units::kDegPerRad, 9, 4);
  out += "\n";
  return out;
}

}  // namespace

std::string line_header(LineFormat format, Method method) {
  const bool thesis = method == Method::Thesis;
  switch (format) {
    case LineFormat::Values:
      return fmt::format("{:>8} | {:>8} {:>8} {:>8} m/s² | {:>8} {:>8} {:>8} µT | {:>9} {:>9} {:>9} °/s\n", "t_s",
                         "ax", "ay", "az", "mx", "my", "mz", "gx", "gy", "gz");
    case LineFormat::Angles:
      return fmt::format("{:>8} | {:>8} {:>8} | {:>8} {:>8} | {:>8} {:>8} {:>8}  (degrees)\n", "t_s",
                         thesis ? "angle_x" : "roll", thesis ? "angle_y" : "pitch", "heading", "rotated", "gyro_x",
                         "gyro_y", "gyro_z");
    case LineFormat::Json: return "";
  }
  return "";
}

std::string angles_text_line(double t_s, const Estimate& e) {
  std::string out = fmt::format("{:8.3f} |", t_s);
  cell(out, e.tilt_x_deg, 8, 2);
  cell(out, e.tilt_y_deg, 8, 2);
  out += " |";
  cell(out, e.heading_deg, 8, 2);
  cell(out, e.rotated_deg, 8, 2);
  out += " |";
  cells(out, e.gyro_angle_deg, 1.0, 8, 2);
  out += fmt::format("  {}\n", to_string(e.gyro_state));
  return out;
}

std::string format_line(LineFormat format, const Estimate& e, Method method) {
  switch (format) {
    case LineFormat::Values: return values_line(e);
    case LineFormat::Angles: return angles_text_line(to_seconds(e.t), e);
    case LineFormat::Json: return estimate_json(e, method).dump() + "\n";
  }
  return "";
}

nlohmann::json angles_json(const Estimate& e, Method method) {
  const bool thesis = method == Method::Thesis;
  return nlohmann::json{{"method", to_string(method)},
                        {thesis ? "angle_x_deg" : "roll_deg", opt(e.tilt_x_deg)},
                        {thesis ? "angle_y_deg" : "pitch_deg", opt(e.tilt_y_deg)},
                        {"heading_deg", opt(e.heading_deg)},
                        {"rotated_deg", opt(e.rotated_deg)},
                        {"gyro_angle_deg", opt(e.gyro_angle_deg)},
                        {"gyro_state", to_string(e.gyro_state)}};
}

nlohmann::json fused_json(const fusion::Estimate& f) {
  const Quat& q = f.earth_from_sensor;
  return nlohmann::json{{"q_wxyz", {q.w(), q.x(), q.y(), q.z()}},
                        {"gyro_bias_rad_s", opt(std::optional<Vec3>(f.gyro_bias_rad_s))},
                        {"flags", fusion::flag_names(f.flags)}};
}

nlohmann::json estimate_json(const Estimate& e, Method method) {
  nlohmann::json j = angles_json(e, method);
  j["t_s"] = to_seconds(e.t);
  j["sensor"] = e.sensor ? nlohmann::json(devices::sensor_name(*e.sensor)) : nlohmann::json(nullptr);
  j["accel_mps2"] = opt(e.accel_mps2);
  j["mag_uT"] = opt(e.mag_uT);
  j["gyro_rad_s"] = opt(e.gyro_rad_s);
  j["temperature_c"] = opt(e.gyro_temperature_c);
  if (e.fused) {
    j["fused"] = fused_json(*e.fused);
    if (e.fused_euler_deg) {
      j["fused"]["roll_deg"] = e.fused_euler_deg->roll_deg;
      j["fused"]["pitch_deg"] = e.fused_euler_deg->pitch_deg;
      j["fused"]["heading_deg"] = e.fused_euler_deg->heading_deg;
    }
  }
  return j;
}

bool LineSchedule::due(Nanos t) {
  // Samples of different sensors are not in time order (FIFO entries are
  // back-dated), so `every` = 0 must not compare times at all.
  if (every_.count() == 0) return true;
  if (started_ && t < next_) return false;
  next_ = (started_ ? next_ : t) + every_;
  started_ = true;
  return true;
}

}  // namespace imulab::processing
