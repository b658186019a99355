// processing::Processor against known truth: the thesis's formulas computed
// here by hand (SPEC §1), the emulator's attitude and turns (ideal sensors:
// what is left is each chip's quantisation), and calibrations that remove
// biases injected into synthetic samples.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "core/units.hpp"
#include "devices/stick/sensor_stick.hpp"
#include "processing/output.hpp"
#include "processing/processor.hpp"
#include "runtime/acquisition.hpp"
#include "sim/stick.hpp"

using namespace imulab;
using namespace imulab::processing;
using devices::SensorId;
using devices::SensorSample;
using units::deg_to_rad;
using units::rad_to_deg;

namespace {

constexpr double g = units::kStandardGravity_mps2;

SensorSample sample(SensorId id, double t_s, const Vec3& value, std::optional<double> temperature_c = std::nullopt) {
  SensorSample s;
  s.sensor = id;
  s.sample.t = from_seconds(t_s);
  s.sample.value = value;
  s.temperature_c = temperature_c;
  return s;
}
SensorSample gyro_dps(double t_s, const Vec3& rate_dps, double temperature_c = 25.0) {
  return sample(SensorId::Gyro, t_s, rate_dps * units::kRadPerDeg, temperature_c);
}

Processor make(Options o) {
  auto p = Processor::create(std::move(o));
  EXPECT_TRUE(p.ok()) << p.error().to_string();
  return std::move(p).value();
}

Options thesis() {
  Options o;
  o.method = Method::Thesis;
  return o;
}

void feed_ok(Processor& p, const SensorSample& s) {
  auto st = p.feed(s);
  ASSERT_TRUE(st.ok()) << st.error().to_string();
}

double angle_error(double a, double b) { return std::remainder(a - b, 360.0); }

// The emulated stick through the drivers and the multi-rate acquisition, as
// imulab record acquires it: every sample in ring order.
struct Emulated {
  std::vector<SensorSample> samples;
  double declination_deg = 0.0;
  double gyro_period_s = 0.0;
};
Emulated acquire(const sim::StickConfig& config, std::shared_ptr<const sim::MotionProfile> motion, double seconds) {
  Emulated out;
  VirtualClock clock;
  sim::EmulatedStick stick(config, clock);
  if (motion) stick.physics().set_motion(std::move(motion));
  out.declination_deg = stick.physics().declination_deg();
  devices::StickConfig drivers;
  drivers.accel.offsets = {0, 0, 0};  // the thesis's -3, -3, -5 LSB are its chip's errors, not the emulator's
  std::vector<std::string> notes;
  auto st = devices::SensorStick::open(stick.bus(), clock, devices::probe_sensor_stick(stick.bus()), drivers, notes);
  EXPECT_TRUE(st.ok()) << st.error().to_string();
  if (!st) return out;
  out.gyro_period_s = 1.0 / (*st)->gyro()->config().output_rate_hz();
  runtime::SampleRing ring(1 << 14);
  runtime::AcquisitionConfig ac;
  runtime::Acquisition acq({(*st)->accel(), (*st)->gyro(), (*st)->hmc5883l(), (*st)->qmc5883l()}, clock, ring, ac);
  EXPECT_TRUE(acq.initialise().ok());
  const auto drain = [&] {
    for (SensorSample s; ring.try_pop(s);) out.samples.push_back(s);
  };
  const Nanos t0 = clock.now();
  for (Nanos t = t0; t < t0 + from_seconds(seconds); t += ac.base_period) {
    clock.sleep_until(t);
    acq.cycle();
    drain();
  }
  acq.finalise();
  drain();
  return out;
}

sim::StickConfig ideal(double roll, double pitch, double heading) {
  sim::StickConfig c;
  c.errors.ideal = true;
  c.roll_deg = roll;
  c.pitch_deg = pitch;
  c.yaw_deg = heading;
  return c;
}

}  // namespace

// ------------------------------------------------------- the thesis's -----

TEST(ProcessorThesis, TiltIsTheLowPassedThreeAxisAtanOfSpecSection1) {
  Options o = thesis();
  o.alpha = 0.35;
  o.range = estimation::AngleRange::PlusMinus180;
  Processor p = make(o);
  const Vec3 x1(0.2, 0.5, 0.84), x2(-0.1, 0.3, 0.9);  // in g
  feed_ok(p, sample(SensorId::Accel, 0.0, x1 * g));
  feed_ok(p, sample(SensorId::Accel, 0.1, x2 * g));
  // y = α·x + (1 − α)·y_prev, the first sample initialising y.
  const Vec3 y = 0.35 * x2 + 0.65 * x1;
  EXPECT_NEAR(*p.estimate().tilt_x_deg, rad_to_deg(std::atan(y.y() / std::sqrt(y.x() * y.x() + y.z() * y.z()))), 1e-12);
  EXPECT_NEAR(*p.estimate().tilt_y_deg, rad_to_deg(std::atan(y.x() / std::sqrt(y.y() * y.y() + y.z() * y.z()))), 1e-12);
  EXPECT_EQ(*p.estimate().accel_mps2, x2 * g);  // no calibration: the value as measured

  o.tilt_formula = estimation::ThesisTiltFormula::TwoAxis;
  Processor two = make(o);
  feed_ok(two, sample(SensorId::Accel, 0.0, x1 * g));
  EXPECT_NEAR(*two.estimate().tilt_x_deg, rad_to_deg(std::atan(x1.y() / x1.z())), 1e-12);
  EXPECT_NEAR(*two.estimate().tilt_y_deg, rad_to_deg(std::atan(x1.x() / x1.z())), 1e-12);
}

TEST(ProcessorThesis, QuantisesInTheRangeAsked) {
  Options o = thesis();
  o.range = estimation::AngleRange::ZeroTo360;
  o.quantise_step_deg = 10.0;
  Processor p = make(o);
  // Roll −33°: atan gives −33, in 0..360 it is 327, to the nearest 10° step 330 (rutinaIntervalos).
  feed_ok(p, sample(SensorId::Accel, 0.0, Vec3(0.0, -std::sin(deg_to_rad(33.0)), std::cos(deg_to_rad(33.0))) * g));
  EXPECT_EQ(*p.estimate().tilt_x_deg, 330.0);
  EXPECT_EQ(*p.estimate().tilt_y_deg, 0.0);
}

TEST(ProcessorThesis, HeadingIsLevelAtan2PlusDeclinationAndRotatedFromTheFirst) {
  Options o = thesis();
  o.declination_deg = estimation::kTeruel2016Declination_deg;
  Processor p = make(o);
  // A tilted board: the thesis's heading ignores the tilt (SPEC §1, §4.6).
  feed_ok(p, sample(SensorId::Accel, 0.0, Vec3(0.3, 0.2, 0.9) * g));
  const auto field = [](double h_deg) -> Vec3 {
    return Vec3(std::cos(deg_to_rad(h_deg)), std::sin(deg_to_rad(h_deg)), -1.6) * 25.0;
  };
  feed_ok(p, sample(SensorId::Mag, 0.0, field(100.0)));
  EXPECT_NEAR(*p.estimate().heading_deg, 100.0 - 14.0 / 60.0, 1e-12);
  EXPECT_NEAR(*p.estimate().rotated_deg, 0.0, 1e-12);
  feed_ok(p, sample(SensorId::Mag, 0.3, field(-110.0)));
  EXPECT_NEAR(*p.estimate().heading_deg, -110.0 - 14.0 / 60.0, 1e-12);
  EXPECT_NEAR(*p.estimate().rotated_deg, 150.0, 1e-12);  // −210° turned is +150° in ±180
}

TEST(ProcessorThesis, GyroBiasIsTheMeanOfTheFirst200ThenAngleIsRateTimesPeriod) {
  Options o = thesis();
  o.gyro_period_s = 0.1;
  Processor p = make(o);
  const Vec3 bias(1.0, -2.0, 0.5);
  for (int i = 0; i < 200; ++i) {
    // ±0.3 °/s of alternating noise: the mean of the 200 is the bias exactly.
    feed_ok(p, gyro_dps(0.1 * i, bias + Vec3::Constant(i % 2 == 0 ? 0.3 : -0.3)));
    EXPECT_EQ(p.estimate().gyro_state, GyroState::Calibrating) << i;
    EXPECT_FALSE(p.estimate().gyro_angle_deg) << i;
  }
  for (int i = 0; i < 50; ++i) feed_ok(p, gyro_dps(20.0 + 0.1 * i, bias + Vec3(10.0, 0.0, -5.0)));
  EXPECT_EQ(p.estimate().gyro_state, GyroState::Integrating);
  // angle += (rate − bias)·period, 50 periods of 0.1 s.
  const Vec3 angle = *p.estimate().gyro_angle_deg;
  EXPECT_NEAR(angle.x(), 50.0, 1e-9);
  EXPECT_NEAR(angle.y(), 0.0, 1e-9);
  EXPECT_NEAR(angle.z(), -25.0, 1e-9);
}

TEST(ProcessorThesis, GyroRoundingHidesEveryRateBelowHalfADegreePerPeriod) {
  Options o = thesis();
  o.gyro_period_s = 0.1;
  o.gyro_rounding = estimation::GyroRounding::ThesisNearestDegree;
  Processor p = make(o);
  for (int i = 0; i < 200; ++i) feed_ok(p, gyro_dps(0.1 * i, Vec3::Zero()));
  // 4 °/s = 0.4°/period rounds back to 0 every period (SPEC §4.7); 6 °/s = 0.6° counts as 1°.
  for (int i = 0; i < 50; ++i) feed_ok(p, gyro_dps(20.0 + 0.1 * i, Vec3(4.0, 6.0, 0.0)));
  EXPECT_EQ(p.estimate().gyro_angle_deg->x(), 0.0);
  EXPECT_EQ(p.estimate().gyro_angle_deg->y(), 50.0);
}

// ---------------------------------------------- against the emulator -----

TEST(ProcessorTruth, ProductAnglesAreTheEmulatedAttitudeFromTheMultiRateLoop) {
  const Emulated e = acquire(ideal(20.0, -35.0, 123.0), nullptr, 3.0);
  Options o;
  o.declination_deg = e.declination_deg;
  o.gyro_period_s = e.gyro_period_s;
  Processor p = make(o);
  for (const auto& s : e.samples) feed_ok(p, s);
  // ±2 g 10-bit: half an LSB (2 mg) moves a tilt by up to ~0.15° (more for roll as 1/cos pitch);
  // the heading inherits the tilt's error through the levelling.
  EXPECT_NEAR(*p.estimate().tilt_x_deg, 20.0, 0.3);
  EXPECT_NEAR(*p.estimate().tilt_y_deg, -35.0, 0.3);
  EXPECT_NEAR(angle_error(*p.estimate().heading_deg, 123.0), 0.0, 0.5);
  EXPECT_EQ(p.counts().samples[0], 300u);  // 100 Hz for 3 s
  EXPECT_EQ(p.counts().errors[0] + p.counts().errors[1] + p.counts().errors[2], 0u);
}

TEST(ProcessorTruth, GyroAngleAndRotatedAngleFollowAnEmulatedQuarterTurn) {
  // Still for 15 s (the thesis's 200 samples and the product's rest: 2 s windows, the first
  // compared with none, then 5 still ones, i.e. 12 s), then
  // 90° about board z at 40 °/s (575 LSB exactly: no rate quantisation), then still again.
  const Quat start = sim::attitude_from_euler_deg(0.0, 0.0, 30.0);
  const Quat end = start * Quat(Eigen::AngleAxisd(deg_to_rad(90.0), Vec3::UnitZ()));
  auto motion = std::make_shared<sim::ScriptedMotion>(std::vector<sim::ScriptedMotion::Keyframe>{
      {from_seconds(15.0), start}, {from_seconds(15.0 + 90.0 / 40.0), end}});
  const Emulated e = acquire(ideal(0.0, 0.0, 30.0), motion, 21.0);
  for (Method m : {Method::Thesis, Method::Product}) {
    Options o;
    o.method = m;
    o.gyro_period_s = e.gyro_period_s;
    Processor p = make(o);
    for (const auto& s : e.samples) feed_ok(p, s);
    ASSERT_EQ(p.estimate().gyro_state, GyroState::Integrating) << to_string(m);
    // Counter-clockwise about up (+z) is +90° on the gyro and −90° of heading (clockwise).
    // The turn lasts 2.25 s = 281.25 output periods: the 125 Hz samples catch 281 or 282
    // of them at 40 °/s, so the sum is off by at most one sample's rate · period = 0.32°
    // (measured: 281 samples, 89.92°).
    EXPECT_NEAR(p.estimate().gyro_angle_deg->z(), 90.0, 40.0 * 0.008) << to_string(m);
    EXPECT_NEAR(p.estimate().gyro_angle_deg->x(), 0.0, 0.01) << to_string(m);
    EXPECT_NEAR(*p.estimate().rotated_deg, -90.0, 0.3) << to_string(m);
  }
}

// ------------------------------------------------------- calibration -----

TEST(ProcessorCalibration, EachSectionRemovesTheBiasInjectedIntoTheSamples) {
  const double roll = 10.0, heading = 70.0, rate_z_dps = 5.0, temperature_c = 31.0;
  const Vec3 accel_bias_mps2(0.3, -0.2, 0.5), hard_iron_uT(-10.9, -5.3, 3.0);
  const Vec3 gyro_bias_rad_s = Vec3(1.0, -2.0, 0.5) * units::kRadPerDeg;
  const Vec3 gyro_tc_rad_s_per_c = Vec3(0.01, 0.02, -0.03) * units::kRadPerDeg;

  calib::CalibrationFile cal;
  cal.accel = calib::AccelSection{};
  cal.accel->bias_mps2 = accel_bias_mps2;
  cal.mag = calib::MagSection{};
  cal.mag->hard_iron_uT = hard_iron_uT;
  cal.gyro = calib::GyroBiasModel{};
  cal.gyro->bias_rad_s = gyro_bias_rad_s;
  cal.gyro->temperature_coefficients = {gyro_tc_rad_s_per_c};

  const Vec3 f_true = Vec3(0.0, std::sin(deg_to_rad(roll)), std::cos(deg_to_rad(roll))) * g;
  // A field whose horizontal part points `heading` anticlockwise from x when levelled by the roll.
  const Vec3 level(std::cos(deg_to_rad(heading)), std::sin(deg_to_rad(heading)), -1.5);
  const Eigen::AngleAxisd to_board(-deg_to_rad(roll), Vec3::UnitX());
  const Vec3 b_true = (to_board * level) * 25.0;
  const Vec3 w_true(0.0, 0.0, deg_to_rad(rate_z_dps));
  const Vec3 w_measured = w_true + gyro_bias_rad_s + gyro_tc_rad_s_per_c * (temperature_c - 25.0);

  for (bool with_calibration : {false, true}) {
    Options o;
    o.gyro_period_s = 0.01;
    if (with_calibration) o.calibration = cal;
    Processor p = make(o);
    feed_ok(p, sample(SensorId::Accel, 0.0, f_true + accel_bias_mps2));
    feed_ok(p, sample(SensorId::Mag, 0.0, b_true + hard_iron_uT));
    for (int i = 0; i < 100; ++i) feed_ok(p, sample(SensorId::Gyro, 0.01 * i, w_measured, temperature_c));
    const Estimate& e = *&p.estimate();
    if (!with_calibration) {
      EXPECT_GT(std::abs(*e.tilt_x_deg - roll), 1.0);
      EXPECT_GT(std::abs(angle_error(*e.heading_deg, heading)), 5.0);
      EXPECT_EQ(e.gyro_state, GyroState::WaitingForRest);  // no rest seen, no file: no bias to trust
      continue;
    }
    EXPECT_NEAR(*e.tilt_x_deg, roll, 1e-9);
    EXPECT_NEAR(*e.tilt_y_deg, 0.0, 1e-9);
    EXPECT_NEAR(angle_error(*e.heading_deg, heading), 0.0, 1e-9);
    EXPECT_TRUE(e.accel_mps2->isApprox(f_true, 1e-12));
    EXPECT_TRUE(e.mag_uT->isApprox(b_true, 1e-12));
    // bias(T) = bias + c·(T − 25 °C) removed; the file's bias lets the product integrate at once.
    EXPECT_EQ(e.gyro_state, GyroState::Integrating);
    EXPECT_NEAR((*e.gyro_rad_s - w_true).norm(), 0.0, 1e-15);
    EXPECT_NEAR(e.gyro_angle_deg->z(), rate_z_dps * 100 * 0.01, 1e-9);
    EXPECT_NEAR(e.gyro_angle_deg->x(), 0.0, 1e-9);
  }
}

// ------------------------------------------------------------ errors -----

TEST(ProcessorErrors, AFailedSampleLeavesItsFieldsAbsentAndTheStateUntouched) {
  Processor p = make(Options{});
  Processor clean = make(Options{});
  const SensorSample a1 = sample(SensorId::Accel, 0.0, Vec3(0.1, 0.2, 0.95) * g);
  const SensorSample a2 = sample(SensorId::Accel, 0.02, Vec3(-0.2, 0.1, 0.9) * g);
  SensorSample bad = sample(SensorId::Accel, 0.01, Vec3(NAN, 0.0, 1.0));
  feed_ok(p, a1);
  feed_ok(clean, a1);
  auto st = p.feed(bad);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().to_string().find("accelerometer sample at t = 0.010000000 s"), std::string::npos)
      << st.error().to_string();
  EXPECT_FALSE(p.estimate().tilt_x_deg);
  EXPECT_FALSE(p.estimate().accel_mps2);
  feed_ok(p, a2);
  feed_ok(clean, a2);
  EXPECT_EQ(*p.estimate().tilt_x_deg, *clean.estimate().tilt_x_deg);  // the filter never saw the NaN
  EXPECT_EQ(*p.estimate().tilt_y_deg, *clean.estimate().tilt_y_deg);

  // An HMC5883L overflow (-4096, NaN on the axis and kOverflow): no heading from it.
  feed_ok(p, sample(SensorId::Mag, 0.1, Vec3(20.0, 5.0, -40.0)));
  ASSERT_TRUE(p.estimate().heading_deg);
  SensorSample overflow = sample(SensorId::Mag, 0.2, Vec3(20.0, NAN, -40.0));
  overflow.sample.flags = devices::kOverflow | devices::kSaturatedY;
  st = p.feed(overflow);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().to_string().find("magnetometer sample at t = 0.200000000 s"), std::string::npos);
  EXPECT_NE(st.error().to_string().find("overflow"), std::string::npos);
  EXPECT_FALSE(p.estimate().heading_deg);
  EXPECT_FALSE(p.estimate().mag_uT);
  EXPECT_EQ(p.counts().errors[1], 1u);
  EXPECT_EQ(p.counts().samples[1], 2u);
}

TEST(ProcessorErrors, BadOptionsAreRefusedWithTheirReason) {
  Options o;
  o.alpha = 0.0;
  EXPECT_FALSE(Processor::create(o).ok());
  o = Options{};
  o.gyro_period_s = 0.0;
  auto p = Processor::create(o);
  ASSERT_FALSE(p.ok());
  EXPECT_NE(p.error().message.find("gyroscope sample period"), std::string::npos);
  o = Options{};
  o.quantise_step_deg = -5.0;
  EXPECT_FALSE(Processor::create(o).ok());
  o = Options{};
  o.declination_deg = NAN;
  EXPECT_FALSE(Processor::create(o).ok());
  o = Options{};
  o.fusion_filter = "kalman";
  p = Processor::create(o);
  ASSERT_FALSE(p.ok());
  EXPECT_NE(p.error().message.find("vqf"), std::string::npos) << p.error().message;  // names the known filters
  o = Options{};
  o.fusion_params = {{"beta_rad_s", 0.1}};
  EXPECT_FALSE(Processor::create(o).ok());  // parameters without a filter
  o.fusion_filter = "madgwick";
  o.fusion_params = {{"beta_rad_s", -1.0}};
  EXPECT_FALSE(Processor::create(o).ok());  // out of range
}

// ------------------------------------------------------- fusion -----

// The rotation d = q_est ⊗ q_truth* split into its tilt (angle between d·up and up) and
// its turn about up (counter-clockwise), degrees.
struct Residual {
  double tilt_deg, turn_deg;
};
Residual residual(const Quat& q_est, const Quat& q_truth) {
  const Quat d = q_est * q_truth.conjugate();
  const Vec3 up = d * Vec3::UnitZ();
  const Vec3 east = d * Vec3::UnitX();
  return {rad_to_deg(std::acos(std::clamp(up.z(), -1.0, 1.0))), rad_to_deg(std::atan2(east.y(), east.x()))};
}

TEST(ProcessorFusion, EveryFilterFindsTheEmulatedAttitudeFromTheMultiRateLoop) {
  // Still at roll 20°, pitch −35°, heading 123° (ideal sensors), 20 s. The filters' north
  // is magnetic north: a board pointing true north at declination D east reads −D, so
  // q_est = Rz(+D) ⊗ q_truth and the residual's turn about up is +D.
  const Emulated e = acquire(ideal(20.0, -35.0, 123.0), nullptr, 20.0);
  const Quat truth = sim::attitude_from_euler_deg(20.0, -35.0, 123.0);
  for (const std::string filter : {"complementary", "madgwick", "mahony", "ekf", "vqf"}) {
    Options o;
    o.gyro_period_s = e.gyro_period_s;
    o.declination_deg = e.declination_deg;
    o.fusion_filter = filter;
    Processor p = make(o);
    for (const auto& s : e.samples) feed_ok(p, s);
    ASSERT_TRUE(p.estimate().fused) << filter;
    const Residual r = residual(p.estimate().fused->earth_from_sensor, truth);
    EXPECT_LT(r.tilt_deg, 0.5) << filter;
    // Ideal sensors: what is left is quantisation (measured: 0.06° of turn for every filter).
    EXPECT_NEAR(r.turn_deg, e.declination_deg, 0.3) << filter << ": declination " << e.declination_deg;
    EXPECT_EQ(p.estimate().fused->flags & fusion::kInitialising, 0u) << filter;
    // Its Euler angles, with the declination added, are the emulated attitude's.
    ASSERT_TRUE(p.estimate().fused_euler_deg) << filter;
    EXPECT_NEAR(p.estimate().fused_euler_deg->roll_deg, 20.0, 0.5) << filter;
    EXPECT_NEAR(p.estimate().fused_euler_deg->pitch_deg, -35.0, 0.5) << filter;
    EXPECT_NEAR(angle_error(p.estimate().fused_euler_deg->heading_deg, 123.0), 0.0, 0.3) << filter;
  }
}

TEST(ProcessorFusion, EulerAnglesOfAnAttitudeAreTheOnesItWasMadeFrom) {
  for (double roll : {-170.0, -90.0, -20.0, 0.0, 35.0, 179.0})
    for (double pitch : {-89.0, -45.0, 0.0, 10.0, 89.0})
      for (double heading : {0.0, 45.0, 123.0, 270.0, 359.0}) {
        const auto r = estimation::euler_from_attitude_deg(sim::attitude_from_euler_deg(roll, pitch, heading));
        ASSERT_TRUE(r.ok());
        const auto& e = *r;
        EXPECT_NEAR(e.roll_deg, roll, 1e-9) << roll << " " << pitch << " " << heading;
        EXPECT_NEAR(e.pitch_deg, pitch, 1e-9);
        EXPECT_NEAR(angle_error(e.heading_deg, heading), 0.0, 1e-9);
        EXPECT_GE(e.heading_deg, 0.0);
        EXPECT_LT(e.heading_deg, 360.0);
      }
  // Nose straight up: roll and heading share the vertical axis; roll is 0, the heading
  // is where the board's y axis says (the board's top faces the heading's direction).
  const auto up_r = estimation::euler_from_attitude_deg(sim::attitude_from_euler_deg(0.0, 90.0, 60.0));
  ASSERT_TRUE(up_r.ok());
  const auto& up = *up_r;
  EXPECT_NEAR(up.pitch_deg, 90.0, 1e-6);
  EXPECT_NEAR(up.roll_deg, 0.0, 1e-9);
  EXPECT_NEAR(up.heading_deg, 60.0, 1e-6);
}

TEST(ProcessorFusion, NoOrientationWithoutAFilterOrBeforeTheFirstAccelerometerSample) {
  Processor none = make(Options{});
  feed_ok(none, sample(SensorId::Accel, 0.0, Vec3(0, 0, g)));
  feed_ok(none, gyro_dps(0.01, Vec3::Zero()));
  EXPECT_FALSE(none.estimate().fused);
  Options o;
  o.fusion_filter = "vqf";
  Processor p = make(o);
  feed_ok(p, gyro_dps(0.0, Vec3::Zero()));
  EXPECT_FALSE(p.estimate().fused);  // nothing to level with yet
  feed_ok(p, sample(SensorId::Accel, 0.005, Vec3(0, 0, g)));
  feed_ok(p, gyro_dps(0.008, Vec3::Zero()));
  ASSERT_TRUE(p.estimate().fused);
  EXPECT_NE(p.estimate().fused->flags & fusion::kMagUnavailable, 0u);  // no field yet: a 6D update
}

TEST(ProcessorFusion, ACopyGoesOnExactlyAsTheOriginalFilterStateIncluded) {
  const Quat start = sim::attitude_from_euler_deg(0.0, 0.0, 30.0);
  const Quat end = start * Quat(Eigen::AngleAxisd(deg_to_rad(90.0), Vec3::UnitZ()));
  auto motion = std::make_shared<sim::ScriptedMotion>(std::vector<sim::ScriptedMotion::Keyframe>{
      {from_seconds(2.0), start}, {from_seconds(4.0), end}});
  const Emulated e = acquire(ideal(0.0, 0.0, 30.0), motion, 6.0);
  Options o;
  o.gyro_period_s = e.gyro_period_s;
  o.fusion_filter = "vqf";
  Processor a = make(o);
  const size_t half = e.samples.size() / 2;
  for (size_t i = 0; i < half; ++i) feed_ok(a, e.samples[i]);
  Processor b = a;
  for (size_t i = half; i < e.samples.size(); ++i) {
    feed_ok(a, e.samples[i]);
    feed_ok(b, e.samples[i]);
  }
  ASSERT_TRUE(a.estimate().fused && b.estimate().fused);
  EXPECT_EQ(a.estimate().fused->earth_from_sensor.coeffs(), b.estimate().fused->earth_from_sensor.coeffs());
  // The copy's filter is its own: feeding only the original moves only the original.
  feed_ok(a, gyro_dps(6.1, Vec3(0, 0, 50)));
  EXPECT_NE(a.estimate().fused->earth_from_sensor.coeffs(), b.estimate().fused->earth_from_sensor.coeffs());
}

TEST(ProcessorOptions, RestWindowsAreTwoSecondsAtAnyGyroRate) {
  EXPECT_EQ(rest_bias_params(0.1).window_samples, 20u);   // the defaults' 10 Hz
  EXPECT_EQ(rest_bias_params(0.008).window_samples, 250u);  // ITG-3200 at 125 Hz
}

// ------------------------------------------------------------ output -----

TEST(ProcessingOutput, JsonNumbersReadBackToTheSameDoubles) {
  Processor p = make(Options{});
  const Vec3 a(0.1 + 0.2, 1.0 / 3.0, 9.80665 * std::sqrt(2.0) / 1.5);
  feed_ok(p, sample(SensorId::Accel, 1.0 / 7.0, a));
  const std::string line = format_line(LineFormat::Json, p.estimate(), Method::Product);
  ASSERT_EQ(line.back(), '\n');
  const auto j = nlohmann::json::parse(line);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(j["accel_mps2"][i].get<double>(), a[i]) << i;  // bit for bit
  EXPECT_EQ(j["roll_deg"].get<double>(), *p.estimate().tilt_x_deg);
  EXPECT_EQ(j["t_s"].get<double>(), to_seconds(from_seconds(1.0 / 7.0)));
  EXPECT_EQ(j["sensor"], "accelerometer");
  EXPECT_TRUE(j["heading_deg"].is_null());
  EXPECT_EQ(j["gyro_state"], "");
}

TEST(ProcessingOutput, LinesAtTheDisplayPeriodOfSampleTimeOrAtEverySample) {
  LineSchedule half(from_seconds(0.5));
  std::vector<double> shown;
  for (int i = 0; i < 25; ++i)
    if (half.due(from_seconds(0.05 * i))) shown.push_back(0.05 * i);
  EXPECT_EQ(shown, (std::vector<double>{0.0, 0.5, 1.0}));
  // Every sample, even when a back-dated FIFO entry comes after a later sample.
  LineSchedule every(Nanos(0));
  EXPECT_TRUE(every.due(from_seconds(1.0)));
  EXPECT_TRUE(every.due(from_seconds(0.99)));
}
