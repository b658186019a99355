// One update of each filter on fixed inputs, against values worked out by
// hand from the papers' equations (the arithmetic is in the comments), and
// the shared geometry helpers against constructed truths.
//
// Common inputs: the estimate starts at the identity (sensor axes = ENU),
// Δt = 0.01 s, and two directions whose arithmetic is exact:
//   a = (0, 0.6, 0.8) g  — up tilted towards sensor +y: the sensor is rolled
//                          by atan2(0.6, 0.8) = 36.87° about +x;
//   m = (0.48, 0.64, −0.6) (unit, ×45 µT) — a field dipping 36.87° whose
//                          horizontal part points 36.87° east of sensor +y:
//                          the sensor is turned that much counter-clockwise.
#include <gtest/gtest.h>

#include <cmath>

#include "core/units.hpp"
#include "fusion/complementary.hpp"
#include "fusion/ekf.hpp"
#include "fusion/geometry.hpp"
#include "fusion/madgwick.hpp"
#include "fusion/mahony.hpp"

using namespace imulab;
using namespace imulab::fusion;

namespace {

constexpr double kDt = 0.01;
constexpr double kG = 9.81;
const Vec3 kTiltedUp = Vec3(0.0, 0.6, 0.8) * kG;
const Vec3 kLevelUp = Vec3(0.0, 0.0, 1.0) * kG;
const Vec3 kField = Vec3(0.48, 0.64, -0.6) * 45.0;

ImuSample sample(const Vec3& gyr, const Vec3& acc, std::optional<Vec3> mag = std::nullopt) {
  ImuSample s;
  s.gyr_rad_s = gyr;
  s.acc_mps2 = acc;
  s.mag_uT = mag;
  return s;
}

// q (scalar-first) to within rounding.
void expect_quat(const Quat& q, double w, double x, double y, double z) {
  const Eigen::Vector4d expected = Eigen::Vector4d(w, x, y, z).normalized();
  EXPECT_NEAR(q.w(), expected[0], 1e-14);
  EXPECT_NEAR(q.x(), expected[1], 1e-14);
  EXPECT_NEAR(q.y(), expected[2], 1e-14);
  EXPECT_NEAR(q.z(), expected[3], 1e-14);
}

template <class F>
F started_at_identity(const typename F::Params& params) {
  F f = F::create(params, kDt).value();
  typename F::State s = f.state();
  s.initialised = true;  // q = identity, past the start from the first sample
  if constexpr (requires { s.heading_from_mag; }) s.heading_from_mag = true;
  f.restore(s);
  return f;
}

// Madgwick 2010, IMU form, β = 0.1 rad/s, ω = (0, 0, 0.2) rad/s:
//   q̇_ω = ½ (1,0,0,0) ⊗ (0, 0, 0, 0.2) = (0, 0, 0, 0.1)
//   f_g = [2(q1q3 − q0q2) − ax, 2(q0q1 + q2q3) − ay, 2(½ − q1² − q2²) − az] = [0, −0.6, 0.2]
//   J_g = [[−2q2, 2q3, −2q0, 2q1], [2q1, 2q0, 2q3, 2q2], [0, −4q1, −4q2, 0]]
//       = [[0, 0, −2, 0], [0, 2, 0, 0], [0, 0, 0, 0]]
//   ∇f = J_gᵀ f_g = (0, −1.2, 0, 0), normalised (0, −1, 0, 0)
//   q̇ = q̇_ω − β ∇f/‖∇f‖ = (0, 0.1, 0, 0.1)
//   q = (1, 0, 0, 0) + q̇ Δt = (1, 0.001, 0, 0.001), normalised.
// Roll moves towards +36.87° about x, heading follows the gyro.
TEST(MadgwickByHand, ImuUpdate) {
  auto f = started_at_identity<MadgwickFilter>({.beta_rad_s = 0.1});
  const Estimate e = f.update(sample(Vec3(0.0, 0.0, 0.2), kTiltedUp));
  expect_quat(e.earth_from_sensor, 1.0, 0.001, 0.0, 0.001);
  EXPECT_EQ(e.flags, static_cast<uint32_t>(kMagUnavailable));
  EXPECT_EQ(e.gyro_bias_rad_s, Vec3::Zero());
}

// MARG form, ENU (field reference (0, by, bz): north on y), ω = 0, β = 0.1:
//   h = q m q* = m, by = √(0.48² + 0.64²) = 0.8, bz = −0.6
//   f_b = [2by(q1q2 + q0q3) + 2bz(q1q3 − q0q2) − mx,
//          2by(½ − q1² − q3²) + 2bz(q0q1 + q2q3) − my,
//          2by(q2q3 − q0q1) + 2bz(½ − q1² − q2²) − mz] = [−0.48, 0.16, 0]
//   J_b at the identity = [[0, 0, −2bz, 2by], [0, 2bz, 0, 0], [0, −2by, 0, 0]]
//                       = [[0, 0, 1.2, 1.6], [0, −1.2, 0, 0], [0, −1.6, 0, 0]]
//   J_bᵀ f_b = (0, −0.192, −0.576, −0.768); with J_gᵀ f_g = (0, −1.2, 0, 0):
//   ∇f = (0, −1.392, −0.576, −0.768), ‖∇f‖ = √2.859264
//   q = (1, 0, 0, 0) + 0.001 (0, 1.392, 0.576, 0.768) / √2.859264.
// The C code's halved reference (_2bx = by, _2bz = bz used as 2by, 2bz)
// would give J_bᵀ f_b = (0, −0.096, −0.288, −0.384), ∇f = (0, −1.296,
// −0.288, −0.384): a different direction, pinned out here.
TEST(MadgwickByHand, MargUpdateHasTheFullMagneticReference) {
  auto f = started_at_identity<MadgwickFilter>({.beta_rad_s = 0.1});
  const Estimate e = f.update(sample(Vec3::Zero(), kTiltedUp, kField));
  const double k = 0.001 / std::sqrt(2.859264);
  expect_quat(e.earth_from_sensor, 1.0, 1.392 * k, 0.576 * k, 0.768 * k);
  EXPECT_EQ(e.flags, 0u);
}

// At the true orientation with exact vectors the gradient vanishes (to
// rounding): the filter only integrates the gyro (here nothing), rather than
// normalising rounding noise into a full β step.
TEST(MadgwickByHand, StaysAtTheTruth) {
  const Quat truth(Eigen::AngleAxisd(0.7, Vec3(0.3, -0.5, 0.8).normalized()));
  auto f = started_at_identity<MadgwickFilter>({});
  f.restore({truth, true, true});
  const Vec3 field_enu(0.0, 22.0, -40.0);
  const Estimate e = f.update(sample(Vec3::Zero(), truth.conjugate() * kLevelUp, truth.conjugate() * field_enu));
  EXPECT_LT(e.earth_from_sensor.angularDistance(truth), 1e-9);
}

// Mahony 2008, k_P = 1 rad/s, k_I = 0.3 rad/s², ω = (0, 0, 0.2) rad/s:
//   v̂ = qᵀ e_z = (0, 0, 1); ω_mes = a × v̂ = (0.6, 0, 0.8) × (0, 0, 1) = (0.6, 0, 0)
//   b̂ = 0 − k_I ω_mes Δt = (−0.0018, 0, 0)
//   ω_c = ω − b̂ + k_P ω_mes = (0.6018, 0, 0.2)
//   q = exp(ω_c Δt / 2): angle 0.01 ‖ω_c‖ about ω_c.
TEST(MahonyByHand, ImuUpdate) {
  auto f = started_at_identity<MahonyFilter>({.kp_rad_s = 1.0, .ki_rad_s2 = 0.3});
  const Estimate e = f.update(sample(Vec3(0.0, 0.0, 0.2), kTiltedUp));
  const Vec3 w_c(0.6018, 0.0, 0.2);
  const double half = 0.5 * kDt * w_c.norm();
  const Vec3 v = std::sin(half) * w_c.normalized();
  expect_quat(e.earth_from_sensor, std::cos(half), v.x(), v.y(), v.z());
  EXPECT_NEAR(e.gyro_bias_rad_s.x(), -0.0018, 1e-17);
  EXPECT_EQ(e.gyro_bias_rad_s.y(), 0.0);
  EXPECT_EQ(e.gyro_bias_rad_s.z(), 0.0);
}

// 9D, level, ω = 0: the accelerometer agrees (a × v̂ = 0); the field's
// reference is its own dip in the north-up plane:
//   h = m, b = (0, 0.8, −0.6), v̂_m = qᵀ b = b
//   ω_mes = m × v̂_m = (0.48, 0.64, −0.6) × (0, 0.8, −0.6) = (0.096, 0.288, 0.384)
//   b̂ = −0.003 ω_mes, ω_c = −b̂ + ω_mes = 1.003 ω_mes
// (+z: the estimate turns counter-clockwise towards the field.)
TEST(MahonyByHand, MargUpdate) {
  auto f = started_at_identity<MahonyFilter>({.kp_rad_s = 1.0, .ki_rad_s2 = 0.3});
  const Estimate e = f.update(sample(Vec3::Zero(), kLevelUp, kField));
  const Vec3 w_mes(0.096, 0.288, 0.384);
  const Vec3 w_c = 1.003 * w_mes;
  const double half = 0.5 * kDt * w_c.norm();
  const Vec3 v = std::sin(half) * w_c.normalized();
  expect_quat(e.earth_from_sensor, std::cos(half), v.x(), v.y(), v.z());
  EXPECT_LT((e.gyro_bias_rad_s - (-0.003 * w_mes)).norm(), 1e-17);
}

// Complementary, τ = 0.99 s so α = Δt/(τ + Δt) = 0.01 exactly:
// tilt: u_e = a/‖a‖, angle to up atan2(0.6, 0.8), axis u_e × e_z = +x:
//   q = exp(0.01 · atan2(0.6, 0.8) · x / 2);
// heading (level): atan2(m_x, m_y) = atan2(0.48, 0.64) about +z, times α.
TEST(ComplementaryByHand, TiltAndHeadingSteps) {
  auto f = started_at_identity<ComplementaryFilter>({.tau_acc_s = 0.99, .tau_mag_s = 0.99});
  const double tilt = 0.01 * std::atan2(0.6, 0.8);
  expect_quat(f.update(sample(Vec3::Zero(), kTiltedUp)).earth_from_sensor, std::cos(tilt / 2), std::sin(tilt / 2),
              0.0, 0.0);
  auto g = started_at_identity<ComplementaryFilter>({.tau_acc_s = 0.99, .tau_mag_s = 0.99});
  const double turn = 0.01 * std::atan2(0.48, 0.64);
  expect_quat(g.update(sample(Vec3::Zero(), kLevelUp, kField)).earth_from_sensor, std::cos(turn / 2), 0.0, 0.0,
              std::sin(turn / 2));
}

// EKF, one gravity update from q = identity, b = 0, P = diag(p_θ I, p_b I),
// ω = 0, a = (0, sin φ, cos φ) g. Predict: F = [[I, −R Δt], [0, I]], R = I, so
//   P'_θθ = p_θ + p_b Δt² + σ_g² Δt,  P'_bθ = −p_b Δt,  P'_bb = p_b + σ_bw² Δt.
// The residual is the x, y of R a/‖a‖ = (0, sin φ, cos φ): u_x = −φ_y sees
// nothing, u_y = φ_x = sin φ is a scalar update:
//   φ_x = P'_θθ / (P'_θθ + r) · sin φ,  δb_x = P'_bθ / (P'_θθ + r) · sin φ,
// r = σ_a² / (2Δt) / g₀² the unit direction's variance (g₀ = 9.80665).
TEST(EkfByHand, OneGravityUpdateIsAScalarKalmanStep) {
  EkfParams p;
  p.acc_gate_mps2 = 100.0;
  EkfFilter f = EkfFilter::create(p, kDt).value();
  const double p_theta = 1e-4, p_b = 1e-5, phi = 0.02;
  EkfFilter::State s;
  s.initialised = true;
  s.covariance.diagonal() << p_theta, p_theta, p_theta, p_b, p_b, p_b;
  f.restore(s);
  const Estimate e = f.update(sample(Vec3::Zero(), Vec3(0.0, std::sin(phi), std::cos(phi)) * kG));

  const double p_tt = p_theta + p_b * kDt * kDt + std::pow(p.gyro_noise_rad_s_rthz, 2) * kDt;
  const double p_bt = -p_b * kDt;
  const double r = std::pow(p.acc_noise_mps2_rthz, 2) / (2.0 * kDt) / std::pow(units::kStandardGravity_mps2, 2);
  const double theta_x = p_tt / (p_tt + r) * std::sin(phi);
  expect_quat(e.earth_from_sensor, std::cos(theta_x / 2), std::sin(theta_x / 2), 0.0, 0.0);
  EXPECT_NEAR(e.gyro_bias_rad_s.x(), p_bt / (p_tt + r) * std::sin(phi), 1e-15);
  EXPECT_NEAR(e.gyro_bias_rad_s.y(), 0.0, 1e-15);
  EXPECT_NEAR(e.gyro_bias_rad_s.z(), 0.0, 1e-15);
  // The variance of φ_x shrinks as a scalar Kalman variance does.
  EXPECT_NEAR(f.state().covariance(0, 0), p_tt * r / (p_tt + r), 1e-15);
}

// The EKF's gate: a specific force 0.3 g away from g is no gravity reading.
TEST(EkfByHand, GateSkipsTheGravityUpdate) {
  auto f = started_at_identity<EkfFilter>({});
  const Estimate e = f.update(sample(Vec3::Zero(), kTiltedUp.normalized() * (1.3 * units::kStandardGravity_mps2)));
  EXPECT_EQ(e.flags & kRejectingAccel, kRejectingAccel);
  expect_quat(e.earth_from_sensor, 1.0, 0.0, 0.0, 0.0);
}

TEST(Geometry, RotationVectorIsExactAtAnyAngle) {
  const Vec3 axis = Vec3(1.0, -2.0, 2.0) / 3.0;
  // Below 0.5 rad the series, above it sin and cos: each component within a
  // few roundings of Eigen's AngleAxis (its own sin and cos), on both sides.
  for (double angle : {1e-14, 1e-6, 0.01, 0.349, 0.4999999, 0.5, 0.5000001, 3.0}) {
    const Quat q = quat_from_rotation_vector(axis * angle);
    const Quat truth(Eigen::AngleAxisd(angle, axis));
    EXPECT_LT(q.angularDistance(truth), 1e-15) << angle;
    EXPECT_LT((q.coeffs() - truth.coeffs()).cwiseAbs().maxCoeff(), 4e-16) << angle;
    EXPECT_NEAR(q.norm(), 1.0, 1e-15);
  }
}

TEST(Geometry, OrientationFromVectorsRecoversTheTruth) {
  const Quat truth(Eigen::AngleAxisd(2.0, Vec3(0.3, -0.5, 0.8).normalized()));
  const Vec3 field_enu(0.0, 22.0, -40.0);  // magnetic north on y, dipping
  ImuSample s = sample(Vec3::Zero(), truth.conjugate() * kLevelUp, truth.conjugate() * field_enu);
  EXPECT_LT(orientation_from_vectors(s, classify(s)).angularDistance(truth), 1e-12);
  // 6D: the inclination is right, the heading whatever it is.
  s.mag_uT.reset();
  const Quat q6 = orientation_from_vectors(s, classify(s));
  EXPECT_LT((q6.conjugate() * Vec3::UnitZ() - truth.conjugate() * Vec3::UnitZ()).norm(), 1e-12);
}

TEST(Geometry, ClassifySaysWhatIsUnusable) {
  EXPECT_EQ(classify(sample(Vec3::Zero(), kLevelUp, kField)).flags, 0u);
  EXPECT_EQ(classify(sample(Vec3::Zero(), kLevelUp)).flags, static_cast<uint32_t>(kMagUnavailable));
  const SampleUse bad_gyro = classify(sample(Vec3(NAN, 0, 0), kLevelUp, kField));
  EXPECT_FALSE(bad_gyro.gyro);
  EXPECT_EQ(bad_gyro.flags, static_cast<uint32_t>(kInvalidGyro));
  // Free fall: no gravity, and then no horizontal for the field either.
  EXPECT_EQ(classify(sample(Vec3::Zero(), Vec3::Zero(), kField)).flags,
            static_cast<uint32_t>(kRejectingAccel | kRejectingMag));
  EXPECT_EQ(classify(sample(Vec3::Zero(), Vec3(0, INFINITY, 1), kField)).flags,
            static_cast<uint32_t>(kRejectingAccel | kRejectingMag));
  // A field along the vertical has no heading in it (within ~0.57°).
  EXPECT_EQ(classify(sample(Vec3::Zero(), kLevelUp, Vec3(0.005, 0, 1))).flags, static_cast<uint32_t>(kRejectingMag));
  EXPECT_EQ(classify(sample(Vec3::Zero(), kLevelUp, Vec3(0.02, 0, 1))).flags, 0u);
}

}  // namespace
