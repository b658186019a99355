#include <gtest/gtest.h>

#include <cmath>

#include "core/units.hpp"
#include "sim/physics.hpp"
#include "sim/rig.hpp"

#include <set>
#include "sim/wmm/wmm.hpp"

using namespace imulab;
using namespace imulab::sim;

namespace {

std::shared_ptr<Physics> make(const ErrorModels& errors, Quat q = Quat::Identity(), uint64_t seed = 1) {
  return std::make_shared<Physics>(Site{}, errors, std::make_shared<StaticMotion>(q), seed);
}

ErrorModels ideal() {
  ErrorModels e;
  e.accel = e.mag = e.gyro = TriaxialErrorModel{};
  e.hard_iron_uT = Vec3::Zero();
  e.soft_iron = Mat3::Identity();
  return e;
}

}  // namespace

TEST(NormalGravity, MatchesWgs84AtEquatorAndPole) {
  // NIMA TR8350.2 Table 3.4: gamma_e = 9.7803253359, gamma_p = 9.8321849378 m/s².
  EXPECT_NEAR(normal_gravity_mps2(0.0, 0.0), 9.7803253359, 1e-9);
  EXPECT_NEAR(normal_gravity_mps2(90.0, 0.0), 9.8321849378, 1e-8);
  EXPECT_NEAR(normal_gravity_mps2(45.0, 1000.0), normal_gravity_mps2(45.0, 0.0) - 3.086e-3, 1e-12);
}

TEST(Attitude, HeadingPitchRollMoveTheBoardAxesAsDocumented) {
  // Level, heading 0: x north, y west (left), z up (ENU).
  Quat q = attitude_from_euler_deg(0, 0, 0);
  EXPECT_TRUE((q * Vec3::UnitX()).isApprox(Vec3(0, 1, 0), 1e-12));
  EXPECT_TRUE((q * Vec3::UnitY()).isApprox(Vec3(-1, 0, 0), 1e-12));
  // Heading 90: x points east.
  EXPECT_TRUE((attitude_from_euler_deg(0, 0, 90) * Vec3::UnitX()).isApprox(Vec3(1, 0, 0), 1e-12));
  // Pitch +30: x rises by sin 30.
  EXPECT_NEAR((attitude_from_euler_deg(0, 30, 0) * Vec3::UnitX()).z(), 0.5, 1e-12);
  // Roll +30 (right side down): y (left) rises by sin 30.
  EXPECT_NEAR((attitude_from_euler_deg(30, 0, 0) * Vec3::UnitY()).z(), 0.5, 1e-12);
}

TEST(Physics, IdealAccelerometerReadsPlusOneGUpAndTiltAsTheThesisFormulas) {
  auto p = make(ideal(), attitude_from_euler_deg(20, -35, 123));
  const Vec3 f = p->accel_input()->sample(Nanos(0), 50.0);
  EXPECT_NEAR(f.norm(), p->gravity_mps2(), 1e-9);
  // Thesis tilt formulas (SPEC §1): angle_x = atan(a_y / sqrt(a_x² + a_z²)) = roll for pitch 0 only;
  // with both, the 3-axis pitch formula gives the pitch exactly:
  EXPECT_NEAR(units::rad_to_deg(std::atan2(f.x(), std::hypot(f.y(), f.z()))), -35.0, 1e-9);
  EXPECT_NEAR(units::rad_to_deg(std::atan2(f.y(), f.z())), 20.0, 1e-9);
}

TEST(Physics, EarthFieldComesFromWmmAndTurnsWithTheBoard) {
  auto p = make(ideal(), attitude_from_euler_deg(0, 0, 0));
  Site s;
  auto w = WorldMagneticModel::wmm2025().field({s.latitude_deg, s.longitude_deg, s.height_m / 1000}, s.decimal_year);
  ASSERT_TRUE(w.ok());
  const Vec3 b = p->mag_input()->sample(Nanos(0), 1.0);
  // Heading 0: board x = north, y = west, z = up.
  EXPECT_NEAR(b.x(), w->north_nT / 1000, 1e-9);
  EXPECT_NEAR(b.y(), -w->east_nT / 1000, 1e-9);
  EXPECT_NEAR(b.z(), -w->down_nT / 1000, 1e-9);
  // Board pointing at true north: the horizontal field's azimuth seen from x, clockwise
  // (y is left, so -B_y is to the right), is the declination.
  EXPECT_NEAR(units::rad_to_deg(std::atan2(-b.y(), b.x())), w->declination_deg, 1e-9);
  EXPECT_NEAR(p->declination_deg(), w->declination_deg, 1e-12);
}

TEST(Physics, AFieldDisturbanceAddsToTheEarthFieldOnlyWhileItLasts) {
  // A magnet passing by (tests/soak): 500 µT along board X between 1 s and 2 s.
  auto p = make(ideal());
  const Vec3 earth = p->mag_input()->sample(Nanos(0), 1.0);
  p->set_field_disturbance([](Nanos t) {
    return t >= from_seconds(1.0) && t < from_seconds(2.0) ? Vec3(500.0, 0.0, 0.0) : Vec3(Vec3::Zero());
  });
  auto in = p->mag_input();
  const Vec3 before = in->sample(from_seconds(0.5), 1.0), during = in->sample(from_seconds(1.5), 1.0),
             after = in->sample(from_seconds(2.5), 1.0);
  EXPECT_NEAR((before - earth).norm(), 0.0, 1e-9);
  EXPECT_NEAR(during.x() - earth.x(), 500.0, 1e-9);
  EXPECT_NEAR(during.y() - earth.y(), 0.0, 1e-9);
  EXPECT_NEAR((after - earth).norm(), 0.0, 1e-9);
}

TEST(Physics, SameSeedSameStreamsDifferentSeedDifferent) {
  ErrorModels e;  // defaults: noisy
  auto a = make(e, Quat::Identity(), 42)->gyro_input();
  auto b = make(e, Quat::Identity(), 42)->gyro_input();
  auto c = make(e, Quat::Identity(), 43)->gyro_input();
  for (int i = 0; i < 100; ++i) {
    const Nanos t(i * 8'000'000);
    const Vec3 va = a->sample(t, 5.0), vb = b->sample(t, 5.0), vc = c->sample(t, 5.0);
    EXPECT_EQ(va, vb);
    EXPECT_NE(va, vc);
  }
}

TEST(Physics, NoiseScalesWithTheSquareRootOfBandwidth) {
  ErrorModels e = ideal();
  e.accel.noise_density = Vec3::Constant(0.01);
  auto in = make(e)->accel_input();
  for (double bw : {1.0, 100.0}) {
    double sum2 = 0;
    const int n = 20000;
    for (int i = 0; i < n; ++i) sum2 += std::pow(in->sample(Nanos(i), bw).x(), 2);
    EXPECT_NEAR(std::sqrt(sum2 / n), 0.01 * std::sqrt(bw), 0.03 * 0.01 * std::sqrt(bw));
  }
}

TEST(Physics, GyroBiasFollowsTheWarmUpThroughItsTemperatureCoefficient) {
  ErrorModels e = ideal();
  e.gyro.bias_temperature_coefficient = Vec3(0.001, 0, 0);
  e.thermal = ThermalModel{25.0, 2.0, 100.0, 0.0};
  auto p = make(e);
  auto g = p->gyro_input();
  EXPECT_NEAR(p->die_temperature_c(Nanos(0)), 25.0, 1e-12);
  EXPECT_NEAR(g->sample(from_seconds(1e6), 5.0).x(), 0.002, 1e-9);  // fully warm: +2 °C
  EXPECT_NEAR(p->temperature_input()->sample(from_seconds(100)), 25.0 + 2.0 * (1 - std::exp(-1.0)), 1e-9);
}

TEST(Physics, TurntableRateIsTheTruthTheGyroSees) {
  auto motion = std::make_shared<ConstantRotation>(Quat::Identity(), Vec3::UnitZ(), 0.5, from_seconds(1.0));
  auto p = std::make_shared<Physics>(Site{}, ideal(), motion, 1);
  auto g = p->gyro_input();
  EXPECT_EQ(g->sample(from_seconds(0.5), 5.0), Vec3::Zero());
  EXPECT_TRUE(g->sample(from_seconds(2.0), 5.0).isApprox(Vec3(0, 0, 0.5)));
  const Quat q = p->truth(from_seconds(3.0)).orientation;
  EXPECT_NEAR(Eigen::AngleAxisd(q).angle(), 1.0, 1e-12);
}

TEST(Physics, ScriptedMotionTurnsAtConstantRateBetweenKeyframesAndHoldsOutside) {
  const Quat level = attitude_from_euler_deg(0, 0, 0);
  const Quat tilted = attitude_from_euler_deg(-30, 0, 0);  // the thesis's X at -30°
  ScriptedMotion m({{from_seconds(1.0), level}, {from_seconds(4.0), tilted}, {from_seconds(10.0), tilted}});
  EXPECT_TRUE(m.at(Nanos(0)).orientation.isApprox(level));
  EXPECT_EQ(m.at(Nanos(0)).angular_rate_rad_s, Vec3::Zero());
  // Halfway: -15° roll; rate = -30°/3 s about board x.
  const MotionState mid = m.at(from_seconds(2.5));
  EXPECT_TRUE(mid.orientation.isApprox(attitude_from_euler_deg(-15, 0, 0), 1e-12));
  EXPECT_TRUE(mid.angular_rate_rad_s.isApprox(Vec3(units::deg_to_rad(-10.0), 0, 0), 1e-12));
  EXPECT_TRUE(m.at(from_seconds(5.0)).orientation.isApprox(tilted));
  EXPECT_EQ(m.at(from_seconds(5.0)).angular_rate_rad_s, Vec3::Zero());
  EXPECT_TRUE(m.at(from_seconds(99.0)).orientation.isApprox(tilted));
}

TEST(VirtualRig, SixPositionTestPutsEachBoardAxisUpThenDown) {
  const RigScript s = six_position_test();
  ASSERT_EQ(s.poses.size(), 6u);
  const Vec3 up[] = {Vec3::UnitX(), -Vec3::UnitX(), Vec3::UnitY(), -Vec3::UnitY(), Vec3::UnitZ(), -Vec3::UnitZ()};
  for (size_t i = 0; i < 6; ++i) {
    const Pose& p = s.poses[i];
    EXPECT_NEAR(to_seconds(p.end - p.start), 20.0, 1e-9) << p.name;
    // Mid-pose the truth is still and the named axis points up (ENU z).
    const MotionState m = s.motion->at(p.start + (p.end - p.start) / 2);
    EXPECT_TRUE((m.orientation * up[i]).isApprox(Vec3::UnitZ(), 1e-9)) << p.name;
    EXPECT_EQ(m.angular_rate_rad_s, Vec3::Zero()) << p.name;
  }
  EXPECT_EQ(s.poses[0].name, "X+");
  EXPECT_GE(s.duration, s.poses.back().end);
}

TEST(VirtualRig, StaticPosesSpreadOverTheSphere) {
  const RigScript s = static_poses(12);
  ASSERT_EQ(s.poses.size(), 12u);
  // Every pair of gravity directions at least 30° apart (a Fibonacci sphere of 12 is ~60°).
  for (size_t i = 0; i < 12; ++i)
    for (size_t j = i + 1; j < 12; ++j) {
      const Vec3 gi = s.poses[i].orientation.conjugate() * Vec3::UnitZ();
      const Vec3 gj = s.poses[j].orientation.conjugate() * Vec3::UnitZ();
      EXPECT_LT(gi.dot(gj), std::cos(units::deg_to_rad(30.0))) << i << " " << j;
    }
}

TEST(VirtualRig, LevelTurnStaysLevelAndTurnsOnce) {
  const RigScript s = level_turn(60.0, 0.0);
  double turned = 0;
  Vec3 last_x = s.motion->at(Nanos(0)).orientation * Vec3::UnitX();
  for (double t = 0; t <= to_seconds(s.duration); t += 0.5) {
    const Quat q = s.motion->at(from_seconds(t)).orientation;
    EXPECT_NEAR((q * Vec3::UnitZ()).z(), 1.0, 1e-9);  // level throughout
    const Vec3 x = q * Vec3::UnitX();
    turned += std::atan2(last_x.cross(x).z(), last_x.dot(x));
    last_x = x;
  }
  EXPECT_NEAR(std::abs(units::rad_to_deg(turned)), 360.0, 1e-6);
}

TEST(VirtualRig, FullSphereTumbleReachesEveryOctant) {
  const RigScript s = full_sphere_tumble();
  std::set<int> octants;
  for (double t = 0; t <= to_seconds(s.duration); t += 0.5) {
    const Vec3 up_in_board = s.motion->at(from_seconds(t)).orientation.conjugate() * Vec3(0.3, 0.5, 0.81).normalized();
    octants.insert((up_in_board.x() > 0) | (up_in_board.y() > 0) << 1 | (up_in_board.z() > 0) << 2);
  }
  EXPECT_EQ(octants.size(), 8u);
}

TEST(VirtualRig, StaticPosesAlternateHemispheresSoADriftDoesNotFollowOneAxis) {
  const RigScript s = static_poses(14);
  // The up direction's z in holding order: in Fibonacci index order it falls
  // steadily; alternating the ends, successive poses sit on opposite sides.
  for (size_t i = 0; i + 1 < s.poses.size(); i += 2) {
    const double z0 = (s.poses[i].orientation.conjugate() * Vec3::UnitZ()).z();
    const double z1 = (s.poses[i + 1].orientation.conjugate() * Vec3::UnitZ()).z();
    EXPECT_GT(z0, 0.0) << i;
    EXPECT_LT(z1, 0.0) << i;
    EXPECT_NEAR(z0, -z1, 1e-12) << i;  // the Fibonacci sphere is symmetric in z
  }
  EXPECT_EQ(s.poses[0].name, "pose 1");
}

TEST(VirtualRig, HoldStillIsStillExceptDuringTheShake) {
  const Quat q = attitude_from_euler_deg(5, -10, 30);
  const RigScript calm = hold_still(q, 60.0);
  EXPECT_EQ(calm.duration, from_seconds(60.0));
  for (double t : {0.0, 30.0, 60.0, 99.0}) {
    EXPECT_TRUE(calm.motion->at(from_seconds(t)).orientation.isApprox(q, 1e-12)) << t;
    EXPECT_EQ(calm.motion->at(from_seconds(t)).angular_rate_rad_s, Vec3::Zero()) << t;
  }
  const RigScript shaken = hold_still(q, 60.0, 10.0, 5.0);
  ASSERT_EQ(shaken.poses.size(), 2u);  // still before and after the shake
  EXPECT_EQ(shaken.poses[0].end, from_seconds(10.0));
  EXPECT_NEAR(to_seconds(shaken.poses[1].start), 15.2, 1e-9);  // 25 swings of 0.2 s, and back
  EXPECT_EQ(shaken.motion->at(from_seconds(9.9)).angular_rate_rad_s, Vec3::Zero());
  // From +15° to −15° about x in 0.2 s: 150 °/s.
  const double rate = units::rad_to_deg(shaken.motion->at(from_seconds(11.1)).angular_rate_rad_s.norm());
  EXPECT_NEAR(rate, 150.0, 1e-6);
  EXPECT_TRUE(shaken.motion->at(from_seconds(20)).orientation.isApprox(q, 1e-12));
}

TEST(VirtualRig, FollowFromMovesTheBoardToWhereTheScriptBeginsThenFollowsIt) {
  const Quat from = attitude_from_euler_deg(0, 0, 0);
  const Quat to = axis_up_attitude(Vec3::UnitX());
  EXPECT_TRUE((to * Vec3::UnitX()).isApprox(Vec3::UnitZ(), 1e-12));
  const auto m = follow_from(from, from_seconds(100), hold_still(to, 5.0), 2.0);
  EXPECT_TRUE(m->at(from_seconds(100)).orientation.isApprox(from, 1e-12));
  EXPECT_GT(m->at(from_seconds(101)).angular_rate_rad_s.norm(), 0.1);
  EXPECT_TRUE(m->at(from_seconds(102)).orientation.isApprox(to, 1e-12));
  EXPECT_TRUE(m->at(from_seconds(500)).orientation.isApprox(to, 1e-12));
  // No move: the script begins at once.
  const auto now = follow_from(from, from_seconds(100), hold_still(to, 5.0), 0.0);
  EXPECT_TRUE(now->at(from_seconds(100)).orientation.isApprox(to, 1e-12));
}
