// Experiments 2 and 3: the accelerometer's range (a 360° turn about X and
// about Y, Figures 18–19) and accuracy (100 readings at each of the 17
// protractor angles per axis, Tables 7–9, and a continuous 90° turn with
// its intervals, Figures 20–21), the thesis's statistics beside the
// corrected ones (SPEC §4.1–4.2).
#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/units.hpp"
#include "estimation/angles.hpp"
#include "study/experiment.hpp"
#include "study/thesis.hpp"

namespace imulab::study {
namespace {

using nlohmann::json;
using record::SensorId;

constexpr double kTurnRate_dps = 10.0;  // the range turn: slow enough for the thesis's 0.1 s loop and low-pass

// One reading of one ADXL345 LSB (10-bit, ±2 g: 256 LSB/g, SPEC §1) in the
// tilt angle: a change of 1/256 g across gravity turns the angle by 1/256 rad.
const double kAccelLsbAngle_deg = units::rad_to_deg(1.0 / 256.0);

struct Reading {
  double t_s;
  double x_deg;
  double y_deg;
};

// The thesis's tilt angles after every accelerometer sample.
Result<std::vector<Reading>> tilt_readings(const Loaded& rec, estimation::AngleRange range,
                                           const std::optional<calib::AccelSection>& cal = std::nullopt) {
  processing::Options o = thesis_options(rec);
  o.range = range;
  if (cal) o.calibration.accel = cal;
  std::vector<Reading> out;
  IMULAB_TRY(feed(rec.samples, o, [&](const StudySample& s, const processing::Estimate& e) {
               if (s.sensor == SensorId::Accel && e.tilt_x_deg && e.tilt_y_deg)
                 out.push_back({to_seconds(s.t), *e.tilt_x_deg, *e.tilt_y_deg});
             }));
  return out;
}

}  // namespace

// ---------------------------------------------------------------- range --

Plan accel_range_plan(bool) {
  PlanBuilder b(Quat::Identity());
  b.hold(3.0);
  b.turn_about(Vec3::UnitX(), 360.0, kTurnRate_dps, "x", "360° about X", json{{"rate_dps", kTurnRate_dps}});
  b.hold(3.0);
  b.turn_about(Vec3::UnitY(), 360.0, kTurnRate_dps, "y", "360° about Y", json{{"rate_dps", kTurnRate_dps}});
  b.hold(3.0);
  return b.build();
}

Result<Analysis> analyse_accel_range(const Loaded& rec, Context&) {
  Analysis out;
  out.section.id = "accel_range";
  out.section.title = "2. Accelerometer range (Figures 18–19)";
  out.section.blocks.push_back(report::Paragraph{fmt::format(
      "The board turned a full 360° about its X axis, then about its Y axis, at {} °/s on the virtual rig, the "
      "angles computed by the thesis's method (three-axis formula, the full turn from the sign of a_z, the 0.35 "
      "low-pass) in its 0..360° range.",
      kTurnRate_dps)});
  IMULAB_TRY_ASSIGN(const auto readings, tilt_readings(rec, estimation::AngleRange::ZeroTo360));
  report::Table t;
  t.id = "accel_range";
  t.title = "Accelerometer range: the angles reported over a full turn";
  t.caption = "Lowest and highest angle reported during each turn, the span covered, and the error against the "
              "rig's angle (wrapped difference). The error includes the low-pass filter's lag (α = 0.35 per 0.1 s "
              "period: about (1−α)/α periods, 0.19 s, i.e. ~1.9° at 10 °/s).";
  t.columns = {"axis", "lowest [°]", "highest [°]", "span [°]", "rms error [°]", "max |error| [°]", "thesis"};
  for (const char* axis : {"x", "y"}) {
    const auto ws = rec.plan.in_phase(axis);
    if (ws.empty()) return make_error(ErrorKind::InvalidArgument, "accel_range: no turn about " + std::string(axis));
    const Window& w = *ws[0];
    const double rate = w.ref.value("rate_dps", kTurnRate_dps);
    double lo = 1e9, hi = -1e9, sq = 0, mx = 0;
    size_t n = 0;
    report::Figure f;
    f.id = std::string("figure") + (axis[0] == 'x' ? "18" : "19");
    f.title = fmt::format("Figure {} — a 360° turn about {}: the thesis's angle against the rig's",
                          axis[0] == 'x' ? 18 : 19, axis[0] == 'x' ? "X" : "Y");
    f.x_label = "time in the turn [s]";
    f.y_label = "angle [°]";
    report::Series meas{"measured (thesis method)", {}, {}, {}, {}, report::SeriesStyle::Points};
    report::Series ref{"rig", {}, {}, {}, {}, report::SeriesStyle::Line};
    for (const auto& r : readings) {
      if (r.t_s < w.start_s() || r.t_s > w.end_s()) continue;
      const double v = axis[0] == 'x' ? r.x_deg : r.y_deg;
      // Turning +θ about X rolls right side down: the thesis's X angle; about
      // Y noses down, i.e. a negative Y angle (pitch nose-up positive).
      double truth = rate * (r.t_s - w.start_s()) * (axis[0] == 'x' ? 1.0 : -1.0);
      truth = std::fmod(truth + 720.0, 360.0);
      lo = std::min(lo, v);
      hi = std::max(hi, v);
      const double e = wrap180(v - truth);
      sq += e * e;
      mx = std::max(mx, std::abs(e));
      ++n;
      meas.x.push_back(r.t_s - w.start_s());
      meas.y.push_back(v);
      ref.x.push_back(r.t_s - w.start_s());
      ref.y.push_back(truth);
    }
    if (n == 0) return make_error(ErrorKind::InvalidArgument, "accel_range: no readings in the turn");
    const double rms = std::sqrt(sq / n);
    t.rows.push_back({txt(axis[0] == 'x' ? "X" : "Y"), num(lo, 2), num(hi, 2), num(hi - lo, 2), num(rms, 3), num(mx, 3),
                      txt("0..360° (Figures 18–19)")});
    out.results[axis] = {{"lowest_deg", lo}, {"highest_deg", hi}, {"span_deg", hi - lo}, {"rms_error_deg", rms},
                         {"max_error_deg", mx}, {"readings", n}};
    f.series = {meas, ref};
    f.caption = "Each point one 0.1 s period. The wrap from 360° to 0° is where the turn passes the start.";
    out.section.blocks.push_back(f);
  }
  out.section.blocks.insert(out.section.blocks.begin() + 1, t);
  return out;
}

// ------------------------------------------------------------- accuracy --

Plan accel_accuracy_plan(bool quick) {
  PlanBuilder b(Quat::Identity());
  b.hold(3.0);
  // Each angle: 3 s to get there, 12 s still; the analysis keeps the last
  // 100 readings (the low-pass settles in under a second).
  const double hold_s = quick ? 11.0 : 12.0;
  for (const auto& r : thesis::table7_x()) {
    b.move_to(sim::attitude_from_euler_deg(r.reference_deg, 0, 0), 3.0);
    b.hold(hold_s, "x", fmt::format("X {:g}°", r.reference_deg), json{{"angle_deg", r.reference_deg}});
  }
  b.move_to(Quat::Identity(), 6.0);
  b.hold(3.0);
  for (const auto& r : thesis::table8_y()) {
    // Table 8's Y angles are positive (§6.1); pitch nose-up positive is the
    // thesis's Y angle (atan(a_x / ...)); a rotation about board y by −θ.
    b.move_to(Quat(Eigen::AngleAxisd(-units::deg_to_rad(r.reference_deg), Vec3::UnitY())), 3.0);
    b.hold(hold_s, "y", fmt::format("Y {:g}°", r.reference_deg), json{{"angle_deg", r.reference_deg}});
  }
  b.move_to(Quat::Identity(), 6.0);
  b.hold(5.0);
  // Figures 20–21: a continuous 90° turn, slow (3 °/s) as by hand.
  b.turn_about(Vec3::UnitX(), -90.0, 3.0, "turn_x", "X 0 → −90°", json{{"rate_dps", -3.0}});
  b.hold(3.0);
  b.move_to(Quat::Identity(), 6.0);
  b.hold(5.0);
  b.turn_about(Vec3::UnitY(), -90.0, 3.0, "turn_y", "Y 0 → 90°", json{{"rate_dps", 3.0}});
  b.hold(3.0);
  return b.build();
}

Result<Analysis> analyse_accel_accuracy(const Loaded& rec, Context& ctx) {
  Analysis out;
  out.section.id = "accel_accuracy";
  out.section.title = "3. Accelerometer accuracy (Tables 7–9, Figures 20–21)";
  out.section.blocks.push_back(report::Paragraph{
      "The protractor rig held each of the thesis's 17 angles per axis while 100 readings of the 0.1 s loop were "
      "taken (the thesis's method: three-axis formula, low-pass α = 0.35, the ADXL345 offset registers only). "
      "For each angle: the mean and the standard deviation (the thesis's \"variance\" is a standard deviation, "
      "SPEC §4.1), the Student-t interval of the mean, the prediction interval of one reading, the trueness "
      "(bias = mean − reference) and its GUM expanded uncertainty: type A from the readings, corrected for their "
      "autocorrelation (the low-pass filter makes consecutive readings alike: n_eff < n), type B from the "
      "protractor (0.5° resolution, rectangular: 0.5/√12 = 0.144°) and from the quantisation (one LSB of 3.9 mg "
      "is 0.224° of tilt), Welch–Satterthwaite degrees of freedom and k for 95 %. The thesis's μ ± 2σmax is shown "
      "beside it: it is a statement about precision only, and it misses the bias."});
  IMULAB_TRY_ASSIGN(const auto readings, tilt_readings(rec, estimation::AngleRange::PlusMinus180));
  std::optional<std::vector<Reading>> calibrated;
  if (ctx.ours.accel) {
    IMULAB_TRY_ASSIGN(auto c, tilt_readings(rec, estimation::AngleRange::PlusMinus180, ctx.ours.accel));
    calibrated = std::move(c);
  }
  const auto protractor = stats::rectangular_step("protractor 0.5°", thesis::kProtractorResolution_deg);
  const auto quant = stats::rectangular_step("ADXL345 LSB", kAccelLsbAngle_deg);

  json axes_json = json::object();
  report::Table t9;
  t9.id = "table9";
  t9.title = "Table 9 — the accelerometer's interval: the thesis's method beside the corrected one";
  t9.caption = "Thesis method: ± 2σmax (\"95 %\") and ± 3σmax (\"99.7 %\") from the largest standard deviation of "
               "the axis. Corrected (SPEC §4.2): the largest |bias| over the angles, the largest GUM U95 of a bias, "
               "and the largest 95 % error of one reading (|bias| + k·√(s²(1+1/n) + u_B²)). Computed from the "
               "thesis's own Tables 7–8 and from this study's readings, before and after our calibration.";
  t9.columns = {"axis", "data", "± 2σmax [°]", "± 3σmax [°]", "max |bias| [°]", "max U95 of bias [°]",
                "one reading, 95 % [°]"};
  const std::vector<thesis::AngleRow>* published[] = {&thesis::table7_x(), &thesis::table8_y()};
  const thesis::Table9 published9[] = {thesis::kTable9X, thesis::kTable9Y};

  for (int ai = 0; ai < 2; ++ai) {
    const std::string axis = ai == 0 ? "x" : "y";
    const std::string AX = ai == 0 ? "X" : "Y";
    const auto ws = rec.plan.in_phase(axis);
    if (ws.empty()) return make_error(ErrorKind::InvalidArgument, "accel_accuracy: no protractor angles on " + AX);
    // The readings at each angle: the last 100 of the hold.
    const auto pick = [&](const std::vector<Reading>& all, const Window& w) {
      std::vector<double> v;
      for (const auto& r : all)
        if (r.t_s >= w.start_s() + 1.0 && r.t_s <= w.end_s()) v.push_back(ai == 0 ? r.x_deg : r.y_deg);
      if (v.size() > static_cast<size_t>(thesis::kReadingsPerAngle))
        v.erase(v.begin(), v.end() - thesis::kReadingsPerAngle);
      return v;
    };
    std::vector<std::vector<double>> sets;
    std::vector<double> sigmas;
    for (const auto* w : ws) {
      auto v = pick(readings, *w);
      IMULAB_TRY_ASSIGN(const auto s, stats::summarise(v));
      sigmas.push_back(s.std_dev);
      sets.push_back(std::move(v));
    }
    const thesis::Table9 ours9 = thesis::table9_by_thesis_method(sigmas);
    report::Table t;
    t.id = ai == 0 ? "table7" : "table8";
    t.title = fmt::format("Table {} — accelerometer {} axis: mean, standard deviation and trueness per angle",
                          ai == 0 ? 7 : 8, AX);
    t.caption = "n readings per angle; s is the sample standard deviation (the thesis's column \"variance\"). "
                "The thesis's published mean and σ in the columns beside ours (Table " +
                std::string(ai == 0 ? "7" : "8") + ").";
    t.columns = {"reference [°]", "n", "mean [°]", "s [°]", "thesis mean [°]", "thesis σ [°]", "bias [°]",
                 "thesis bias [°]", "mean 95 % CI [°]", "one reading 95 % PI [°]"};
    report::Table tb;
    tb.id = ai == 0 ? "table7_budget" : "table8_budget";
    tb.title = fmt::format("Uncertainty budget of the {} axis's bias per angle (GUM)", AX);
    tb.caption = "u_A from n_eff readings (autocorrelation-corrected), u_B: protractor 0.144°, quantisation "
                 "0.065°; u_c combined, ν_eff by Welch–Satterthwaite, k = t95(ν_eff), U = k·u_c. Beside it: the "
                 "thesis's interval μ ± 2σmax from the same readings, and the bias after our 12-parameter "
                 "calibration (experiment 1).";
    tb.columns = {"reference [°]", "n_eff", "u_A [°]", "u_B protractor [°]", "u_B quant. [°]", "u_c [°]", "ν_eff",
                  "k", "U95 [°]", "bias ± U [°]", "thesis μ ± 2σmax [°]", "calibrated bias [°]", "calibrated U95 [°]"};
    report::Figure fb;
    fb.id = ai == 0 ? "accel_bias_x" : "accel_bias_y";
    fb.title = fmt::format("Trueness of the {} angle: bias ± U95 per reference angle, ours and the thesis's", AX);
    fb.x_label = "reference angle [°]";
    fb.y_label = "bias = mean − reference [°]";
    report::Series sb{"this study (thesis method) ± U95", {}, {}, {}, {}, report::SeriesStyle::LinePoints};
    report::Series sc{"after our calibration ± U95", {}, {}, {}, {}, report::SeriesStyle::LinePoints};
    report::Series st{"thesis (Table " + std::string(ai == 0 ? "7" : "8") + ")", {}, {}, {}, {},
                      report::SeriesStyle::Points};
    json rows = json::array();
    double max_bias = 0, max_u = 0, max_reading = 0, max_bias_cal = 0, max_reading_cal = 0;
    for (size_t i = 0; i < ws.size(); ++i) {
      const Window& w = *ws[i];
      const double ref = w.ref.at("angle_deg").get<double>();
      stats::BudgetOptions bo;
      bo.type_b = {protractor, quant};
      bo.sigma_max = ours9.sigma_max;
      IMULAB_TRY_ASSIGN(const auto b, stats::uncertainty_budget(sets[i], ref, bo));
      // One reading's 95 % error: the prediction half-width with the type B
      // added in quadrature (same rule as thesis::corrected_from_summary).
      const double up = b.std_dev * std::sqrt(1.0 + 1.0 / b.n);
      const double ur = std::sqrt(up * up + protractor.standard_uncertainty * protractor.standard_uncertainty +
                                  quant.standard_uncertainty * quant.standard_uncertainty);
      const double reading95 = std::abs(b.bias) + 1.96 * ur;
      max_bias = std::max(max_bias, std::abs(b.bias));
      max_u = std::max(max_u, b.expanded_u);
      max_reading = std::max(max_reading, reading95);
      const thesis::AngleRow* pub = nullptr;
      for (const auto& r : *published[ai])
        if (r.reference_deg == ref) pub = &r;
      json row = budget_json(b);
      row["reading_error_95"] = reading95;
      std::optional<stats::UncertaintyBudget> bc;
      if (calibrated) {
        auto v = pick(*calibrated, w);
        IMULAB_TRY_ASSIGN(auto b2, stats::uncertainty_budget(v, ref, bo));
        const double upc = b2.std_dev * std::sqrt(1.0 + 1.0 / b2.n);
        const double urc = std::sqrt(upc * upc + protractor.standard_uncertainty * protractor.standard_uncertainty +
                                     quant.standard_uncertainty * quant.standard_uncertainty);
        max_bias_cal = std::max(max_bias_cal, std::abs(b2.bias));
        max_reading_cal = std::max(max_reading_cal, std::abs(b2.bias) + 1.96 * urc);
        row["calibrated"] = budget_json(b2);
        bc = b2;
      }
      rows.push_back(row);
      t.rows.push_back({num(ref, 0), num(static_cast<double>(b.n), 0), num(b.mean, 3), num(b.std_dev, 3),
                        pub ? num(pub->mean_deg, 3) : txt("—"), pub ? num(pub->sigma_deg, 3) : txt("—"),
                        num(b.bias, 3), pub ? num(pub->mean_deg - pub->reference_deg, 3) : txt("—"),
                        txt(fmt::format("[{:.3f}, {:.3f}]", b.mean_interval.low, b.mean_interval.high)),
                        txt(fmt::format("[{:.3f}, {:.3f}]", b.prediction_interval.low, b.prediction_interval.high))});
      tb.rows.push_back({num(ref, 0), num(b.effective.n_eff, 1), num(b.type_a_u, 4), num(protractor.standard_uncertainty, 4),
                         num(quant.standard_uncertainty, 4), num(b.combined_u, 4),
                         std::isfinite(b.effective_dof) ? num(b.effective_dof, 1) : txt("∞"), num(b.k, 3),
                         num(b.expanded_u, 3),
                         txt(fmt::format("{:.3f} ± {:.3f}", b.bias, b.expanded_u)),
                         txt(fmt::format("{:.3f} ± {:.3f}", b.mean, 2 * b.sigma_max)),
                         bc ? num(bc->bias, 3) : txt("—"), bc ? num(bc->expanded_u, 3) : txt("—")});
      sb.x.push_back(ref);
      sb.y.push_back(b.bias);
      sb.y_low.push_back(b.bias - b.expanded_u);
      sb.y_high.push_back(b.bias + b.expanded_u);
      if (bc) {
        sc.x.push_back(ref);
        sc.y.push_back(bc->bias);
        sc.y_low.push_back(bc->bias - bc->expanded_u);
        sc.y_high.push_back(bc->bias + bc->expanded_u);
      }
      if (pub) {
        st.x.push_back(ref);
        st.y.push_back(pub->mean_deg - pub->reference_deg);
      }
    }
    out.section.blocks.push_back(t);
    out.section.blocks.push_back(tb);
    fb.series = {sb};
    if (calibrated) fb.series.push_back(sc);
    fb.series.push_back(st);
    fb.caption = "The thesis's means sit up to 1° from the protractor (its bias, never reported); the band is our U95.";
    out.section.blocks.push_back(fb);

    IMULAB_TRY_ASSIGN(const auto from_thesis, thesis::corrected_from_summary(*published[ai], thesis::kReadingsPerAngle,
                                                                             kAccelLsbAngle_deg));
    std::vector<double> pub_sigmas;
    for (const auto& r : *published[ai]) pub_sigmas.push_back(r.sigma_deg);
    const thesis::Table9 pub_by_method = thesis::table9_by_thesis_method(pub_sigmas);
    t9.rows.push_back({txt(AX), txt("thesis, as published"), num(published9[ai].plus_minus_95, 3),
                       num(published9[ai].plus_minus_99_7, 3), txt("—"), txt("—"), txt("—")});
    t9.rows.push_back({txt(AX), txt("thesis's Tables 7–8, recomputed"), num(pub_by_method.plus_minus_95, 3),
                       num(pub_by_method.plus_minus_99_7, 3), num(from_thesis.max_abs_bias_deg, 3),
                       num(from_thesis.max_expanded_u_deg, 3), num(from_thesis.max_reading_error_95_deg, 3)});
    t9.rows.push_back({txt(AX), txt("this study, thesis method"), num(ours9.plus_minus_95, 3),
                       num(ours9.plus_minus_99_7, 3), num(max_bias, 3), num(max_u, 3), num(max_reading, 3)});
    if (calibrated)
      t9.rows.push_back({txt(AX), txt("this study, after our calibration"), txt("—"), txt("—"), num(max_bias_cal, 3),
                         txt("—"), num(max_reading_cal, 3)});
    axes_json[axis] = {{"angles", rows},
                       {"thesis_method", {{"sigma_max", ours9.sigma_max}, {"pm95", ours9.plus_minus_95}, {"pm99_7", ours9.plus_minus_99_7}}},
                       {"max_abs_bias_deg", max_bias},
                       {"max_expanded_u95_deg", max_u},
                       {"max_reading_error_95_deg", max_reading},
                       {"calibrated_max_abs_bias_deg", calibrated ? json(max_bias_cal) : json(nullptr)},
                       {"calibrated_max_reading_error_95_deg", calibrated ? json(max_reading_cal) : json(nullptr)},
                       {"thesis_data_by_our_method",
                        {{"max_abs_bias_deg", from_thesis.max_abs_bias_deg},
                         {"max_expanded_u95_deg", from_thesis.max_expanded_u_deg},
                         {"max_reading_error_95_deg", from_thesis.max_reading_error_95_deg},
                         {"pm95", pub_by_method.plus_minus_95},
                         {"pm99_7", pub_by_method.plus_minus_99_7}}}};

    // Figures 20–21: the continuous 90° turn, each reading with the
    // thesis's ±2σmax bar and with ours (the one-reading 95 % error).
    const auto turn = rec.plan.in_phase("turn_" + axis);
    if (!turn.empty()) {
      const Window& w = *turn[0];
      const double rate = w.ref.value("rate_dps", 3.0);
      report::Figure f;
      f.id = ai == 0 ? "figure20" : "figure21";
      f.title = fmt::format("Figure {} — a continuous 90° turn about {}: readings with the thesis's and our intervals",
                            ai == 0 ? 20 : 21, AX);
      f.caption = fmt::format("Every reading of the 0.1 s loop. Thesis: ± 2σmax = ± {:.3f}° around the reading "
                              "(precision only). Ours: ± the 95 % error of one reading, {:.3f}° (bias included). "
                              "The rig's angle is the line; the filter's lag shows at 3 °/s as ~0.6°.",
                              ours9.plus_minus_95, max_reading);
      f.x_label = "time in the turn [s]";
      f.y_label = AX + " angle [°]";
      report::Series a{"reading ± 2σmax (thesis)", {}, {}, {}, {}, report::SeriesStyle::Points};
      report::Series c{"reading ± 95 % error (ours)", {}, {}, {}, {}, report::SeriesStyle::Points};
      report::Series r{"rig", {}, {}, {}, {}, report::SeriesStyle::Line};
      size_t k = 0;
      for (const auto& x : readings) {
        if (x.t_s < w.start_s() || x.t_s > w.end_s() + 2.0) continue;
        if (k++ % 5 != 0) continue;  // every 5th reading keeps the bars apart
        const double v = ai == 0 ? x.x_deg : x.y_deg;
        const double tt = x.t_s - w.start_s();
        a.x.push_back(tt);
        a.y.push_back(v);
        a.y_low.push_back(v - ours9.plus_minus_95);
        a.y_high.push_back(v + ours9.plus_minus_95);
        c.x.push_back(tt);
        c.y.push_back(v);
        c.y_low.push_back(v - max_reading);
        c.y_high.push_back(v + max_reading);
        r.x.push_back(tt);
        r.y.push_back(rate * std::min(tt, w.end_s() - w.start_s()));
      }
      f.series = {a, c, r};
      out.section.blocks.push_back(f);
    }
  }
  out.section.blocks.push_back(t9);
  out.results = axes_json;
  return out;
}

}  // namespace imulab::study
