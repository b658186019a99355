// Experiment 5: the gyroscope's range (spins up to and past ±2000 °/s), its
// dead zone as a detection threshold (SPEC §4.7), and its drift: turns of
// 30/60/90° about X and 60° about Y and Z, each held for 1000 periods of
// 0.1 s, five repetitions (Table 12, Figures 25–29), fitted as lines with
// the slope's standard error and R², against the angle random walk's N·√t,
// with and without the thesis's rounding of the angle (SPEC §4.7).
#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/units.hpp"
#include "stats/regression.hpp"
#include "study/experiment.hpp"
#include "study/thesis.hpp"

namespace imulab::study {
namespace {

using nlohmann::json;
using record::SensorId;

constexpr double kSpinS = 2.0;
// Past the ±2000 °/s full scale: the 16-bit register holds ±32767 / 14.375
// = ±2279 °/s, so 2200 °/s still reads, 2500 °/s clips.
const double kSpinRates_dps[] = {250.0, 1000.0, 1900.0, 2200.0, 2500.0};
constexpr double kBiasS = 21.0;    // the thesis's first 200 periods, still
constexpr double kHoldS = 100.0;   // 1000 periods of 0.1 s
constexpr double kTurnRate_dps = 30.0;

struct Case {
  char axis;
  double angle_deg;
};
const Case kCases[] = {{'X', 30}, {'X', 60}, {'X', 90}, {'Y', 60}, {'Z', 60}};

int axis_index(char a) { return a == 'X' ? 0 : a == 'Y' ? 1 : 2; }

}  // namespace

Plan gyro_plan(bool quick) {
  PlanBuilder b(Quat::Identity());
  b.hold(3.0);
  for (double r : kSpinRates_dps) {
    b.turn_about(Vec3::UnitZ(), r * kSpinS, r, "spin", fmt::format("{:g} °/s", r), json{{"rate_dps", r}});
    b.hold(2.0);
  }
  b.hold(30.0, "rest", "still", json::object());
  const int reps = quick ? 3 : 5;
  for (const auto& c : kCases)
    for (int k = 0; k < reps; ++k) {
      const Vec3 axis = c.axis == 'X' ? Vec3::UnitX() : c.axis == 'Y' ? Vec3::UnitY() : Vec3::UnitZ();
      const Nanos rep_start = b.now();
      b.hold(kBiasS);
      b.turn_about(axis, c.angle_deg, kTurnRate_dps);
      const Window hold = b.hold(kHoldS);
      b.add_window({"rep", fmt::format("{} {:g}° #{}", c.axis, c.angle_deg, k + 1), rep_start, hold.end,
                    json{{"axis", std::string(1, c.axis)}, {"angle_deg", c.angle_deg}, {"rep", k + 1},
                         {"hold_start_ns", hold.start.count()}}});
      b.turn_about(axis, -c.angle_deg, kTurnRate_dps);
      b.hold(1.0);
    }
  return b.build();
}

Result<Analysis> analyse_gyro(const Loaded& rec, Context&) {
  Analysis out;
  out.section.id = "gyro";
  out.section.title = "5. Gyroscope range, dead zone and drift (Table 12, Figures 25–29)";
  std::vector<const StudySample*> gyro;
  for (const auto& s : rec.samples)
    if (s.sensor == SensorId::Gyro) gyro.push_back(&s);
  const auto rest = rec.plan.in_phase("rest");
  if (rest.empty() || gyro.empty()) return make_error(ErrorKind::InvalidArgument, "gyro: no rest or no gyroscope samples").with_device(rec.path);

  // ---- rest: bias and white noise per axis ----
  std::array<std::vector<double>, 3> rest_dps;
  for (const auto* s : gyro)
    if (s->t >= rest[0]->start + from_seconds(1.0) && s->t <= rest[0]->end)
      for (int a = 0; a < 3; ++a) rest_dps[a].push_back(units::rad_to_deg(s->value[a]));
  std::array<stats::Summary, 3> rest_sum;
  for (int a = 0; a < 3; ++a) {
    IMULAB_TRY_ASSIGN(rest_sum[a], stats::summarise(rest_dps[a]));
  }
  const double tau0 = thesis_options(rec).gyro_period_s;

  // ---- range ----
  {
    report::Table t;
    t.id = "gyro_range";
    t.title = "Gyroscope range: spins about Z against the ±2000 °/s full scale";
    t.caption = "Mean z reading during each 2 s spin, less the rest bias; saturated: readings the driver flagged "
                "at the end of the range (ITG-3200 ±2000 °/s, 14.375 LSB/(°/s), SPEC §1).";
    t.columns = {"true rate [°/s]", "mean reading [°/s]", "error [%]", "saturated readings", "readings"};
    json rows = json::array();
    double range = 0;
    for (const auto* w : rec.plan.in_phase("spin")) {
      const double r = w->ref.at("rate_dps").get<double>();
      double sum = 0;
      size_t n = 0, sat = 0;
      for (const auto* s : gyro)
        if (s->t >= w->start + from_seconds(0.2) && s->t <= w->end - from_seconds(0.1)) {
          sum += units::rad_to_deg(s->value.z()) - rest_sum[2].mean;
          ++n;
          if (s->saturated()) ++sat;
        }
      if (n == 0) continue;
      const double mean = sum / n;
      t.rows.push_back({num(r, 0), num(mean, 1), num(100.0 * (mean - r) / r, 2), num(static_cast<double>(sat), 0),
                        num(static_cast<double>(n), 0)});
      rows.push_back({{"rate_dps", r}, {"mean_dps", mean}, {"saturated", sat}, {"readings", n}});
      if (sat == 0 && std::abs(mean - r) < 0.1 * r) range = std::max(range, r);
    }
    out.section.blocks.push_back(t);
    out.results["range"] = {{"spins", rows}, {"largest_rate_read_dps", range}, {"thesis_dps", thesis::kGyroRange_dps}};
  }

  // ---- dead zone ----
  {
    report::Table t;
    t.id = "gyro_dead_zone";
    t.title = "Gyroscope dead zone as a detection threshold (SPEC §4.7)";
    t.caption = fmt::format(
        "The thesis called 1 LSB (±{:.2f} °/s) the dead zone. A constant rate r is detectable from n readings when "
        "the one-sample t test rejects \"no rate\" at 5 % (and is detected half the time): r ≥ t_0.975(n−1)·s/√n, "
        "with s the rest's standard deviation per reading. Below 1 LSB the noise dithers the quantiser, so "
        "averaging resolves rates far smaller than one LSB.",
        thesis::kGyroDeadZone_dps);
    t.columns = {"axis", "s per reading [°/s]", "n = 2 [°/s]", "n = 10 [°/s]", "n = 100 [°/s]", "n = 1000 [°/s]",
                 "n = 1000, 95 % power [°/s]"};
    json dz = json::array();
    for (int a = 0; a < 3; ++a) {
      std::vector<report::Cell> row{txt(std::string(1, "XYZ"[a])), num(rest_sum[a].std_dev, 4)};
      json j = {{"sigma_dps", rest_sum[a].std_dev}};
      for (size_t n : {2u, 10u, 100u, 1000u}) {
        IMULAB_TRY_ASSIGN(const double th, stats::detection_threshold(n, rest_sum[a].std_dev));
        row.push_back(num(th, 4));
        j[fmt::format("threshold_n{}_dps", n)] = th;
      }
      IMULAB_TRY_ASSIGN(const double p95, stats::detection_threshold(1000, rest_sum[a].std_dev, 0.05, 0.95));
      row.push_back(num(p95, 4));
      j["threshold_n1000_power95_dps"] = p95;
      t.rows.push_back(row);
      dz.push_back(j);
    }
    out.section.blocks.push_back(t);
    out.results["dead_zone"] = {{"axes", dz}, {"thesis_dps", thesis::kGyroDeadZone_dps}};
  }

  // ---- drift ----
  struct RepFit {
    const Window* w;
    stats::LineFit plain, rounded;
    std::vector<double> t, angle, angle_rounded;
  };
  std::vector<RepFit> fits;
  for (const auto* w : rec.plan.in_phase("rep")) {
    const int ax = axis_index(w->ref.at("axis").get<std::string>()[0]);
    const Nanos hold_start(w->ref.at("hold_start_ns").get<int64_t>());
    std::vector<StudySample> part;
    for (const auto& s : rec.samples)
      if (s.t >= w->start && s.t <= w->end) part.push_back(s);
    RepFit r{w, {}, {}, {}, {}, {}};
    for (int rounding = 0; rounding < 2; ++rounding) {
      processing::Options o = thesis_options(rec);  // a fresh start: the first 200 periods are the bias
      o.gyro_rounding = rounding ? estimation::GyroRounding::ThesisNearestDegree : estimation::GyroRounding::None;
      std::vector<double> tt, aa;
      IMULAB_TRY(feed(part, o, [&](const StudySample& s, const processing::Estimate& e) {
                   if (s.sensor == SensorId::Gyro && s.t >= hold_start && e.gyro_angle_deg) {
                     tt.push_back(to_seconds(s.t - hold_start));
                     aa.push_back((*e.gyro_angle_deg)[ax]);
                   }
                 }));
      IMULAB_TRY_ASSIGN(auto fit, stats::fit_line(tt, aa));
      if (rounding) {
        r.rounded = fit;
        r.angle_rounded = aa;
      } else {
        r.plain = fit;
        r.t = tt;
        r.angle = aa;
      }
    }
    fits.push_back(std::move(r));
  }
  report::Table t12;
  t12.id = "table12";
  t12.title = "Table 12 — drift after a turn: the angle's slope over 1000 periods, five repetitions";
  t12.caption = "Per case: the mean slope of the five line fits and their spread (standard deviation between "
                "repetitions), the fits' mean standard error of the slope and R² (of angle against time in the "
                "hold), the angle random walk's 1σ after the 100 s hold (N·√t, N = s·√τ0 from the rest), the "
                "drift over the hold |slope|·100 s, and the slope with the thesis's rounding of the angle to "
                "the nearest degree each period (SPEC §4.7: every rate below 5 °/s at 10 Hz is lost).";
  t12.columns = {"axis", "turn [°]", "slope [°/s]", "between reps [°/s]", "SE of slope [°/s]", "R²",
                 "|slope|·100 s [°]", "ARW N·√100 s [°]", "thesis [°/s]", "slope, rounded [°/s]", "angle held, rounded [°]"};
  json drift = json::array();
  for (const auto& c : kCases) {
    std::vector<const RepFit*> cs;
    for (const auto& f : fits)
      if (f.w->ref.at("axis").get<std::string>()[0] == c.axis && f.w->ref.at("angle_deg").get<double>() == c.angle_deg)
        cs.push_back(&f);
    if (cs.empty()) continue;
    std::vector<double> slopes, rslopes;
    double se = 0, r2 = 0, held_r = 0;
    for (const auto* f : cs) {
      slopes.push_back(f->plain.slope);
      rslopes.push_back(f->rounded.slope);
      se += f->plain.slope_se / cs.size();
      r2 += f->plain.r_squared / cs.size();
      held_r += f->rounded.intercept / cs.size();
    }
    double mean = 0, rmean = 0;
    for (size_t i = 0; i < slopes.size(); ++i) {
      mean += slopes[i] / slopes.size();
      rmean += rslopes[i] / slopes.size();
    }
    double sd = 0;
    for (double s : slopes) sd += (s - mean) * (s - mean);
    sd = slopes.size() > 1 ? std::sqrt(sd / (slopes.size() - 1)) : 0.0;
    const double n_arw = rest_sum[axis_index(c.axis)].std_dev * std::sqrt(tau0);  // °/√s
    const double arw_100 = n_arw * std::sqrt(kHoldS);
    double pub = 0;
    std::string pub_text = "—";
    for (const auto& p : thesis::table12())
      if (p.axis == c.axis && p.turn_deg == c.angle_deg) {
        pub = p.slope_dps;
        pub_text = p.as_printed;
      }
    t12.rows.push_back({txt(std::string(1, c.axis)), num(c.angle_deg, 0), num(mean, 4), num(sd, 4), num(se, 5), num(r2, 3),
                        num(std::abs(mean) * kHoldS, 2), num(arw_100, 3), txt(pub_text), num(rmean, 4), num(held_r, 1)});
    json reps = json::array();
    for (const auto* f : cs)
      reps.push_back({{"slope_dps", f->plain.slope}, {"slope_se_dps", f->plain.slope_se}, {"r_squared", f->plain.r_squared},
                      {"intercept_deg", f->plain.intercept}, {"rounded_slope_dps", f->rounded.slope},
                      {"rounded_intercept_deg", f->rounded.intercept}});
    drift.push_back({{"axis", std::string(1, c.axis)}, {"turn_deg", c.angle_deg}, {"mean_slope_dps", mean},
                     {"slope_sd_between_reps_dps", sd}, {"mean_slope_se_dps", se}, {"mean_r_squared", r2},
                     {"arw_deg_per_sqrt_s", n_arw}, {"arw_after_hold_deg", arw_100},
                     {"drift_over_hold_deg", std::abs(mean) * kHoldS}, {"thesis_slope_dps", pub},
                     {"mean_rounded_slope_dps", rmean}, {"repetitions", reps}});
  }
  out.section.blocks.push_back(report::Paragraph{
      "Each repetition starts the thesis's program afresh: 200 still periods for the bias, then a turn at 30 °/s "
      "and 1000 periods held. The die warms after power-on (the ITG-3200's zero-rate output moves with "
      "temperature), so the bias taken at the start is soon wrong: the angle drifts linearly, far beyond what "
      "white noise alone would do (compare |slope|·100 s with N·√100 s). The slope changes between repetitions "
      "as the die's warm-up slows: the thesis's \"could not be quantified\" is this. Its rounding hides the drift "
      "(the rounded slope is 0) by throwing away every rate below 5 °/s."});
  out.section.blocks.push_back(t12);
  // Figures 25–27: the angle against time, five repetitions, X 90°, Y 60°, Z 60°.
  int fig = 25;
  for (const auto& c : {Case{'X', 90}, Case{'Y', 60}, Case{'Z', 60}}) {
    report::Figure f;
    f.id = fmt::format("figure{}", fig);
    f.title = fmt::format("Figure {} — angle about {} held after a {:g}° turn, every repetition", fig, c.axis, c.angle_deg);
    f.x_label = "time in the hold [s]";
    f.y_label = "integrated angle [°]";
    f.caption = "Each repetition's angle and its fitted line (slope in the legend).";
    for (const auto& r : fits) {
      if (r.w->ref.at("axis").get<std::string>()[0] != c.axis || r.w->ref.at("angle_deg").get<double>() != c.angle_deg) continue;
      report::Series s{fmt::format("#{}: {:+.3f} °/s, R² {:.2f}", r.w->ref.at("rep").get<int>(), r.plain.slope, r.plain.r_squared),
                       {}, {}, {}, {}, report::SeriesStyle::Line};
      for (size_t i = 0; i < r.t.size(); i += 2) {
        s.x.push_back(r.t[i]);
        s.y.push_back(r.angle[i]);
      }
      f.series.push_back(s);
    }
    out.section.blocks.push_back(f);
    ++fig;
  }
  // Figures 28–29: with the thesis's rounding.
  for (const auto& c : {Case{'X', 90}, Case{'Z', 60}}) {
    report::Figure f;
    f.id = fmt::format("figure{}", fig);
    f.title = fmt::format("Figure {} — the same holds about {} with the thesis's rounding to whole degrees", fig, c.axis);
    f.x_label = "time in the hold [s]";
    f.y_label = "integrated angle, rounded [°]";
    f.caption = "The rounded angle stays put: the drift is hidden, and so is every slow real turn.";
    for (const auto& r : fits) {
      if (r.w->ref.at("axis").get<std::string>()[0] != c.axis || r.w->ref.at("angle_deg").get<double>() != c.angle_deg) continue;
      report::Series s{fmt::format("#{} rounded", r.w->ref.at("rep").get<int>()), {}, {}, {}, {}, report::SeriesStyle::Line};
      for (size_t i = 0; i < r.t.size(); i += 2) {
        s.x.push_back(r.t[i]);
        s.y.push_back(r.angle_rounded[i]);
      }
      f.series.push_back(s);
    }
    out.section.blocks.push_back(f);
    ++fig;
  }
  json rest_j = json::array();
  for (int a = 0; a < 3; ++a) rest_j.push_back({{"mean_dps", rest_sum[a].mean}, {"sigma_dps", rest_sum[a].std_dev}});
  out.results["rest"] = rest_j;
  out.results["drift"] = drift;
  return out;
}

}  // namespace imulab::study
