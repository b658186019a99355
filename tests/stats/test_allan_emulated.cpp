// The Allan analysis of the emulated stick's gyroscope, read through the
// ITG-3200 driver in virtual time, recovers the emulator's injected noise
// density and rate random walk (src/sim/physics.cpp default_gyro) within
// the intervals it reports.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <vector>

#include "core/units.hpp"
#include "devices/itg3200/itg3200.hpp"
#include "emulated_gyro_truth.hpp"
#include "sim/stick.hpp"
#include "stats/allan.hpp"
#include "stats/noise_fit.hpp"

using namespace imulab;

namespace {

struct Recording {
  std::array<std::vector<double>, 3> rate_rad_s;
  double tau0_s = 0.0;
  double lsb_rad_s = 0.0;
  double dlpf_hz = 0.0;
};

// Static, `duration_s` of virtual time at the chip's 10 Hz output rate
// (SMPLRT_DIV 99 at the 1 kHz internal rate with the 5 Hz DLPF): 10 Hz keeps
// hours of virtual time within the test's budget.
Recording record_static(const sim::ErrorModels& models, double duration_s, uint64_t seed = 7) {
  VirtualClock clock;
  sim::StickConfig config;
  config.seed = seed;
  sim::EmulatedStick stick(config, clock, models);
  devices::itg3200::Config gc;
  gc.sample_rate_divider = 99;
  devices::itg3200::Itg3200 gyro(stick.bus(), config.gyro_address, clock, gc);
  EXPECT_TRUE(gyro.initialise().ok());
  Recording r;
  r.tau0_s = to_seconds(gc.sample_period());
  r.dlpf_hz = gc.bandwidth_hz();
  r.lsb_rad_s = units::kRadPerDeg / 14.375;  // ITG-3200 PS §3.1: 14.375 LSB per °/s
  const auto n = static_cast<size_t>(duration_s / r.tau0_s);
  for (auto& axis : r.rate_rad_s) axis.reserve(n);
  const Nanos t0 = clock.now();
  for (size_t k = 1; k <= n; ++k) {
    clock.sleep_until(t0 + gc.sample_period() * static_cast<int64_t>(k));
    auto s = gyro.read_when_ready(from_seconds(0.05));
    EXPECT_TRUE(s.ok()) << s.error().to_string();
    if (!s.ok()) break;
    for (int a = 0; a < 3; ++a) r.rate_rad_s[a].push_back(s->gyro.value[a]);
  }
  return r;
}

}  // namespace

TEST(AllanEmulated, GyroNoiseDensityAndRandomWalkAreRecovered) {
  sim::ErrorModels models = sim::resolve_error_models(sim::StickConfig{}.errors);
  // The warm-up drift (bias temperature coefficient × 5 °C over 300 s) is a
  // deterministic transient far above the random walk: left out here, so
  // that what remains is the stochastic model under test (white noise, a
  // Gauss–Markov bias instability of 0.01 °/s with Tc 200 s, the random walk).
  models.gyro.bias_temperature_coefficient = Vec3::Zero();
  // The Gauss–Markov bias instability is left out too: for τ ≪ Tc it is
  // itself a random walk of σ_b √(2/Tc) (IEEE 952 C.1.6) — here 1.7e-5 rad/s/√s,
  // twice the injected walk — and over hours the two are not separable by a
  // five-term fit (measured: K came out 1.5× the truth). Its own test follows.
  models.gyro.bias_instability = 0.0;
  const double hours = 12.0;
  const Recording r = record_static(models, hours * 3600.0);
  ASSERT_EQ(r.rate_rad_s[0].size(), static_cast<size_t>(hours * 36000.0));
  const double n_truth = imulab::testing::emulated_gyro_white_allan(models.gyro.noise_density.x(), r.dlpf_hz, r.tau0_s,
                                                            r.lsb_rad_s);
  const double k_truth = models.gyro.bias_random_walk;
  for (int a = 0; a < 3; ++a) {
    auto curve = stats::overlapping_allan(r.rate_rad_s[a], r.tau0_s);
    ASSERT_TRUE(curve.ok()) << curve.error().to_string();
    // Above 100 time constants of the 5 Hz DLPF (3.2 s): the filter's
    // correlation lowers σ² by a part in ~τ/τ_f (measured here: 5.7 % at
    // τ0, 0.7 % at 1 s), which a fit from 10 τ_f up still turned into N 1 %
    // low against a 0.25 % uncertainty.
    auto fit = stats::fit_noise_model(*curve, {.min_tau_s = 100.0 / (2.0 * std::numbers::pi * r.dlpf_hz)});
    ASSERT_TRUE(fit.ok());
    std::printf("axis %d: N %.4g ± %.2g (truth %.4g), K %.4g ± %.2g (truth %.4g), B %.4g ± %.2g, min-B %.4g rad/s\n", a,
                fit->white.value, fit->white.uncertainty, n_truth, fit->rate_random_walk.value,
                fit->rate_random_walk.uncertainty, k_truth, fit->bias_instability.value,
                fit->bias_instability.uncertainty, fit->bias_instability_from_minimum);
    ASSERT_TRUE(fit->white.resolved) << "axis " << a;
    ASSERT_TRUE(fit->rate_random_walk.resolved) << "axis " << a;
    EXPECT_NEAR(fit->white.value, n_truth, 2.0 * fit->white.uncertainty) << "axis " << a;
    EXPECT_NEAR(fit->rate_random_walk.value, k_truth, 2.0 * fit->rate_random_walk.uncertainty) << "axis " << a;
  }
}

TEST(AllanEmulated, GaussMarkovBiasInstabilityIsTheCurvesMinimumWithinAFactor) {
  // The emulator's bias instability is a first-order Gauss–Markov bias (σ_b
  // 0.01 °/s, Tc 200 s). Its Allan deviation peaks at 0.617 σ_b near
  // τ = 1.89 Tc (IEEE 952 C.1.6; the formula evaluated in test_allan.cpp's
  // terms: σ² = 2σ_b² Tc/τ [1 − Tc/(2τ)(3 − 4e^{−τ/Tc} + e^{−2τ/Tc})]), so the
  // flat-part reading σ_min/0.664 stands for B ≈ 0.93 σ_b. With white noise
  // and the walk around it the minimum sits lower: stated factor 1.3.
  // (The five-term fit's B is not asserted: the GM's rise, a walk for τ ≪ Tc,
  // goes to K — see the test above.)
  sim::ErrorModels models = sim::resolve_error_models(sim::StickConfig{}.errors);
  models.gyro.bias_temperature_coefficient = Vec3::Zero();  // as above
  const Recording r = record_static(models, 12.0 * 3600.0);
  const double sigma_b = models.gyro.bias_instability, tc = models.gyro.bias_correlation_time_s;
  double peak = 0.0;
  for (double tau = 1.0; tau < 10.0 * tc; tau *= 1.01) {
    const double q = tc / tau;
    peak = std::max(peak, std::sqrt(2.0 * sigma_b * sigma_b * q * (1.0 - q / 2.0 * (3.0 - 4.0 * std::exp(-1.0 / q) +
                                                                                      std::exp(-2.0 / q)))));
  }
  const double b_truth = peak / 0.664;
  for (int a = 0; a < 3; ++a) {
    auto fit = stats::fit_noise_model(*stats::overlapping_allan(r.rate_rad_s[a], r.tau0_s));
    ASSERT_TRUE(fit.ok());
    EXPECT_GT(fit->bias_instability_from_minimum, b_truth / 1.3) << "axis " << a;
    EXPECT_LT(fit->bias_instability_from_minimum, b_truth * 1.3) << "axis " << a;
  }
}

// Half an hour, as the quick study's Allan hold, with everything the
// default stick has (the warm-up drift and the Gauss–Markov bias too):
// above 3.2 s the curve falls for a decade onto a flat floor, and
// 3Q²/τ² + B² bends much like N²/τ + B² there. The fit once took Q and no N
// (study seed 2, gyro X; here seed 3, axis z, without the N-for-Q rule of
// noise_fit.cpp); these sensors output a rate, whose noise and rounding are
// white (N), so N must come out, near the truth, on every axis of 20 seeds.
TEST(AllanEmulated, AShortRecordGivesTheWhiteNoiseNotQuantisation) {
  sim::ErrorModels models = sim::resolve_error_models(sim::StickConfig{}.errors);
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    const Recording r = record_static(models, 1800.0, seed);
    const double n_truth =
        imulab::testing::emulated_gyro_white_allan(models.gyro.noise_density.x(), r.dlpf_hz, r.tau0_s, r.lsb_rad_s);
    for (int a = 0; a < 3; ++a) {
      auto curve = stats::overlapping_allan(r.rate_rad_s[a], r.tau0_s);
      ASSERT_TRUE(curve.ok());
      auto fit = stats::fit_noise_model(*curve, {.min_tau_s = 100.0 / (2.0 * std::numbers::pi * r.dlpf_hz)});
      ASSERT_TRUE(fit.ok());
      ASSERT_TRUE(fit->white.resolved) << "seed " << seed << " axis " << a << ": Q " << fit->quantization.value;
      EXPECT_FALSE(fit->quantization.resolved) << "seed " << seed << " axis " << a;
      EXPECT_NEAR(fit->white.value, n_truth, 3.0 * fit->white.uncertainty) << "seed " << seed << " axis " << a;
    }
  }
}
