// The orientation filters' common interface (issue 5). Every filter
// estimates the rotation from the SENSOR frame to the EARTH frame, ENU
// (x east, y north, z up), as BROAD's opt_quat and the emulator's truth
// (sim: board → ENU) are defined; a vector v_sensor maps to q·v_sensor·q*.
// Quaternions are Eigen's, written and read scalar-first (w, x, y, z).
//
// Inputs, sensor frame, SI: angular rate rad/s, specific force m/s² (+g up
// at rest), magnetic field µT (any one unit: only directions are used).
// A sample without a magnetometer reading is a 6D update (the heading then
// follows the gyroscope alone).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/vec.hpp"

namespace imulab::fusion {

// What the filter is doing, exported with its output (a bit set).
enum FusionFlag : uint32_t {
  kInitialising = 1u << 0,       // not converged yet (start-up gains, first samples)
  kAtRest = 1u << 1,             // rest detected (gyro bias being estimated)
  kRejectingAccel = 1u << 2,     // accelerometer not trusted now (motion, impact)
  kRejectingMag = 1u << 3,       // magnetometer not trusted now (disturbance)
  kMagUnavailable = 1u << 4,     // 6D update: no magnetometer sample
  kInvalidGyro = 1u << 5,        // gyro sample not finite: nothing integrated, the estimate held
};

// The set bits by name, lowest first: "initialising", "at rest",
// "rejecting accel", "rejecting mag", "mag unavailable", "invalid gyro".
std::vector<std::string> flag_names(uint32_t flags);

struct ImuSample {
  Vec3 gyr_rad_s = Vec3::Zero();
  Vec3 acc_mps2 = Vec3::Zero();
  std::optional<Vec3> mag_uT;
};

struct Estimate {
  Quat earth_from_sensor = Quat::Identity();  // sensor → ENU
  Vec3 gyro_bias_rad_s = Vec3::Zero();        // the filter's bias estimate (zero if it has none)
  uint32_t flags = 0;                         // FusionFlag bits
};

// One causal filter, fed at a fixed sample period.
class OrientationFilter {
 public:
  virtual ~OrientationFilter() = default;
  // Lower-case name used on the command line ("madgwick", "vqf", ...).
  virtual std::string name() const = 0;
  // Back to the state before the first sample.
  virtual void reset() = 0;
  virtual Estimate update(const ImuSample& sample) = 0;
  // A copy with the same parameters and the same state (save/restore of a
  // run in progress through the interface; each filter also has its own
  // typed State with state()/restore()).
  virtual std::unique_ptr<OrientationFilter> clone() const = 0;
};

}  // namespace imulab::fusion
