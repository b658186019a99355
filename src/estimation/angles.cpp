#include "estimation/angles.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/units.hpp"
#include "sim/wmm/wmm.hpp"

namespace imulab::estimation {
namespace {

using units::deg_to_rad;
using units::rad_to_deg;

Error invalid(std::string message) {
  return make_error(ErrorKind::InvalidArgument, std::move(message)).with_device("estimation");
}

bool finite(const Vec3& v) { return v.allFinite(); }

Status check_vector(const Vec3& v, const char* what) {
  if (!finite(v)) return invalid(std::string(what) + " has a non-finite component (NaN or inf)");
  if ((v.array() == 0.0).all()) return invalid(std::string(what) + " is the zero vector");
  return {};
}

Status check_angle(double a, const char* what) {
  if (!std::isfinite(a)) return invalid(std::string(what) + " is not finite");
  return {};
}

// atan(num / den) as the thesis's C computes it, on IEEE doubles: den = ±0
// gives atan(±inf) = ±90°; 0/0 is undefined here (C would give NaN).
Result<double> thesis_atan_deg(double num, double den, const char* what) {
  if (num == 0.0 && den == 0.0) return invalid(std::string(what) + ": numerator and denominator both zero");
  return rad_to_deg(std::atan(num / den));
}

double extend_two_axis(double angle_deg, double a_z, AtanExtension ext) {
  if (ext == AtanExtension::FullTurnFromSignOfZ && a_z < 0.0) return angle_deg + 180.0;
  return angle_deg;
}

double extend_three_axis(double angle_deg, double a_z, AtanExtension ext) {
  if (ext == AtanExtension::FullTurnFromSignOfZ && a_z < 0.0) return 180.0 - angle_deg;
  return angle_deg;
}

}  // namespace

Result<double> wrap_deg(double angle_deg, AngleRange range) {
  IMULAB_TRY(check_angle(angle_deg, "angle to wrap"));
  double w = std::fmod(angle_deg, 360.0);  // exact, sign of the argument
  if (w < 0.0) w += 360.0;                 // [0, 360]: may round up to 360 for tiny negatives
  if (w >= 360.0) w = 0.0;
  if (range == AngleRange::PlusMinus180 && w >= 180.0) w -= 360.0;
  return w;
}

Result<double> quantise_deg(double angle_deg, double step_deg, QuantiseMode mode) {
  IMULAB_TRY(check_angle(angle_deg, "angle to quantise"));
  if (!std::isfinite(step_deg) || step_deg <= 0.0)
    return invalid("quantisation step must be a positive number of degrees, got " + std::to_string(step_deg));
  const double k = angle_deg / step_deg;
  return step_deg * (mode == QuantiseMode::Nearest ? std::round(k) : std::floor(k));
}

Result<Vec3> counts_to_g(const std::array<int16_t, 3>& counts, double lsb_per_g) {
  if (!std::isfinite(lsb_per_g) || lsb_per_g <= 0.0)
    return invalid("sensitivity must be a positive LSB/g, got " + std::to_string(lsb_per_g));
  return Vec3(Vec3(counts[0], counts[1], counts[2]) / lsb_per_g);
}

Vec3 g_to_mps2(const Vec3& a_g) { return a_g * units::kStandardGravity_mps2; }

Result<ThesisTilt> tilt_two_axis_deg(const Vec3& a, AtanExtension ext) {
  IMULAB_TRY(check_vector(a, "acceleration"));
  IMULAB_TRY_ASSIGN(const double x, thesis_atan_deg(a.y(), a.z(), "two-axis angle X (a_y / a_z)"));
  IMULAB_TRY_ASSIGN(const double y, thesis_atan_deg(a.x(), a.z(), "two-axis angle Y (a_x / a_z)"));
  return ThesisTilt{extend_two_axis(x, a.z(), ext), extend_two_axis(y, a.z(), ext)};
}

Result<ThesisTilt> tilt_three_axis_deg(const Vec3& a, AtanExtension ext) {
  IMULAB_TRY(check_vector(a, "acceleration"));
  IMULAB_TRY_ASSIGN(const double x, thesis_atan_deg(a.y(), std::hypot(a.x(), a.z()),
                                                    "three-axis angle X (a_y / sqrt(a_x² + a_z²))"));
  IMULAB_TRY_ASSIGN(const double y, thesis_atan_deg(a.x(), std::hypot(a.y(), a.z()),
                                                    "three-axis angle Y (a_x / sqrt(a_y² + a_z²))"));
  return ThesisTilt{extend_three_axis(x, a.z(), ext), extend_three_axis(y, a.z(), ext)};
}

Result<ThesisTilt> thesis_tilt_deg(const Vec3& a, const ThesisTiltOptions& o) {
  ThesisTilt t;
  if (o.formula == ThesisTiltFormula::TwoAxis) {
    IMULAB_TRY_ASSIGN(t, tilt_two_axis_deg(a, o.extension));
  } else {
    IMULAB_TRY_ASSIGN(t, tilt_three_axis_deg(a, o.extension));
  }
  for (double* angle : {&t.angle_x_deg, &t.angle_y_deg}) {
    IMULAB_TRY_ASSIGN(*angle, wrap_deg(*angle, o.range));
    if (o.quantise_step_deg != 0.0) {
      IMULAB_TRY_ASSIGN(*angle, quantise_deg(*angle, o.quantise_step_deg, o.quantise_mode));
      IMULAB_TRY_ASSIGN(*angle, wrap_deg(*angle, o.range));
    }
  }
  return t;
}

Result<RollPitch> roll_pitch_deg(const Vec3& a, const RollPitchParams& params, double held_roll_deg) {
  IMULAB_TRY(check_vector(a, "acceleration"));
  IMULAB_TRY(check_angle(held_roll_deg, "held roll"));
  if (!std::isfinite(params.singular_band_deg) || params.singular_band_deg < 0.0 || params.singular_band_deg >= 90.0)
    return invalid("singular band must be in [0, 90) degrees, got " + std::to_string(params.singular_band_deg));
  const double yz = std::hypot(a.y(), a.z());
  RollPitch out;
  // atan2 with a non-negative second argument: pitch in [-90, 90], finite
  // even when yz = 0 (a along ±x).
  out.pitch_deg = rad_to_deg(std::atan2(a.x(), yz));
  if (yz <= a.stableNorm() * std::sin(deg_to_rad(params.singular_band_deg))) {
    out.roll_defined = false;
    out.roll_deg = held_roll_deg;
  } else {
    // Half-open [-180, 180) like wrap_deg: atan2 gives +180 for a_y = +0
    // and -180 for a_y = -0, the same attitude.
    IMULAB_TRY_ASSIGN(out.roll_deg, wrap_deg(rad_to_deg(std::atan2(a.y(), a.z())), AngleRange::PlusMinus180));
  }
  return out;
}

Result<double> heading_deg(const Vec3& b, double declination_deg, AngleRange range) {
  if (!finite(b)) return invalid("magnetic field has a non-finite component (NaN or inf)");
  IMULAB_TRY(check_angle(declination_deg, "declination"));
  if (b.x() == 0.0 && b.y() == 0.0) return invalid("magnetic field has no horizontal (x, y) component: heading undefined");
  return wrap_deg(rad_to_deg(std::atan2(b.y(), b.x())) + declination_deg, range);
}

Result<double> tilt_compensated_heading_deg(const Vec3& b, double roll_deg, double pitch_deg, double declination_deg,
                                            AngleRange range) {
  IMULAB_TRY(check_vector(b, "magnetic field"));
  IMULAB_TRY(check_angle(roll_deg, "roll"));
  IMULAB_TRY(check_angle(pitch_deg, "pitch"));
  IMULAB_TRY(check_angle(declination_deg, "declination"));
  const double r = deg_to_rad(roll_deg), p = deg_to_rad(pitch_deg);
  const double xh = b.x() * std::cos(p) - std::sin(p) * (b.y() * std::sin(r) + b.z() * std::cos(r));
  const double yh = b.y() * std::cos(r) - b.z() * std::sin(r);
  // A field (nearly) vertical in the level frame has no direction to point:
  // a relative threshold, so the unit of the field does not matter.
  if (std::hypot(xh, yh) <= 1e-9 * b.stableNorm())
    return invalid("magnetic field has no horizontal component once levelled: heading undefined");
  return wrap_deg(rad_to_deg(std::atan2(yh, xh)) + declination_deg, range);
}

Result<double> tilt_compensated_heading_deg(const Vec3& b, const Vec3& a, double declination_deg, AngleRange range,
                                            const RollPitchParams& params) {
  IMULAB_TRY_ASSIGN(const RollPitch rp, roll_pitch_deg(a, params));
  return tilt_compensated_heading_deg(b, rp.roll_deg, rp.pitch_deg, declination_deg, range);
}

Result<double> rotated_angle_deg(double heading_now_deg, double heading_start_deg, AngleRange range) {
  IMULAB_TRY(check_angle(heading_now_deg, "heading now"));
  IMULAB_TRY(check_angle(heading_start_deg, "heading at start"));
  return wrap_deg(heading_now_deg - heading_start_deg, range);
}

Result<double> wmm_declination_deg(double latitude_deg, double longitude_deg, double height_km, double decimal_year) {
  auto field = sim::WorldMagneticModel::wmm2025().field({latitude_deg, longitude_deg, height_km}, decimal_year);
  if (!field) return std::move(field.error()).with_device("WMM2025");
  if (!std::isfinite(field->declination_deg))
    return invalid("declination undefined where the horizontal field vanishes (geomagnetic pole)");
  return field->declination_deg;
}

Result<Vec3> apply_iron_correction(const Vec3& raw, const IronCorrection& c) {
  if (!finite(raw)) return invalid("raw magnetic field has a non-finite component (NaN or inf)");
  if (!c.hard_iron.allFinite() || !c.soft_iron.allFinite())
    return invalid("iron correction has a non-finite parameter");
  return Vec3(c.soft_iron * (raw - c.hard_iron));
}

Result<IronCorrection> thesis_iron_correction(double alpha, double beta, double sigma) {
  if (!std::isfinite(alpha) || !std::isfinite(beta)) return invalid("hard-iron alpha/beta must be finite");
  if (!std::isfinite(sigma) || sigma <= 0.0)
    return invalid("soft-iron sigma (radius X / radius Y) must be positive, got " + std::to_string(sigma));
  IronCorrection c;
  c.hard_iron = Vec3(alpha, beta, 0.0);
  c.soft_iron = sigma >= 1.0 ? Vec3(1.0 / sigma, 1.0, 1.0).asDiagonal() : Vec3(1.0, sigma, 1.0).asDiagonal();
  return c;
}

Result<EulerDeg> euler_from_attitude_deg(const Quat& board_to_enu) {
  if (!board_to_enu.coeffs().allFinite()) return invalid("attitude quaternion has a non-finite component (NaN or inf)");
  if (board_to_enu.norm() == 0.0) return invalid("attitude quaternion is zero: no rotation");
  const Eigen::Matrix3d r = board_to_enu.normalized().toRotationMatrix();
  EulerDeg e;
  e.pitch_deg = units::rad_to_deg(std::asin(std::clamp(r(2, 0), -1.0, 1.0)));
  const double cos_pitch = std::hypot(r(2, 1), r(2, 2));
  double yaw_rad = 0.0;
  if (cos_pitch > 1e-9) {
    e.roll_deg = units::rad_to_deg(std::atan2(r(2, 1), r(2, 2)));
    yaw_rad = std::atan2(r(1, 0), r(0, 0));
  } else {
    // Gimbal lock: x is vertical; with roll 0 the board's y axis (left) lies
    // at yaw + 90° in the horizontal plane: R·ŷ = (−sin yaw, cos yaw, 0).
    yaw_rad = std::atan2(-r(0, 1), r(1, 1));
  }
  e.heading_deg = std::fmod(90.0 - units::rad_to_deg(yaw_rad) + 720.0, 360.0);
  return e;
}

}  // namespace imulab::estimation
