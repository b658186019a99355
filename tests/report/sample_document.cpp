#include "sample_document.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "stats/allan.hpp"

namespace imulab::report::sample {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Allan deviation of seeded gyro noise with a known angle random walk
// N = 0.01 °/√s and rate random walk K = 0.0005 °/s/√s, sampled at 100 Hz:
// σ(τ) = sqrt(N²/τ + K²τ/3) (IEEE Std 952 Annex C), the line the curve
// must follow.
Figure allan_figure() {
  const double tau0 = 0.01, n_arw = 0.01, k_rrw = 0.0005;
  std::mt19937_64 rng(6);
  std::normal_distribution<double> normal;
  std::vector<double> rate(200'000);
  double walk = 0.0;
  for (auto& r : rate) {
    walk += k_rrw * std::sqrt(tau0) * normal(rng);
    r = n_arw / std::sqrt(tau0) * normal(rng) + walk;
  }
  Figure f{.id = "allan-gyro-x",
           .title = "Figure A1 — overlapping Allan deviation, gyroscope X",
           .caption = "68.3 % chi-squared intervals from the equivalent degrees of freedom (NIST SP 1065 Table 5); "
                      "the injected model σ(τ) = √(N²/τ + K²τ/3).",
           .x_label = "averaging time τ [s]",
           .y_label = "Allan deviation [°/s]",
           .log_x = true,
           .log_y = true};
  auto curve = stats::overlapping_allan(rate, tau0, {.points_per_decade = 8});
  Series measured{.label = "measured", .style = SeriesStyle::LinePoints};
  Series model{.label = "injected model", .style = SeriesStyle::Line};
  if (curve.ok()) {
    for (const auto& p : curve->points) {
      measured.x.push_back(p.tau_s);
      measured.y.push_back(p.adev);
      measured.y_low.push_back(p.interval.low);
      measured.y_high.push_back(p.interval.high);
    }
  }
  // The model on its own τ grid (different x from the measured series).
  for (double t = tau0; t <= 600.0; t *= 1.5) {
    model.x.push_back(t);
    model.y.push_back(std::sqrt(n_arw * n_arw / t + k_rrw * k_rrw * t / 3.0));
  }
  f.series = {measured, model};
  return f;
}

// A turn of the magnetometer through the circle: hard iron (offset) and soft
// iron (scale, shear) make an ellipse; the calibration maps it back to a
// circle of the local horizontal field (as thesis Figures 8–9).
Figure ellipse_figure() {
  std::mt19937_64 rng(8);
  std::normal_distribution<double> noise(0.0, 0.25);
  Series raw{.label = "raw", .style = SeriesStyle::Points};
  Series corrected{.label = "calibrated", .style = SeriesStyle::Points};
  const double h = 20.0;  // µT
  for (int i = 0; i < 360; ++i) {
    const double a = i * std::numbers::pi / 180.0;
    const double cx = h * std::cos(a), cy = h * std::sin(a);
    raw.x.push_back(12.0 + 1.25 * cx + 0.2 * cy + noise(rng));
    raw.y.push_back(-7.0 + 0.8 * cy + noise(rng));
    corrected.x.push_back(cx + noise(rng));
    corrected.y.push_back(cy + noise(rng));
  }
  return Figure{.id = "mag-ellipse",
                .title = "Figure M1 — magnetometer X–Y before and after calibration",
                .caption = "One turn in the horizontal plane; equal scales on both axes, so the corrected field is a circle.",
                .x_label = "Bx [µT]",
                .y_label = "By [µT]",
                .equal_aspect = true,
                .series = {raw, corrected}};
}

Figure accuracy_figure() {
  Series bias{.label = "bias ± U (95 %)", .style = SeriesStyle::Points};
  Series zero{.label = "no bias", .style = SeriesStyle::Line};
  for (int a = -80; a <= 80; a += 10) {
    bias.x.push_back(a);
    bias.y.push_back(0.6 * std::sin(a * 0.05) + 0.2);
    const double u = 0.25 + 0.004 * std::abs(a);
    bias.y_low.push_back(bias.y.back() - u);
    bias.y_high.push_back(bias.y.back() + u);
  }
  zero.x = {-90, 90};
  zero.y = {0, 0};
  return Figure{.id = "accel-roll-accuracy",
                .title = "Figure 20 — bias of the roll angle against the reference angle",
                .caption = "Mean of 100 readings minus the rig's angle; bars: expanded uncertainty U (k for 95 %).",
                .x_label = "reference angle [°]",
                .y_label = "bias [°]",
                .series = {bias, zero}};
}

Figure drift_figure() {
  Series run1{.label = "run 1", .style = SeriesStyle::Line};
  Series run2{.label = "run 2 (a gap of lost samples)", .style = SeriesStyle::Line};
  std::mt19937_64 rng(12);
  std::normal_distribution<double> noise(0.0, 0.05);
  double a1 = 0.0, a2 = 0.0;
  for (int i = 0; i <= 1000; ++i) {
    const double t = i * 0.1;
    a1 += 0.1 * (0.02 + noise(rng));
    a2 += 0.1 * (0.015 + noise(rng));
    run1.x.push_back(t);
    run1.y.push_back(a1);
    // run 2 sampled at other instants, and missing from 40 s to 45 s but
    // for one reading at 42.5 s (drawn as a lone dot)
    run2.x.push_back(t + 0.05);
    run2.y.push_back(t > 40.0 && t < 45.0 && i != 425 ? kNaN : a2);
  }
  return Figure{.id = "gyro-drift",
                .title = "Figure 26 — gyro angle while held still after a 30° turn",
                .caption = "1000 periods of 0.1 s; integrated without the thesis's rounding.",
                .x_label = "time [s]",
                .y_label = "angle drift [°]",
                .series = {run1, run2}};
}

Figure range_figure() {
  Series roll{.label = "roll (atan2)", .style = SeriesStyle::Line};
  Series pitch{.label = "pitch (asin)", .style = SeriesStyle::LinePoints};
  for (int i = 0; i <= 72; ++i) {
    const double turn = i * 5.0;
    const double r = turn * std::numbers::pi / 180.0;
    roll.x.push_back(turn);
    roll.y.push_back(std::atan2(std::sin(r), std::cos(r)) * 180.0 / std::numbers::pi);
    pitch.x.push_back(turn);
    pitch.y.push_back(std::asin(std::sin(r)) * 180.0 / std::numbers::pi);
  }
  return Figure{.id = "accel-range-x",
                .title = "Figure 18 — a 360° turn about X",
                .caption = "What each formula reports over a full turn.",
                .x_label = "turn angle [°]",
                .y_label = "reported angle [°]",
                .series = {roll, pitch}};
}

Table accuracy_table() {
  Table t{.id = "accel-roll",
          .title = "Table 9 — accelerometer accuracy, roll (°)",
          .caption = "n readings at each reference angle; U is the expanded uncertainty (GUM, k for 95 %); "
                     "the thesis's values from its Table 9.",
          .columns = {"reference [°]", "n", "mean [°]", "s [°]", "bias [°]", "U (95 %) [°]", "thesis μ ± 3σmax [°]",
                      "note"}};
  for (int a = -80; a <= 80; a += 20) {
    t.rows.push_back({Cell::number(a, 0), Cell::number(100, 0), Cell::number(a + 0.213, 3), Cell::number(0.118, 3),
                      Cell::number(0.213, 3), Cell::number(0.301, 3), Cell::text(a == 0 ? "0.2 ± 0.6" : "—"),
                      Cell::text(a == 80 ? "near the pole, \"asin\" saturates, see §2" : "")});
  }
  // A value the study could not compute: shown "—", null in JSON, empty in CSV.
  t.rows.push_back({Cell::number(90, 0), Cell::number(0, 0), Cell::number(kNaN), Cell::number(kNaN),
                    Cell::number(std::numeric_limits<double>::infinity()), Cell::number(kNaN), Cell::text("—"),
                    Cell::text("no readings")});
  return t;
}

Table noise_table() {
  Table t{.id = "gyro-noise",
          .title = "Table A1 — gyroscope noise terms (IEEE Std 952 Annex C)",
          .caption = "Fitted weighted in log space; standard uncertainties.",
          .columns = {"term", "value", "u", "unit"}};
  t.rows.push_back({Cell::text("N, angle random walk"), Cell::number(0.01003, 5), Cell::number(0.00011, 5),
                    Cell::text("°/√s")});
  t.rows.push_back({Cell::text("K, rate random walk"), Cell::number(0.000497, 6), Cell::number(0.00004, 6),
                    Cell::text("°/s/√s")});
  return t;
}

}  // namespace

Document sample_document(const SampleOptions& options) {
  Document d;
  d.title = "imulab study — sample report";
  d.subtitle = "Every kind of table and figure the renderer draws (tests/report)";
  d.provenance = {{"program", "render_sample_report (tests/report)"},
                  {"seed", "6"},
                  {"bus", "emulator (virtual rig)"},
                  {"note", "text that must stay text: </script><script>alert(1)</script> & <b>not bold</b>"}};
  Section accel{.id = "accelerometer", .title = "1. Accelerometer"};
  accel.blocks.push_back(Paragraph{"Range and accuracy of the tilt angles, by the thesis's formulas (SPEC §1)."});
  accel.blocks.push_back(range_figure());
  accel.blocks.push_back(accuracy_table());
  accel.blocks.push_back(accuracy_figure());
  Section mag{.id = "magnetometer", .title = "2. Magnetometer"};
  mag.blocks.push_back(Paragraph{"Hard and soft iron: the ellipse of a horizontal turn, before and after."});
  mag.blocks.push_back(ellipse_figure());
  Section gyro{.id = "gyroscope", .title = "3. Gyroscope"};
  gyro.blocks.push_back(drift_figure());
  gyro.blocks.push_back(allan_figure());
  gyro.blocks.push_back(noise_table());
  gyro.blocks.push_back(Paragraph{"A paragraph with </script> and <!-- in it, which must not end the data block."});
  if (options.broken) {
    Figure bad{.id = "broken-log-axis",
               .title = "Figure X — a figure that cannot be drawn",
               .caption = "A negative value on a logarithmic axis: the page must say so.",
               .x_label = "τ [s]",
               .y_label = "σ [°/s]",
               .log_x = true,
               .log_y = true};
    bad.series.push_back(Series{.label = "bad", .x = {1, 10, 100}, .y = {0.1, -0.01, 0.001}});
    gyro.blocks.push_back(bad);
  }
  d.sections = {accel, mag, gyro};
  return d;
}

}  // namespace imulab::report::sample
