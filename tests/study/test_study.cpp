// A quick study on the emulator, judged against the emulator's injected
// truth (read from each recording's StickConfig), and the study's
// machinery: same seed → same results.json, another seed → other numbers,
// --from reproduces the live numbers, an interrupted study resumes, bad
// input is one line of error.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/units.hpp"
#include "emulated_gyro_truth.hpp"
#include "estimation/angles.hpp"
#include "stats/distributions.hpp"
#include "study/acquire.hpp"
#include "study/experiment.hpp"
#include "study/study.hpp"

using namespace imulab;
using namespace imulab::study;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

fs::path temp_dir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("imulab-test-study-" + std::to_string(::getpid()) + "-" + name);
  fs::remove_all(p);
  return p;
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// The emulator's cross-axis matrix (src/sim/physics.cpp): symmetric, the
// xy, xz, yz terms off the diagonal.
Mat3 cross_axis(const Vec3& m) {
  Mat3 k = Mat3::Identity();
  k(0, 1) = k(1, 0) = m.x();
  k(0, 2) = k(2, 0) = m.y();
  k(1, 2) = k(2, 1) = m.z();
  return k;
}

double die_temperature(const sim::ThermalModel& th, double t_s) {
  return th.ambient_c + th.warmup_rise_c * (1.0 - std::exp(-t_s / th.warmup_time_constant_s));
}

class StudyQuick : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(temp_dir("quick"));
    StudyOptions o;
    o.out = *dir_;
    o.seed = 5;
    o.quick = true;
    auto r = run_study(o);
    ASSERT_TRUE(r.ok()) << r.error().to_string();
    results_ = new json(r->results);
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete results_;
  }
  static Loaded load(const std::string& name) {
    auto l = load_recording((*dir_ / "recordings" / (name + ".imrec")).string());
    EXPECT_TRUE(l.ok()) << l.error().to_string();
    return *l;
  }
  static fs::path* dir_;
  static json* results_;
};
fs::path* StudyQuick::dir_ = nullptr;
json* StudyQuick::results_ = nullptr;

}  // namespace

TEST_F(StudyQuick, WritesTheReportResultsTablesAndRecordings) {
  for (const char* f : {"report.html", "results.json", "report.json", "kalibr_imu.yaml", "tables/table7.csv",
                        "tables/table9.csv", "tables/table12.csv"})
    EXPECT_TRUE(fs::exists(*dir_ / f)) << f;
  for (const auto& e : experiments()) {
    EXPECT_TRUE(fs::exists(*dir_ / "recordings" / (e.name + ".imrec"))) << e.name;
    EXPECT_TRUE((*results_)["experiments"].contains(e.name)) << e.name;
    EXPECT_TRUE((*results_)["experiments"][e.name]["recording_complete"].get<bool>()) << e.name;
  }
  EXPECT_EQ(json::parse(slurp(*dir_ / "results.json")), *results_);
  EXPECT_EQ((*results_)["conclusions"].size(), 4u);
  EXPECT_NE(slurp(*dir_ / "kalibr_imu.yaml").find("gyroscope_noise_density"), std::string::npos);
}

TEST_F(StudyQuick, AccelerometerBiasesAgreeWithTheInjectedErrors) {
  // Each angle's bias (mean − protractor) against the one the emulator's
  // error model predicts: reading = (I+S)(I+M) f + bias + tc (T − 25 °C)
  // + OFS (−3, −3, −5 LSB of 15.6 mg), through the thesis's three-axis
  // formula. The tolerance is the study's type A uncertainty (the type B
  // of the protractor is not an error on the virtual rig) plus the
  // Gauss–Markov wander of the bias (0.5 mg ≈ 0.03°).
  const Loaded rec = load("accel_accuracy");
  const sim::ErrorModels m = sim::resolve_error_models(rec.config.errors);
  const double g = sim::normal_gravity_mps2(rec.config.site.latitude_deg, rec.config.site.height_m);
  const Mat3 gain = (Mat3::Identity() + Mat3(m.accel.scale_error.asDiagonal())) * cross_axis(m.accel.misalignment_rad);
  const Vec3 ofs = Vec3(-3, -3, -5) * 0.0156 * units::kStandardGravity_mps2;
  const auto motion = rec.plan.motion();
  int checked = 0, covered = 0;
  double largest_bias = 0;
  for (const char* axis : {"x", "y"}) {
    const auto ws = rec.plan.in_phase(axis);
    const auto& rows = (*results_)["experiments"]["accel_accuracy"][axis]["angles"];
    ASSERT_EQ(rows.size(), ws.size());
    for (size_t i = 0; i < ws.size(); ++i) {
      const double t_mid = ws[i]->end_s() - 5.0;  // the last 100 readings: the last 10 s
      const Vec3 f = motion->at(from_seconds(t_mid)).orientation.conjugate() * Vec3(0, 0, g);
      const Vec3 a = gain * f + m.accel.bias + m.accel.bias_temperature_coefficient *
                                                   (die_temperature(m.thermal, t_mid) - m.accel.reference_temperature_c) +
                     ofs;
      auto tilt = estimation::thesis_tilt_deg(a, {.range = estimation::AngleRange::PlusMinus180});
      ASSERT_TRUE(tilt.ok());
      const double ref = ws[i]->ref.at("angle_deg").get<double>();
      const double predicted = wrap180((axis[0] == 'x' ? tilt->angle_x_deg : tilt->angle_y_deg) - ref);
      const double bias = rows[i]["bias"].get<double>();
      const double ua = rows[i]["type_a_u"].get<double>();
      EXPECT_NEAR(bias, predicted, 4.0 * ua + 0.06) << axis << " " << ref;
      // The type A interval alone (k for ν = n_eff − 1): how often it holds the predicted bias.
      const double k = stats::coverage_factor(0.95, rows[i]["type_a_dof"].get<double>());
      if (std::abs(bias - predicted) <= k * ua) ++covered;
      largest_bias = std::max(largest_bias, std::abs(predicted));
      ++checked;
    }
  }
  EXPECT_EQ(checked, 34);
  std::printf("type A 95 %% intervals holding the predicted bias: %d of %d\n", covered, checked);
  // Coverage (issue 6: "about 95 % of intervals hold the truth"): of 34
  // intervals at 95 %, at least 29 (P(X ≤ 28) ≈ 1 % for a correct interval, Bin(34, 0.95));
  // the full U adds the protractor's type B, not an error on the virtual rig.
  // Measured with seed 5: 32 of 34.
  EXPECT_GE(covered, 29);
  EXPECT_GT(largest_bias, 0.5);  // the injected errors are visible, so the agreement means something
}

TEST_F(StudyQuick, AccelerometerSigmaAgreesWithTheInjectedNoise) {
  // Per reading: white noise ND·√(ODR/2) per axis (ADXL345 emulator: bandwidth
  // ODR/2 = 50 Hz) and one LSB (1/256 g) of quantisation, across gravity
  // (cos θ on y, sin θ on z for the X angle), through the low-pass
  // y = αx + (1−α)y' whose variance gain is α/(2−α).
  const Loaded rec = load("accel_accuracy");
  const sim::ErrorModels m = sim::resolve_error_models(rec.config.errors);
  const double alpha = 0.35, gain = alpha / (2.0 - alpha);
  const double lsb = units::kStandardGravity_mps2 / 256.0;
  const auto var = [&](int i) {
    const double s = m.accel.noise_density[i] * std::sqrt(50.0);
    return s * s + lsb * lsb / 12.0;
  };
  double ratio_sum = 0;
  int n = 0;
  for (const char* axis : {"x", "y"}) {
    for (const auto& row : (*results_)["experiments"]["accel_accuracy"][axis]["angles"]) {
      const double th = units::deg_to_rad(row["reference"].get<double>());
      const int across = axis[0] == 'x' ? 1 : 0;  // y for the X angle, x for the Y angle
      const double v = (std::pow(std::cos(th), 2) * var(across) + std::pow(std::sin(th), 2) * var(2)) * gain /
                       std::pow(units::kStandardGravity_mps2, 2);
      const double predicted_deg = units::rad_to_deg(std::sqrt(v));
      const double s = row["std_dev"].get<double>();
      ratio_sum += (s * s) / (predicted_deg * predicted_deg);
      ++n;
    }
  }
  const double pooled = ratio_sum / n;
  EXPECT_GT(pooled, 0.8) << "pooled variance ratio";
  EXPECT_LT(pooled, 1.25) << "pooled variance ratio";
}

TEST_F(StudyQuick, GyroDriftFollowsTheInjectedTemperatureCoefficientAndRoundingHidesIt) {
  // After the thesis's start-up bias the rate is off by tc (T(t) − T(bias)):
  // the angle's slope over the hold ≈ its mean over the hold.
  const Loaded rec = load("gyro");
  const sim::ErrorModels m = sim::resolve_error_models(rec.config.errors);
  const auto& drift = (*results_)["experiments"]["gyro"]["drift"];
  ASSERT_EQ(drift.size(), 5u);
  size_t k = 0;
  for (const auto* w : rec.plan.in_phase("rep")) {
    const int ax = w->ref.at("axis").get<std::string>()[0] - 'X';
    const double bias_mid = w->start_s() + 10.0;
    const double hold_start = to_seconds(Nanos(w->ref.at("hold_start_ns").get<int64_t>()));
    double mean = 0;
    for (int i = 0; i < 100; ++i) mean += die_temperature(m.thermal, hold_start + i + 0.5) / 100.0;
    const double predicted = units::rad_to_deg(m.gyro.bias_temperature_coefficient[ax]) *
                             (mean - die_temperature(m.thermal, bias_mid));
    const int rep = w->ref.at("rep").get<int>();
    const json* row = nullptr;
    for (const auto& d : drift)
      if (d["axis"].get<std::string>()[0] - 'X' == ax && d["turn_deg"].get<double>() == w->ref.at("angle_deg").get<double>())
        row = &d;
    ASSERT_NE(row, nullptr);
    const auto& r = (*row)["repetitions"][rep - 1];
    // The Gauss–Markov bias (0.01 °/s, 200 s) moves by ~0.01 °/s over a repetition.
    EXPECT_NEAR(r["slope_dps"].get<double>(), predicted, 0.03) << w->name;
    EXPECT_DOUBLE_EQ(r["rounded_slope_dps"].get<double>(), 0.0) << w->name;
    ++k;
  }
  EXPECT_EQ(k, 15u);  // 5 cases × 3 repetitions (--quick)
  // The first case (X 30°, early in the warm-up) drifts clearly negative, as
  // the thesis's X rows; later cases see a die nearly warm and drift less.
  EXPECT_LT(drift[0]["mean_slope_dps"].get<double>(), -0.02);
}

TEST_F(StudyQuick, AllanRecoversTheInjectedGyroWhiteNoise) {
  const Loaded rec = load("allan");
  const sim::ErrorModels m = sim::resolve_error_models(rec.config.errors);
  const double truth = imulab::testing::emulated_gyro_white_allan(m.gyro.noise_density.x(), 5.0, 0.1,
                                                                  units::kRadPerDeg / 14.375);
  const auto& axes = (*results_)["experiments"]["allan"]["gyroscope"];
  ASSERT_EQ(axes.size(), 3u);
  for (const auto& a : axes) {
    ASSERT_TRUE(a["white_N"]["resolved"].get<bool>());
    const double n = a["white_N"]["value"].get<double>(), u = a["white_N"]["uncertainty"].get<double>();
    EXPECT_NEAR(n, truth, 2.0 * u) << "N " << n << " ± " << u << " truth " << truth;
    EXPECT_LT(u, 0.1 * truth);
  }
}

TEST_F(StudyQuick, FromReproducesTheLiveNumbers) {
  const fs::path again = temp_dir("from");
  StudyOptions o;
  o.out = again;
  o.from = *dir_;
  auto r = run_study(o);
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_EQ(r->results["experiments"], (*results_)["experiments"]);
  EXPECT_EQ(r->results["conclusions"], (*results_)["conclusions"]);
  EXPECT_EQ(r->results["source"], "recordings");
  fs::remove_all(again);
}

TEST(Study, SameSeedSameResultsOtherSeedOtherResultsAndResume) {
  const fs::path a = temp_dir("seed-a"), b = temp_dir("seed-b"), c = temp_dir("seed-c");
  StudyOptions o;
  o.quick = true;
  o.only = {"accel_range", "gyro"};
  o.seed = 3;
  o.out = a;
  ASSERT_TRUE(run_study(o).ok());
  o.out = b;
  ASSERT_TRUE(run_study(o).ok());
  EXPECT_EQ(slurp(a / "results.json"), slurp(b / "results.json"));
  o.seed = 4;
  o.out = c;
  ASSERT_TRUE(run_study(o).ok());
  EXPECT_NE(slurp(a / "results.json"), slurp(c / "results.json"));

  // Resume: the gyro recording cut short (as by a crash), the study run again.
  const fs::path gyro = b / "recordings" / "gyro.imrec";
  fs::resize_file(gyro, fs::file_size(gyro) / 2);
  EXPECT_FALSE(recording_complete(gyro.string(), "gyro"));
  o.seed = 3;
  o.out = b;
  auto r = run_study(o);
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_EQ(r->reused, std::vector<std::string>{"accel_range"});
  EXPECT_EQ(r->recorded, std::vector<std::string>{"gyro"});
  EXPECT_EQ(slurp(a / "results.json"), slurp(b / "results.json"));
  for (const auto& p : {a, b, c}) fs::remove_all(p);
}

TEST(Study, BadInputsAreOneLineErrors) {
  const auto one_line = [](const Error& e) { return e.to_string().find('\n') == std::string::npos; };
  StudyOptions o;
  o.quick = true;
  o.out = temp_dir("bad");
  o.only = {"accel_rnage"};
  auto r = run_study(o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().to_string().find("unknown experiment \"accel_rnage\""), std::string::npos) << r.error().to_string();
  EXPECT_NE(r.error().to_string().find("accel_range"), std::string::npos);  // names the known ones
  EXPECT_TRUE(one_line(r.error()));

  o.only = {"accel_range"};
  o.out = "/proc/imulab-cannot-be-here";
  r = run_study(o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().to_string().find("--out"), std::string::npos) << r.error().to_string();
  EXPECT_TRUE(one_line(r.error()));

  const fs::path empty = temp_dir("empty");
  fs::create_directories(empty);
  o.out = temp_dir("bad-out");
  o.from = empty;
  r = run_study(o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().to_string().find("no study recordings"), std::string::npos) << r.error().to_string();
  EXPECT_TRUE(one_line(r.error()));
  fs::remove_all(empty);
  fs::remove_all(o.out);
}
