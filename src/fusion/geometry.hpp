// Quaternion and direction helpers every filter shares (frames as in
// filter.hpp: q rotates sensor → ENU, v_earth = q·v_sensor·q*).
#pragma once

#include <cstdint>

#include "core/vec.hpp"
#include "fusion/filter.hpp"

namespace imulab::fusion {

// exp(v/2): the unit quaternion turning by |v| rad about v (a rotation
// vector). Exact to a double's rounding at any angle.
Quat quat_from_rotation_vector(const Vec3& rotation_vector_rad);

// What of one sample a filter may use. A direction must be finite and not
// zero; the magnetometer must also be more than ~0.6° (sin = 0.01) from the
// accelerometer's vertical, else it carries no heading. `flags` holds the
// FusionFlag bits that say what was left out: kInvalidGyro, kRejectingAccel,
// kRejectingMag, kMagUnavailable.
struct SampleUse {
  bool gyro = false;
  bool acc = false;
  bool mag = false;
  uint32_t flags = 0;
};
SampleUse classify(const ImuSample& sample);

// The orientation one sample implies (initialisation): up from the
// accelerometer; with a magnetometer, y towards the field's horizontal part
// (magnetic north), else the smallest rotation that levels the sensor.
// Preconditions: use.acc; use.mag only with sample.mag_uT.
Quat orientation_from_vectors(const ImuSample& sample, const SampleUse& use);

// The start the complementary, Madgwick and Mahony filters share: the first
// sample with a usable accelerometer sets q from its vectors, and so does
// the first usable field after a start without one (a 6D heading is
// arbitrary; converging from it would wind Mahony's integral up — measured:
// still 14° off 10 s after the field appeared). True when this sample was
// taken for the start (the caller flags kInitialising) or nothing usable
// came yet; false: a normal update. (Inline: every update passes here.)
inline bool take_start(const ImuSample& sample, const SampleUse& use, Quat& q, bool& initialised,
                       bool& heading_from_mag) {
  if (initialised && (heading_from_mag || !use.mag)) return false;
  if (use.acc) {
    q = orientation_from_vectors(sample, use);
    initialised = true;
    heading_from_mag = use.mag;
  }
  return true;
}

// The heading error of q seen by one magnetometer sample: the angle (rad,
// counter-clockwise about ENU up) that turns the field's horizontal part,
// seen through q, onto north: atan2(m_e.x, m_e.y) with m_e = q·m.
double heading_residual_rad(const Quat& q, const Vec3& mag);

}  // namespace imulab::fusion
