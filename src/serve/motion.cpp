#include "serve/motion.hpp"

#include <cmath>
#include <numbers>

namespace imulab::serve {

Quat SlowTumble::orientation(double t_s) const {
  const double two_pi = 2.0 * std::numbers::pi;
  const double roll = p_.roll_amplitude_deg * std::sin(two_pi * t_s / p_.roll_period_s);
  const double pitch = p_.pitch_amplitude_deg * std::sin(two_pi * t_s / p_.pitch_period_s);
  const double heading = std::fmod(p_.heading_rate_dps * t_s, 360.0);
  return sim::attitude_from_euler_deg(roll, pitch, heading);
}

sim::MotionState SlowTumble::at(Nanos t) const {
  const double t_s = to_seconds(t);
  const double h = 1e-4;  // s
  Quat q = orientation(t_s);
  Quat a = orientation(t_s - h), b = orientation(t_s + h);
  if (a.dot(q) < 0.0) a.coeffs() = -a.coeffs();  // same hemisphere: the difference is the motion, not the sign
  if (b.dot(q) < 0.0) b.coeffs() = -b.coeffs();
  // dq/dt ≈ (b − a) / 2h; ω_board = 2 · vec(q* ⊗ dq/dt) (q rotates board → ENU).
  Quat dq;
  dq.coeffs() = (b.coeffs() - a.coeffs()) / (2.0 * h);
  const Quat w = q.conjugate() * dq;
  sim::MotionState s;
  s.orientation = q;
  s.angular_rate_rad_s = 2.0 * w.vec();
  return s;
}

}  // namespace imulab::serve
