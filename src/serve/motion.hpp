// A motion for the emulated board that never stops, so the live view has
// something to show (issue 7): a slow tumble. The board's heading sweeps the
// whole circle while it rocks in roll and pitch, so in a few minutes the
// magnetometer sees a wide band of the sphere (the coverage plot fills) and
// every angle of the page changes. sim's rig scripts end after their last
// keyframe; this one is defined for all t.
#pragma once

#include "core/time.hpp"
#include "sim/physics.hpp"

namespace imulab::serve {

struct TumbleParams {
  double heading_rate_dps = 12.0;   // a full turn every 30 s
  double roll_amplitude_deg = 50.0;
  double roll_period_s = 23.0;      // periods without a common divisor: the path never repeats exactly
  double pitch_amplitude_deg = 35.0;
  double pitch_period_s = 37.0;
};

// Orientation (board → ENU) at t: attitude_from_euler_deg(roll(t), pitch(t),
// heading(t)) with roll = A_r sin(2πt/T_r), pitch = A_p sin(2πt/T_p),
// heading = rate·t. The angular rate (board frame) is the derivative of that
// rotation, ω_board = 2·vec(q* · dq/dt), taken by a central difference
// over 0.1 ms (the motion is smooth: the error is O(h²), far below the
// gyro's noise).
class SlowTumble final : public sim::MotionProfile {
 public:
  explicit SlowTumble(TumbleParams params = {}) : p_(params) {}
  sim::MotionState at(Nanos t) const override;
  Quat orientation(double t_s) const;

 private:
  TumbleParams p_;
};

}  // namespace imulab::serve
