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

bool is_direction(const Vec3& v) { return v.allFinite() && v.norm() > kMinNorm; }

}  // namespace

Quat quat_from_rotation_vector(const Vec3& v) {
  const double angle = v.norm();
  if (angle < 1e-12) return Quat(1.0, 0.5 * v.x(), 0.5 * v.y(), 0.5 * v.z()).normalized();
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
              m.cross(sample.acc_mps2).norm() > kMinSinFieldToVertical * m.norm() * sample.acc_mps2.norm();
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
