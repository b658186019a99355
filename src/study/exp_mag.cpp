// Experiment 4: the magnetometer's range (a level 360° turn, Figure 22) and
// accuracy (a 10° step every 10 s through the circle, 100 readings per step
// with the transitions removed automatically; Tables 10–11, Figures 23–24).
#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/units.hpp"
#include "study/experiment.hpp"
#include "study/thesis.hpp"

namespace imulab::study {
namespace {

using nlohmann::json;
using record::SensorId;

constexpr double kStepDeg = 10.0;
constexpr double kStepHoldS = 10.0;  // still after each 1 s turn: 100 readings of the 0.1 s loop
constexpr double kStepMoveS = 1.0;
constexpr int kSteps = 36;
// Automatic transition removal: consecutive headings closer than this are
// "still" (at 15 Hz a reading's heading σ is ~0.1°, so a difference of two
// is within 0.6° at 4σ; a 10 °/s turn moves 1° a reading); runs of at least
// kMinRun readings are steps.
constexpr double kStillJumpDeg = 0.6;
constexpr size_t kMinRun = 50;

struct Heading {
  double t_s;
  double deg;
};

Result<std::vector<Heading>> headings(const Loaded& rec, processing::Options o) {
  o.range = estimation::AngleRange::ZeroTo360;
  std::vector<Heading> out;
  IMULAB_TRY(feed(rec.samples, o, [&](const StudySample& s, const processing::Estimate& e) {
               if (s.sensor == SensorId::Mag && e.heading_deg) out.push_back({to_seconds(s.t), *e.heading_deg});
             }));
  return out;
}

// Runs of still readings (the transitions removed), each as [first, last] indices.
std::vector<std::pair<size_t, size_t>> still_runs(const std::vector<Heading>& h, size_t from, size_t to) {
  std::vector<std::pair<size_t, size_t>> runs;
  size_t start = from;
  for (size_t i = from + 1; i <= to; ++i) {
    const bool still = i < to && std::abs(wrap180(h[i].deg - h[i - 1].deg)) < kStillJumpDeg;
    if (!still) {
      if (i - start >= kMinRun) runs.push_back({start, i - 1});
      start = i;
    }
  }
  return runs;
}

// Readings near 0/360 unwrapped around the reference so that the mean means something.
double near(double v, double ref) { return ref + wrap180(v - ref); }

}  // namespace

Plan mag_plan(bool) {
  // Level, heading 0 (board x to true north).
  const Quat north = sim::attitude_from_euler_deg(0, 0, 0);
  PlanBuilder b(north);
  b.hold(3.0);
  // Turning about board +z (up) is counter-clockwise seen from above: the heading falls.
  b.turn_about(Vec3::UnitZ(), 360.0, 10.0, "turn", "360° about Z", json{{"rate_dps", 10.0}});
  b.hold(3.0);
  for (int k = 0; k < kSteps; ++k) {
    b.turn_about(Vec3::UnitZ(), kStepDeg, kStepDeg / kStepMoveS);
    b.hold(kStepHoldS, "step", fmt::format("step {}", k + 1),
           json{{"heading_deg", truth_heading_deg(b.orientation())}});
  }
  return b.build();
}

Result<Analysis> analyse_mag(const Loaded& rec, Context& ctx) {
  Analysis out;
  out.section.id = "mag";
  out.section.title = "4. Magnetometer range and accuracy (Tables 10–11, Figures 22–24)";
  out.section.blocks.push_back(report::Paragraph{fmt::format(
      "The board level on a turntable: a full turn, then a {}° step every {} s ({} s to turn, {} s still) round the "
      "circle. Headings by the thesis's method (level formula atan2(B_y, B_x), its min/max iron correction from "
      "experiment 1, declination {:.2f}° from WMM2025 at the site) and by the product's (tilt-compensated, the "
      "ellipsoid calibration). The transitions are removed automatically: a step is a run of at least {} "
      "readings none of which differs from the previous by {}° or more; its last 100 readings are used.",
      kStepDeg, kStepHoldS + kStepMoveS, kStepMoveS, kStepHoldS, declination_deg(rec), kMinRun, kStillJumpDeg)});
  processing::Options to = thesis_options(rec);
  if (ctx.thesis_mag) to.calibration.mag = ctx.thesis_mag;
  processing::Options po = product_options(rec);
  po.calibration = ctx.ours;
  po.calibration.gyro.reset();
  IMULAB_TRY_ASSIGN(const auto th, headings(rec, to));
  IMULAB_TRY_ASSIGN(const auto pr, headings(rec, po));
  const auto motion = rec.plan.motion();

  // ---- range ----
  const auto turn = rec.plan.in_phase("turn");
  if (turn.empty()) return make_error(ErrorKind::InvalidArgument, "mag: no range turn in the recording");
  {
    report::Figure f;
    f.id = "figure22";
    f.title = "Figure 22 — a 360° turn: the thesis's heading against the rig's";
    f.x_label = "time in the turn [s]";
    f.y_label = "heading [°]";
    f.caption = "Each point one magnetometer reading (the 0.1 s loop). The heading covers 0..360°.";
    report::Series m{"measured (thesis method)", {}, {}, {}, {}, report::SeriesStyle::Points};
    report::Series r{"rig", {}, {}, {}, {}, report::SeriesStyle::Line};
    double lo = 1e9, hi = -1e9, sq = 0;
    size_t n = 0;
    for (const auto& h : th) {
      if (h.t_s < turn[0]->start_s() || h.t_s > turn[0]->end_s()) continue;
      const double truth = truth_heading_deg(motion->at(from_seconds(h.t_s)).orientation);
      m.x.push_back(h.t_s - turn[0]->start_s());
      m.y.push_back(h.deg);
      r.x.push_back(h.t_s - turn[0]->start_s());
      r.y.push_back(truth);
      lo = std::min(lo, h.deg);
      hi = std::max(hi, h.deg);
      const double e = wrap180(h.deg - truth);
      sq += e * e;
      ++n;
    }
    if (n == 0) return make_error(ErrorKind::InvalidArgument, "mag: no readings in the range turn");
    f.series = {m, r};
    out.section.blocks.push_back(f);
    out.results["range"] = {{"lowest_deg", lo}, {"highest_deg", hi}, {"rms_error_deg", std::sqrt(sq / n)}, {"readings", n}};
  }

  // ---- accuracy: steps found in the data, matched to the rig's windows ----
  const auto steps = rec.plan.in_phase("step");
  if (steps.empty()) return make_error(ErrorKind::InvalidArgument, "mag: no steps in the recording");
  const auto index_at = [](const std::vector<Heading>& h, double t) {
    return static_cast<size_t>(std::lower_bound(h.begin(), h.end(), t, [](const Heading& a, double x) { return a.t_s < x; }) - h.begin());
  };
  // A reading's heading quantum: one LSB (1/1370 G = 0.073 µT at ±0.88 Ga,
  // SPEC §1) across the horizontal field H turns the heading by LSB/H rad.
  double h_uT = 0.0;
  {
    size_t n = 0;
    for (const auto& s : rec.samples)
      if (s.sensor == SensorId::Mag && s.t >= steps.front()->start) {
        const Vec3 c = ctx.ours.mag ? ctx.ours.mag->apply(s.value) : s.value;
        h_uT += std::hypot(c.x(), c.y());
        ++n;
      }
    h_uT = n ? h_uT / n : 25.0;
  }
  const double lsb_deg = units::rad_to_deg((100.0 / 1370.0) / h_uT);
  const auto protractor = stats::rectangular_step("protractor 0.5°", thesis::kProtractorResolution_deg);
  const auto quant = stats::rectangular_step("HMC5883L LSB", lsb_deg);

  struct Step {
    const Window* w;
    std::vector<double> thesis, product;
  };
  std::vector<Step> found;
  const size_t from = index_at(th, steps.front()->start_s() - kStepMoveS), to_i = th.size();
  for (const auto& [a, b] : still_runs(th, from, to_i)) {
    const double mid = 0.5 * (th[a].t_s + th[b].t_s);
    const Window* w = nullptr;
    for (const auto* s : steps)
      if (mid >= s->start_s() && mid <= s->end_s()) w = s;
    if (w == nullptr) continue;
    const double ref = w->ref.at("heading_deg").get<double>();
    Step st{w, {}, {}};
    const size_t first = b + 1 >= static_cast<size_t>(thesis::kReadingsPerAngle) + a ? b + 1 - thesis::kReadingsPerAngle : a;
    for (size_t i = first; i <= b; ++i) st.thesis.push_back(near(th[i].deg, ref));
    for (const auto& h : pr)
      if (h.t_s >= th[first].t_s && h.t_s <= th[b].t_s) st.product.push_back(near(h.deg, ref));
    found.push_back(std::move(st));
  }
  std::vector<double> sigmas;
  for (const auto& s : found) {
    IMULAB_TRY_ASSIGN(const auto sm, stats::summarise(s.thesis));
    sigmas.push_back(sm.std_dev);
  }
  const thesis::Table9 ours11 = thesis::table9_by_thesis_method(sigmas);
  report::Table t10;
  t10.id = "table10";
  t10.title = "Table 10 — magnetometer heading per step: mean, standard deviation, trueness and its uncertainty";
  t10.caption = fmt::format("{} of {} steps found in the data. u_B: the turntable's protractor (0.144°) and the "
                            "heading quantum of one LSB across H = {:.1f} µT ({:.3f}°, rectangular). The thesis's σ "
                            "per step (its Table 10, same order of steps; its reference headings were not "
                            "published) beside ours.",
                            found.size(), steps.size(), h_uT, lsb_deg);
  t10.columns = {"reference [°]", "n", "mean [°]", "s [°]", "thesis σ [°]", "bias [°]", "n_eff", "U95 [°]",
                 "bias ± U [°]", "thesis μ ± 2σmax [°]", "product bias [°]", "product U95 [°]"};
  json rows = json::array();
  double max_bias = 0, max_u = 0, max_reading = 0, max_bias_p = 0, max_reading_p = 0;
  const auto& pub = thesis::table10_heading();
  report::Figure fb;
  fb.id = "mag_bias";
  fb.title = "Heading trueness per step: bias ± U95, thesis method and product";
  fb.x_label = "reference heading [°]";
  fb.y_label = "bias [°]";
  report::Series sb{"thesis method ± U95", {}, {}, {}, {}, report::SeriesStyle::LinePoints};
  report::Series sp{"product (ellipsoid, tilt-compensated) ± U95", {}, {}, {}, {}, report::SeriesStyle::LinePoints};
  for (size_t i = 0; i < found.size(); ++i) {
    const double ref = found[i].w->ref.at("heading_deg").get<double>();
    stats::BudgetOptions bo;
    bo.type_b = {protractor, quant};
    bo.sigma_max = ours11.sigma_max;
    IMULAB_TRY_ASSIGN(const auto b, stats::uncertainty_budget(found[i].thesis, ref, bo));
    IMULAB_TRY_ASSIGN(const auto bp, stats::uncertainty_budget(found[i].product, ref, bo));
    const auto reading95 = [&](const stats::UncertaintyBudget& x) {
      const double up = x.std_dev * std::sqrt(1.0 + 1.0 / x.n);
      return std::abs(x.bias) + 1.96 * std::sqrt(up * up + protractor.standard_uncertainty * protractor.standard_uncertainty +
                                                 quant.standard_uncertainty * quant.standard_uncertainty);
    };
    max_bias = std::max(max_bias, std::abs(b.bias));
    max_u = std::max(max_u, b.expanded_u);
    max_reading = std::max(max_reading, reading95(b));
    max_bias_p = std::max(max_bias_p, std::abs(bp.bias));
    max_reading_p = std::max(max_reading_p, reading95(bp));
    json row = budget_json(b);
    row["product"] = budget_json(bp);
    rows.push_back(row);
    t10.rows.push_back({num(ref, 1), num(static_cast<double>(b.n), 0), num(b.mean, 3), num(b.std_dev, 3),
                        i < pub.size() ? num(pub[i].sigma_deg, 3) : txt("—"), num(b.bias, 3), num(b.effective.n_eff, 1),
                        num(b.expanded_u, 3), txt(fmt::format("{:.3f} ± {:.3f}", b.bias, b.expanded_u)),
                        txt(fmt::format("{:.3f} ± {:.3f}", b.mean, 2 * b.sigma_max)), num(bp.bias, 3),
                        num(bp.expanded_u, 3)});
    sb.x.push_back(ref);
    sb.y.push_back(b.bias);
    sb.y_low.push_back(b.bias - b.expanded_u);
    sb.y_high.push_back(b.bias + b.expanded_u);
    sp.x.push_back(ref);
    sp.y.push_back(bp.bias);
    sp.y_low.push_back(bp.bias - bp.expanded_u);
    sp.y_high.push_back(bp.bias + bp.expanded_u);
  }
  // The figure's x must increase for a line: sort both by reference.
  for (auto* s : {&sb, &sp}) {
    std::vector<size_t> idx(s->x.size());
    for (size_t i = 0; i < idx.size(); ++i) idx[i] = i;
    std::sort(idx.begin(), idx.end(), [&](size_t a, size_t b) { return s->x[a] < s->x[b]; });
    report::Series sorted{s->label, {}, {}, {}, {}, s->style};
    for (size_t i : idx) {
      sorted.x.push_back(s->x[i]);
      sorted.y.push_back(s->y[i]);
      sorted.y_low.push_back(s->y_low[i]);
      sorted.y_high.push_back(s->y_high[i]);
    }
    *s = sorted;
  }
  out.section.blocks.push_back(t10);
  fb.series = {sb, sp};
  fb.caption = "The thesis's min/max leaves a heading error that varies round the circle (the soft iron is only "
               "partly undone, the hard iron's z ignored); σ alone, its Table 11, cannot show it.";
  out.section.blocks.push_back(fb);

  std::vector<double> pub_sigmas;
  for (const auto& r : pub) pub_sigmas.push_back(r.sigma_deg);
  const thesis::Table9 pub11 = thesis::table9_by_thesis_method(pub_sigmas);
  report::Table t11;
  t11.id = "table11";
  t11.title = "Table 11 — the magnetometer's interval: the thesis's method beside the corrected one";
  t11.caption = "As Table 9. The thesis's published σmax 0.079° gives its ± 0.158° / ± 0.237° (it printed 0.1576 / 0.2364).";
  t11.columns = {"data", "± 2σmax [°]", "± 3σmax [°]", "max |bias| [°]", "max U95 of bias [°]", "one reading, 95 % [°]"};
  t11.rows.push_back({txt("thesis, as published"), num(thesis::kTable11.plus_minus_95, 4), num(thesis::kTable11.plus_minus_99_7, 4),
                      txt("—"), txt("—"), txt("—")});
  t11.rows.push_back({txt("thesis's Table 10, recomputed"), num(pub11.plus_minus_95, 4), num(pub11.plus_minus_99_7, 4),
                      txt("— (no reference)"), txt("—"), txt("—")});
  t11.rows.push_back({txt("this study, thesis method"), num(ours11.plus_minus_95, 4), num(ours11.plus_minus_99_7, 4),
                      num(max_bias, 3), num(max_u, 3), num(max_reading, 3)});
  t11.rows.push_back({txt("this study, product"), txt("—"), txt("—"), num(max_bias_p, 3), txt("—"), num(max_reading_p, 3)});
  out.section.blocks.push_back(t11);

  // Figures 23–24: a 90° stretch of the steps with the intervals; one step enlarged.
  if (found.size() >= 10) {
    report::Figure f;
    f.id = "figure23";
    f.title = "Figure 23 — nine steps (90°): readings with the thesis's ± 3σmax and with our 95 % error";
    f.x_label = "time [s]";
    f.y_label = "heading [°]";
    report::Series a{"reading ± 3σmax (thesis)", {}, {}, {}, {}, report::SeriesStyle::Points};
    report::Series c{"reading ± 95 % error (ours)", {}, {}, {}, {}, report::SeriesStyle::Points};
    report::Series r{"rig", {}, {}, {}, {}, report::SeriesStyle::Line};
    const double t0 = found[0].w->start_s() - kStepMoveS, t1 = found[9].w->end_s();
    for (const auto& h : th) {
      if (h.t_s < t0 || h.t_s > t1) continue;
      const double truth = truth_heading_deg(motion->at(from_seconds(h.t_s)).orientation);
      const double v = near(h.deg, truth);
      a.x.push_back(h.t_s);
      a.y.push_back(v);
      a.y_low.push_back(v - ours11.plus_minus_99_7);
      a.y_high.push_back(v + ours11.plus_minus_99_7);
      c.x.push_back(h.t_s);
      c.y.push_back(v);
      c.y_low.push_back(v - max_reading);
      c.y_high.push_back(v + max_reading);
      r.x.push_back(h.t_s);
      r.y.push_back(truth);
    }
    f.series = {a, c, r};
    f.caption = "The thesis's bar is too small to see (Figure 24 enlarges it); ours holds the bias too.";
    out.section.blocks.push_back(f);
    report::Figure z = f;
    z.id = "figure24";
    z.title = "Figure 24 — one step enlarged";
    const double s0 = found[4].w->start_s(), s1 = found[4].w->end_s();
    for (auto& s : z.series) {
      report::Series k{s.label, {}, {}, {}, {}, s.style};
      for (size_t i = 0; i < s.x.size(); ++i)
        if (s.x[i] >= s0 && s.x[i] <= s1) {
          k.x.push_back(s.x[i]);
          k.y.push_back(s.y[i]);
          if (!s.y_low.empty()) {
            k.y_low.push_back(s.y_low[i]);
            k.y_high.push_back(s.y_high[i]);
          }
        }
      s = k;
    }
    z.caption = "At the thesis's scale the protractor (0.5°) could not resolve the interval; the bias is larger.";
    out.section.blocks.push_back(z);
  }
  out.results["steps_found"] = found.size();
  out.results["steps_planned"] = steps.size();
  out.results["steps"] = rows;
  out.results["heading_lsb_deg"] = lsb_deg;
  out.results["horizontal_field_uT"] = h_uT;
  out.results["thesis_method"] = {{"sigma_max", ours11.sigma_max}, {"pm95", ours11.plus_minus_95}, {"pm99_7", ours11.plus_minus_99_7}};
  out.results["max_abs_bias_deg"] = max_bias;
  out.results["max_expanded_u95_deg"] = max_u;
  out.results["max_reading_error_95_deg"] = max_reading;
  out.results["product_max_abs_bias_deg"] = max_bias_p;
  out.results["product_max_reading_error_95_deg"] = max_reading_p;
  return out;
}

}  // namespace imulab::study
