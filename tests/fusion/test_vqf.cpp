// The VQF-class filter (src/fusion/vqf.hpp) on the emulator's ground truth
// (emulated_run.hpp: the scripted turns at 100 Hz, seeded sensor noise,
// an injected constant gyro bias): convergence, bias at rest, rejection of
// a magnetic disturbance, the offline mode, and its parameter errors.
// Save/restore bit for bit and the common error bounds are in
// test_state.cpp and test_truth.cpp with every other filter. Each bound
// below is ~1.5 times the worst of seeds 1..20, measured when the filter
// was written (printed by each test), so one seed tests the filter.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "core/units.hpp"
#include "emulated_run.hpp"
#include "fusion/vqf.hpp"

using namespace imulab;
using namespace imulab::fusion;
using namespace imulab::fusion::test;
using units::kDegPerRad;
using units::kRadPerDeg;

namespace {

constexpr double kRate_hz = 100.0;
constexpr double kDuration_s = 40.0;
constexpr uint64_t kSeed = 7;
const Vec3 kBias = Vec3(0.6, -0.4, 0.3) * kRadPerDeg;  // inside the paper's 2 °/s clip

// correction_divider 1 (the paper) and 6 (the bias and heading steps every
// sixth sample, as src/eval/vqf_broad.toml runs): the same bounds hold.
constexpr double kDividers[] = {1.0, 6.0};

VqfParams divided(double divider) {
  VqfParams p;
  p.correction_divider = divider;
  return p;
}

VqfFilter make(const VqfParams& p = {}) {
  auto f = VqfFilter::create(p, 1.0 / kRate_hz);
  EXPECT_TRUE(f.ok()) << f.error().to_string();
  return std::move(f).value();
}

EmulatedRun biased_turns(bool with_mag, uint64_t seed = kSeed) {
  return emulate(turns_motion(), kDuration_s, kRate_hz, with_mag, calibrated_errors(kBias, false), seed);
}

// Worst of seeds 1..20 from 5 s: 9D total rms 0.246° max 0.392°, inclination
// rms 0.097° max 0.272°; 6D the same inclination (the field never touches it).
TEST(Vqf, ConvergesOnTheTurnsWithABiasedGyro) {
  for (double divider : kDividers)
  for (bool with_mag : {true, false}) {
    SCOPED_TRACE(divider);
    const EmulatedRun run = biased_turns(with_mag);
    VqfFilter f = make(divided(divider));
    const auto est = run_filter(f, run);
    const ErrorStats incl = error_stats(run, est, 5.0, inclination_error_rad);
    const ErrorStats total = error_stats(run, est, 5.0, total_error_rad);
    std::printf("vqf %s, divider %.0f, from 5 s: total rms %.3f max %.3f, inclination rms %.3f max %.3f deg\n",
                with_mag ? "9D" : "6D", divider, total.rms_deg, total.max_deg, incl.rms_deg, incl.max_deg);
    EXPECT_LT(incl.rms_deg, 0.15);
    EXPECT_LT(incl.max_deg, 0.4);
    if (with_mag) {
      EXPECT_LT(total.rms_deg, 0.37);
      EXPECT_LT(total.max_deg, 0.6);
    }
    const uint32_t last = est.back().flags;
    EXPECT_EQ(last & kInitialising, 0u);
    EXPECT_EQ((last & kMagUnavailable) != 0, !with_mag);
  }
}

// Still, with the bias: rest is detected after rest_min_time (1.5 s) and
// the bias estimate settles on the injected one, to about the steady-state
// σ the rest measurement is designed for (bias_sigma_rest 0.03 °/s; worst
// axis of seeds 1..20: 0.031 °/s).
TEST(Vqf, RecoversTheBiasAtRest) {
  auto still = std::make_shared<sim::StaticMotion>(sim::attitude_from_euler_deg(10, -20, 30));
  const Vec3 bias = Vec3(1.5, -1.0, 0.5) * kRadPerDeg;
  const EmulatedRun run = emulate(still, 20.0, kRate_hz, true, calibrated_errors(bias, false), kSeed);
  for (double divider : kDividers) {
    SCOPED_TRACE(divider);
    VqfFilter f = make(divided(divider));
    const auto est = run_filter(f, run);
    EXPECT_EQ(est[100].flags & kAtRest, 0u);  // 1 s: not yet
    EXPECT_NE(est[300].flags & kAtRest, 0u);  // 3 s: at rest
    const Vec3 err_dps = (est.back().gyro_bias_rad_s - bias) * kDegPerRad;
    std::printf("vqf bias at rest after 20 s, divider %.0f: error (%+.4f, %+.4f, %+.4f) deg/s\n", divider, err_dps.x(),
                err_dps.y(), err_dps.z());
    EXPECT_LT(err_dps.cwiseAbs().maxCoeff(), 0.045);
  }
  VqfParams no_rest;
  no_rest.rest_bias_estimation = 0.0;
  no_rest.motion_bias_estimation = 0.0;
  VqfFilter g = make(no_rest);
  EXPECT_EQ(run_filter(g, run).back().gyro_bias_rad_s, Vec3::Zero());  // the test can fail
}

// A constant extra field, fixed in the room (35 µT east: the field's norm
// +27 %, its direction 53° off in heading), from 12 s to 30 s. Rejected,
// the heading follows the gyro; not rejected, it follows the magnet. Seeds
// 1..20: worst 0.96° during, 0.57° after (35..40 s); at least 46° without
// rejection; the flag on from 0.5 s after the magnet appears, never before.
TEST(Vqf, RejectsAMagneticDisturbance) {
  EmulatedRun run = biased_turns(true);
  const Vec3 magnet_enu_uT(35.0, 0.0, 0.0);
  for (size_t i = 0; i < run.samples.size(); ++i) {
    const double t = static_cast<double>(i) * run.dt_s;
    if (t >= 12.0 && t < 30.0) *run.samples[i].mag_uT += run.truth[i].conjugate() * magnet_enu_uT;
  }
  auto worst_in = [&](const std::vector<Estimate>& est, double from_s, double to_s) {
    double worst = 0.0;
    for (size_t i = 0; i < est.size(); ++i) {
      const double t = static_cast<double>(i) * run.dt_s;
      if (t >= from_s && t < to_s)
        worst = std::max(worst, total_error_rad(est[i].earth_from_sensor, run.truth[i]) * kDegPerRad);
    }
    return worst;
  };
  for (double divider : kDividers) {
  SCOPED_TRACE(divider);
  VqfFilter f = make(divided(divider));
  const auto est = run_filter(f, run);
  size_t rejecting = 0, disturbed = 0;
  for (size_t i = 0; i < est.size(); ++i) {
    const double t = static_cast<double>(i) * run.dt_s;
    if (t < 12.0) {
      EXPECT_EQ(est[i].flags & kRejectingMag, 0u) << t;
    }
    if (t >= 12.5 && t < 30.0) {
      ++disturbed;
      rejecting += (est[i].flags & kRejectingMag) != 0;
    }
  }
  const double during = worst_in(est, 12.0, 30.0), after = worst_in(est, 35.0, 40.0);
  VqfParams trusting = divided(divider);
  trusting.mag_disturbance_rejection = 0.0;
  VqfFilter g = make(trusting);
  const double without = worst_in(run_filter(g, run), 12.0, 30.0);
  std::printf("vqf with a magnet 12..30 s, divider %.0f: worst error %.3f deg rejected (%.3f deg after), %.3f deg not\n",
              divider, during, after, without);
  EXPECT_EQ(rejecting, disturbed);
  EXPECT_LT(during, 1.5);
  EXPECT_LT(after, 0.85);
  EXPECT_GT(without, 10.0);
  }
}

// The divided steps really are divided: with correction_divider 6 the bias
// estimate and the heading offset move on one sample in six, each kind on
// its own phase (the heading at once on the first field sample, the bias
// when its first window of 6 is full), and the inclination on every sample.
TEST(Vqf, TheDividerRunsTheBiasAndHeadingStepsOnOneSampleInN) {
  const EmulatedRun run = biased_turns(true);
  VqfFilter f = make(divided(6.0));
  size_t bias_moves = 0, heading_moves = 0, tilt_moves = 0, steps = 0;
  for (size_t i = 0; i < run.samples.size(); ++i) {
    const VqfState before = f.state();
    f.update(run.samples[i]);
    const VqfState& after = f.state();
    if (after.bias_rad_s != before.bias_rad_s || after.bias_p != before.bias_p) {
      ++bias_moves;
      EXPECT_EQ(i % 6, 5u) << i;
    }
    if (after.delta_rad != before.delta_rad) {
      ++heading_moves;
      EXPECT_EQ(i % 6, 0u) << i;
    }
    tilt_moves += after.acc_quat.coeffs() != before.acc_quat.coeffs();
    ++steps;
  }
  EXPECT_GT(bias_moves, steps / 6 - 2);  // every window after the low pass's start-up moves the bias
  EXPECT_GT(heading_moves, steps / 6 - 2);
  EXPECT_GT(tilt_moves, steps - 2);
}

// Forwards and backwards: the lag errors of the two passes cancel. With a
// 2 % gyro scale error (a turn integrates 2 % too far and the accelerometer
// pulls it back with lag tau_acc) the offline estimate beats the causal
// one by a third (seeds 1..20: offline/causal rms at most 0.65, 9D total
// and 6D inclination); on the noise-limited clean run there is no lag to
// cancel and the two are within noise of each other.
TEST(Vqf, OfflineCancelsTheLag) {
  for (bool with_mag : {true, false}) {
    sim::ErrorModels errors = calibrated_errors(kBias, false);
    errors.gyro.scale_error = Vec3(0.02, -0.015, 0.02);
    const EmulatedRun run = emulate(turns_motion(), kDuration_s, kRate_hz, with_mag, errors, kSeed);
    VqfFilter f = make();
    const auto causal = run_filter(f, run);
    auto offline = vqf_offline(run.samples, run.dt_s, {});
    ASSERT_TRUE(offline.ok()) << offline.error().to_string();
    ASSERT_EQ(offline->size(), run.samples.size());
    const auto error = with_mag ? total_error_rad : inclination_error_rad;
    const ErrorStats c = error_stats(run, causal, 5.0, error);
    const ErrorStats o = error_stats(run, *offline, 5.0, error);
    std::printf("vqf %s rms from 5 s, 2 %% gyro scale error: causal %.3f, offline %.3f deg\n", with_mag ? "9D total" : "6D incl",
                c.rms_deg, o.rms_deg);
    EXPECT_LT(o.rms_deg, 0.8 * c.rms_deg);
  }
}

TEST(Vqf, ParameterErrorsNameTheParameter) {
  VqfParams p;
  p.tau_acc_s = 0.0;
  auto r = VqfFilter::create(p, 0.01);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("tau_acc_s"), std::string::npos) << r.error().message;
  VqfParams fast;
  fast.mag_current_tau_s = 0.002;  // cut-off 113 Hz, above Nyquist at 100 Hz
  auto n = VqfFilter::create(fast, 0.01);
  ASSERT_FALSE(n.ok());
  EXPECT_NE(n.error().message.find("mag_current_tau_s"), std::string::npos) << n.error().message;
  VqfParams fraction;
  fraction.correction_divider = 2.5;
  auto d = VqfFilter::create(fraction, 0.01);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.error().message.find("correction_divider = 2.5"), std::string::npos) << d.error().message;
  // Every 16 samples at 100 Hz the field-norm low pass (4.5 Hz) is above that step's Nyquist (3.1 Hz).
  auto slow = VqfFilter::create(divided(16.0), 0.01);
  ASSERT_FALSE(slow.ok());
  EXPECT_NE(slow.error().message.find("mag_current_tau_s"), std::string::npos) << slow.error().message;
  EXPECT_NE(slow.error().message.find("correction_divider"), std::string::npos) << slow.error().message;
  EXPECT_TRUE(VqfFilter::create(divided(8.0), 0.01).ok());
  auto u = vqf_params({{"tau_accel", 3.0}});
  ASSERT_FALSE(u.ok());
  EXPECT_NE(u.error().message.find("tau_accel"), std::string::npos);
  auto k = vqf_params({{"tau_acc_s", 4.0}});
  ASSERT_TRUE(k.ok());
  EXPECT_EQ(k->tau_acc_s, 4.0);
}

}  // namespace
