#include "fusion/geometry.hpp"

#include <utility>

#include <cmath>

namespace imulab::fusion {
namespace {

// Below this a direction is numerically nothing (any unit: the sensors'
// smallest non-zero readings are orders of magnitude larger).
constexpr double kMinNorm = 1e-9;
// sin of the smallest angle between field and vertical that still defines a
// horizontal field direction.
constexpr double kMinSinFieldToVertical = 0.01;

// Squared norms throughout: the same tests without a square root each.
bool is_direction(const Vec3& v) { return v.allFinite() && v.squaredNorm() > kMinNorm * kMinNorm; }

}  // namespace

Quat quat_from_rotation_vector(const Vec3& v) {
  const double angle2 = v.squaredNorm();
  // One gyro step turns by a small angle (2000 °/s at 100 Hz: 0.35 rad), where
  // cos(θ/2) and sin(θ/2)/θ are their Taylor series to (θ/2)¹⁰: the first
  // term left out, (θ/2)¹²/12!, is 1.2e-16 at θ = 0.5 rad, a double's
  // rounding of 1, at a fraction of std::sin's and std::cos's cost.
  if (angle2 < 0.25) {
    const double x2 = 0.25 * angle2;  // (θ/2)²
    const double c = 1.0 - x2 * (1.0 / 2) * (1.0 - x2 * (1.0 / 12) * (1.0 - x2 * (1.0 / 30) * (1.0 - x2 * (1.0 / 56) * (1.0 - x2 * (1.0 / 90)))));
    const double s = 0.5 * (1.0 - x2 * (1.0 / 6) * (1.0 - x2 * (1.0 / 20) * (1.0 - x2 * (1.0 / 42) * (1.0 - x2 * (1.0 / 72) * (1.0 - x2 * (1.0 / 110))))));
    return Quat(c, s * v.x(), s * v.y(), s * v.z());
  }
  const double angle = std::sqrt(angle2);
  const double s = std::sin(0.5 * angle) / angle;
  return Quat(std::cos(0.5 * angle), s * v.x(), s * v.y(), s * v.z());
}

SampleUse classify(const ImuSample& sample) {
  SampleUse use;
  use.gyro = sample.gyr_rad_s.allFinite();
  if (!use.gyro) use.flags |= kInvalidGyro;
  use.acc = is_direction(sample.acc_mps2);
  if (!use.acc) use.flags |= kRejectingAccel;
  if (!sample.mag_uT) {
    use.flags |= kMagUnavailable;
  } else {
    const Vec3& m = *sample.mag_uT;
    use.mag = is_direction(m) && use.acc &&
              m.cross(sample.acc_mps2).squaredNorm() >
                  kMinSinFieldToVertical * kMinSinFieldToVertical * m.squaredNorm() * sample.acc_mps2.squaredNorm();
    if (!use.mag) use.flags |= kRejectingMag;
  }
  return use;
}

Quat orientation_from_vectors(const ImuSample& sample, const SampleUse& use) {
  const Vec3 up = sample.acc_mps2.normalized();
  if (!use.mag) return Quat::FromTwoVectors(up, Vec3::UnitZ());
  // The earth axes seen in the sensor frame: east = field × up (north × up
  // is east in ENU, and the field's vertical part drops out), north = up ×
  // east. They are the rows of the sensor → earth rotation matrix.
  const Vec3 east = sample.mag_uT->cross(up).normalized();
  const Vec3 north = up.cross(east);
  Mat3 r;
  r.row(0) = east.transpose();
  r.row(1) = north.transpose();
  r.row(2) = up.transpose();
  return Quat(r).normalized();
}

double heading_residual_rad(const Quat& q, const Vec3& mag) {
  const Vec3 m_e = q * mag;
  return std::atan2(m_e.x(), m_e.y());
}

std::vector<std::string> flag_names(uint32_t flags) {
  static constexpr std::pair<uint32_t, const char*> kNames[] = {
      {kInitialising, "initialising"},       {kAtRest, "at rest"},
      {kRejectingAccel, "rejecting accel"},  {kRejectingMag, "rejecting mag"},
      {kMagUnavailable, "mag unavailable"},  {kInvalidGyro, "invalid gyro"},
  };
  std::vector<std::string> names;
  for (const auto& [bit, name] : kNames)
    if ((flags & bit) != 0) names.emplace_back(name);
  return names;
}

}  // namespace imulab::fusion
