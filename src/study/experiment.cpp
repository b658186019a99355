#include "study/experiment.hpp"

#include <cmath>

#include "core/units.hpp"
#include "estimation/angles.hpp"
#include "replay/replay.hpp"

namespace imulab::study {

using nlohmann::json;

const std::vector<Experiment>& experiments() {
  // Acquisition: the thesis's 0.1 s loop for its own experiments (SPEC §1:
  // every reading it analysed was one period of that loop); the magnetometer
  // at 15 Hz so that each period has a fresh reading (the thesis's 100
  // readings per 10 s step); the noise recording with the gyroscope at
  // 10 Hz (one sample a period, τ0 = 0.1 s); fusion at each chip's rate.
  static const std::vector<Experiment> list{
      {"calibration", "1. Calibration of the three sensors (Tables 3–6)", {true, 7, 3.0}, calibration_plan,
       analyse_calibration},
      {"accel_range", "2. Accelerometer range (Figures 18–19)", {true, 7, 3.0}, accel_range_plan, analyse_accel_range},
      {"accel_accuracy", "3. Accelerometer accuracy (Tables 7–9, Figures 20–21)", {true, 7, 3.0}, accel_accuracy_plan,
       analyse_accel_accuracy},
      {"mag", "4. Magnetometer range and accuracy (Tables 10–11, Figures 22–24)", {true, 7, 15.0}, mag_plan,
       analyse_mag},
      {"gyro", "5. Gyroscope range, dead zone and drift (Table 12, Figures 25–29)", {true, 7, 3.0}, gyro_plan,
       analyse_gyro},
      {"allan", "6a. Noise: a long static recording and its Allan deviation", {true, 99, 3.0}, allan_plan,
       analyse_allan},
      {"fusion", "6b. The fused orientation's error on the rig", {false, 7, 15.0}, fusion_plan, analyse_fusion},
  };
  return list;
}

const Experiment* find_experiment(const std::string& name) {
  for (const auto& e : experiments())
    if (e.name == name) return &e;
  return nullptr;
}

Status feed(const std::vector<StudySample>& samples, const processing::Options& options, const SampleFn& on) {
  IMULAB_TRY_ASSIGN(auto p, processing::Processor::create(options));
  for (const auto& s : samples) {
    if (!p.feed(s.record()).ok()) continue;
    if (on) on(s, p.estimate());
  }
  return {};
}

double declination_deg(const Loaded& rec) {
  if (rec.emulated) {
    const auto& site = rec.config.site;
    auto d = estimation::wmm_declination_deg(site.latitude_deg, site.longitude_deg, site.height_m / 1000.0,
                                             site.decimal_year);
    if (d.ok()) return *d;
  }
  return estimation::kTeruel2016Declination_deg;
}

namespace {
double gyro_period(const Loaded& rec) {
  for (const auto& [k, v] : rec.header.extra)
    if (k == replay::kScheduleKey && v == "thesis") return 0.1;
  const auto* chip = rec.header.chip(record::SensorId::Gyro);
  return chip != nullptr && chip->output_rate_hz > 0 ? 1.0 / chip->output_rate_hz : 0.1;
}
}  // namespace

processing::Options thesis_options(const Loaded& rec) {
  processing::Options o;
  o.method = processing::Method::Thesis;
  o.gyro_period_s = gyro_period(rec);
  o.declination_deg = declination_deg(rec);
  return o;
}

processing::Options product_options(const Loaded& rec) {
  processing::Options o = thesis_options(rec);
  o.method = processing::Method::Product;
  return o;
}

double truth_heading_deg(const Quat& q) {
  const Vec3 x = q * Vec3::UnitX();  // ENU
  double h = units::rad_to_deg(std::atan2(x.x(), x.y()));
  if (h < 0) h += 360.0;
  return h;
}

double angle_between_deg(const Quat& a, const Quat& b) {
  const double d = std::min(1.0, std::abs(a.normalized().dot(b.normalized())));
  return units::rad_to_deg(2.0 * std::acos(d));
}

double wrap180(double deg) {
  double r = std::fmod(deg + 180.0, 360.0);
  if (r < 0) r += 360.0;
  return r - 180.0;
}

json budget_json(const stats::UncertaintyBudget& b) {
  json tb = json::array();
  for (const auto& c : b.type_b) tb.push_back({{"name", c.name}, {"u", c.standard_uncertainty}});
  const auto iv = [](const stats::Interval& i) { return json::array({i.low, i.high}); };
  return {{"n", b.n},
          {"mean", b.mean},
          {"std_dev", b.std_dev},
          {"reference", b.reference},
          {"bias", b.bias},
          {"mean_interval_95", iv(b.mean_interval)},
          {"prediction_interval_95", iv(b.prediction_interval)},
          {"n_eff", b.effective.n_eff},
          {"rho1", b.effective.rho1},
          {"type_a_u", b.type_a_u},
          {"type_a_dof", b.type_a_dof},
          {"type_b", tb},
          {"combined_u", b.combined_u},
          {"effective_dof", std::isfinite(b.effective_dof) ? json(b.effective_dof) : json("inf")},
          {"k95", b.k},
          {"expanded_u95", b.expanded_u},
          {"bias_interval_95", iv(b.bias_interval)},
          {"thesis_2sigma_max", iv(b.thesis_2sigma)},
          {"thesis_3sigma_max", iv(b.thesis_3sigma)}};
}

}  // namespace imulab::study
