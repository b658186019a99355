// Experiment 1: calibration of the three sensors, by the thesis's methods
// (SPEC §2: six-position means, min/max iron, first-200 gyro bias) and by
// the proper ones (SPEC §4.4–4.5: up/down bias and scale, the 12-parameter
// referenced fit, the ellipsoid), beside the thesis's published Tables 3–6
// and the emulator's injected truth.
#include <cmath>

#include <fmt/format.h>

#include "calib/accel_calibration.hpp"
#include "calib/mag_calibration.hpp"
#include "core/units.hpp"
#include "estimation/angles.hpp"
#include "study/experiment.hpp"
#include "study/thesis.hpp"

namespace imulab::study {
namespace {

using nlohmann::json;
using record::SensorId;

json vec(const Vec3& v) { return json::array({v.x(), v.y(), v.z()}); }

std::vector<const StudySample*> in_window(const Loaded& rec, SensorId s, Nanos from, Nanos to) {
  std::vector<const StudySample*> out;
  for (const auto& x : rec.samples)
    if (x.sensor == s && x.t >= from && x.t <= to) out.push_back(&x);
  return out;
}

}  // namespace

Plan calibration_plan(bool quick) {
  PlanBuilder b(Quat::Identity());
  b.hold(2.0);
  // SPEC §2: 200 readings per position (20 s of the 0.1 s loop).
  b.append(sim::six_position_test(sim::RigTiming{2.0, 20.5, 3.0}), "six", 3.0);
  b.append(sim::static_poses(quick ? 14 : 26, sim::RigTiming{2.0, 4.0, 2.0}), "poses", 3.0);
  b.move_to(Quat::Identity(), 3.0);
  b.hold(1.0);
  {
    const Nanos start = b.now();
    b.append(sim::level_turn(60.0), "", 0.0);
    b.add_window({"level", "level 360° turn", start, b.now(), json::object()});
  }
  {
    const Nanos start = b.now();
    b.append(sim::full_sphere_tumble(quick ? 5 : 7, 30.0), "", 3.0);
    b.add_window({"tumble", "full-sphere tumble", start, b.now(), json::object()});
  }
  b.move_to(Quat::Identity(), 3.0);
  b.hold(60.0, "rest", "flat, still", json::object());
  return b.build();
}

Result<Analysis> analyse_calibration(const Loaded& rec, Context& ctx) {
  Analysis out;
  out.section.id = "calibration";
  out.section.title = "1. Calibration (Tables 3–6)";
  const double g0 = units::kStandardGravity_mps2;
  const sim::ErrorModels truth = sim::resolve_error_models(rec.config.errors);

  // ---- accelerometer: six positions ----
  const auto six = rec.plan.in_phase("six");
  if (six.size() != 6) return make_error(ErrorKind::InvalidArgument, "calibration: the recording has no six-position test").with_device(rec.path);
  calib::SixPositionTable table;
  for (int c = 0; c < 6; ++c) {
    Vec3 sum = Vec3::Zero();
    size_t n = 0;
    for (const auto* s : in_window(rec, SensorId::Accel, six[c]->start + from_seconds(0.5), six[c]->end)) {
      sum += s->value;
      ++n;
    }
    if (n == 0) return make_error(ErrorKind::InvalidArgument, "calibration: no accelerometer readings in " + six[c]->name);
    table.col(c) = sum / static_cast<double>(n) / g0;
  }
  // The thesis measured Table 3 before it wrote its offsets (it derived them
  // from it); here the drivers have written them already (OFS −3, −3, −5 LSB
  // of 15.6 mg, ADXL345 DS p.24, added by the chip): they are taken out again
  // so that Tables 3–4 compare with the thesis's.
  const Vec3 ofs_g = Vec3(-3, -3, -5) * calib::kAdxl345OffsetMgPerLsb * 1e-3;
  for (int c = 0; c < 6; ++c) table.col(c) -= ofs_g;
  const auto offsets = calib::thesis_six_position_offsets(table);
  const auto updown = calib::six_pose_bias_scale(table);
  {
    report::Table t;
    t.id = "table3";
    t.title = "Table 3 — six-position test: mean reading per axis and position [g]";
    t.caption = "200 readings of the 0.1 s loop per position, the OFS registers' −3, −3, −5 LSB taken out again (the "
                "thesis measured this table before writing them). "
                "Rows: measured axis (ours), then the thesis's published value (SPEC §2) in the next row.";
    t.columns = {"axis", "source", "X+ [g]", "X− [g]", "Y+ [g]", "Y− [g]", "Z+ [g]", "Z− [g]"};
    const char* axes = "XYZ";
    for (int r = 0; r < 3; ++r) {
      std::vector<report::Cell> ours{txt(std::string(1, axes[r])), txt("this study")};
      std::vector<report::Cell> pub{txt(std::string(1, axes[r])), txt("thesis")};
      for (int c = 0; c < 6; ++c) {
        ours.push_back(num(table(r, c), 3));
        pub.push_back(num(thesis::table3_g()[r][c], 2));
      }
      t.rows.push_back(ours);
      t.rows.push_back(pub);
    }
    out.section.blocks.push_back(t);
  }
  // Truth: the chip's own bias (the offset registers taken out above), scale
  // 1 + scale error (src/sim/physics.cpp).
  const Vec3 true_bias_g = truth.accel.bias / g0;
  const Vec3 true_scale = Vec3::Ones() + truth.accel.scale_error;
  {
    report::Table t;
    t.id = "table4";
    t.title = "Table 4 — accelerometer offset: the thesis's method beside the up/down pair and the truth";
    t.caption = "Thesis: each row's mean over all six positions (biased: it mixes in cross-axis terms, and ignores "
                "scale; SPEC §4.4). Up/down: bias (up+down)/2 and scale (up−down)/2 per axis. Truth: the emulator's "
                "injected bias (before the offset registers) and 1 + its scale error.";
    t.columns = {"axis", "thesis method [mg]", "thesis published [mg]", "up/down bias [mg]", "true bias [mg]",
                 "up/down scale", "true scale"};
    for (int r = 0; r < 3; ++r)
      t.rows.push_back({txt(std::string(1, "XYZ"[r])), num(offsets.offset_g[r] * 1e3, 1),
                        num(thesis::kTable4OffsetMg[r], 0), num(updown.bias_g[r] * 1e3, 1),
                        num(true_bias_g[r] * 1e3, 1), num(updown.scale[r], 4), num(true_scale[r], 4)});
    out.section.blocks.push_back(t);
  }
  json rows_g = json::array();
  for (int r = 0; r < 3; ++r) {
    json row = json::array();
    for (int c = 0; c < 6; ++c) row.push_back(table(r, c));
    rows_g.push_back(row);
  }
  out.results["accel_six_position"] = {{"table_g", rows_g},
                                       {"thesis_offset_g", vec(offsets.offset_g)},
                                       {"thesis_offset_lsb", offsets.offset_lsb},
                                       {"updown_bias_g", vec(updown.bias_g)},
                                       {"updown_scale", vec(updown.scale)},
                                       {"true_bias_g", vec(true_bias_g)},
                                       {"true_scale", vec(true_scale)}};

  // ---- accelerometer: 12-parameter fit on the rig's known poses ----
  std::vector<calib::AccelSample> accel;
  for (const auto& s : rec.samples)
    if (s.sensor == SensorId::Accel) accel.push_back({to_seconds(s.t), s.value});
  std::vector<calib::ReferenceWindow> windows;
  const double g_site = sim::normal_gravity_mps2(rec.config.site.latitude_deg, rec.config.site.height_m);
  for (const auto* w : rec.plan.in_phase("poses")) {
    const auto& up = w->ref.at("up");
    windows.push_back({w->start_s(), w->end_s(), g_site * Vec3(up[0].get<double>(), up[1].get<double>(), up[2].get<double>())});
  }
  IMULAB_TRY_ASSIGN(const auto poses, calib::reference_poses(accel, windows));
  IMULAB_TRY_ASSIGN(const auto fit, calib::fit_accel_reference(poses));
  {
    report::Table t;
    t.id = "accel_fit12";
    t.title = "Accelerometer, 12-parameter least-squares fit on the rig's known poses (SPEC §4.4)";
    t.caption = fmt::format("{} poses; bias, scale and cross-axis terms with their standard uncertainties (the fit's "
                            "covariance, with the bias wander as type B), beside the emulator's injected values (the bias "
                            "at 25 °C with the offset registers; the die warms by up to 5 °C at 0.4 mg/°C, so the "
                            "fitted bias sits up to ~0.02 m/s² from it). Residual rms {:.4f} m/s².",
                            fit.poses, fit.residual_rms_mps2);
    t.columns = {"parameter", "fit", "u (1σ)", "truth", "fit − truth"};
    const char* ax[] = {"x", "y", "z"};
    for (int i = 0; i < 3; ++i) {
      const double tb = (true_bias_g[i] + ofs_g[i]) * g0;  // the fit sees the registers' offsets
      t.rows.push_back({txt(fmt::format("bias {} [m/s²]", ax[i])), num(fit.bias_mps2[i], 4), num(fit.bias_sigma_mps2[i], 4),
                        num(tb, 4), num(fit.bias_mps2[i] - tb, 4)});
    }
    for (int i = 0; i < 3; ++i)
      t.rows.push_back({txt(fmt::format("scale {}", ax[i])), num(fit.parts.scale[i], 5), num(fit.parts_sigma.scale[i], 5),
                        num(true_scale[i], 5), num(fit.parts.scale[i] - true_scale[i], 5)});
    const char* pairs[] = {"xy", "xz", "yz"};
    for (int i = 0; i < 3; ++i)
      t.rows.push_back({txt(fmt::format("cross-axis {} [mrad]", pairs[i])), num(fit.parts.misalignment_rad[i] * 1e3, 2),
                        num(fit.parts_sigma.misalignment_rad[i] * 1e3, 2), num(truth.accel.misalignment_rad[i] * 1e3, 2),
                        num((fit.parts.misalignment_rad[i] - truth.accel.misalignment_rad[i]) * 1e3, 2)});
    out.section.blocks.push_back(t);
  }
  ctx.ours.accel = calib::to_section(fit, "ADXL345");
  out.results["accel_fit12"] = {{"poses", fit.poses},
                                {"bias_mps2", vec(fit.bias_mps2)},
                                {"bias_sigma_mps2", vec(fit.bias_sigma_mps2)},
                                {"scale", vec(fit.parts.scale)},
                                {"scale_sigma", vec(fit.parts_sigma.scale)},
                                {"misalignment_rad", vec(fit.parts.misalignment_rad)},
                                {"misalignment_sigma_rad", vec(fit.parts_sigma.misalignment_rad)},
                                {"residual_rms_mps2", fit.residual_rms_mps2},
                                {"true_bias_mps2", vec((true_bias_g + ofs_g) * g0)},
                                {"true_scale", vec(true_scale)},
                                {"true_misalignment_rad", vec(truth.accel.misalignment_rad)}};

  // ---- magnetometer: the thesis's min/max on the level turn, the ellipsoid on the tumble ----
  const auto level = rec.plan.in_phase("level");
  const auto tumble = rec.plan.in_phase("tumble");
  if (level.empty() || tumble.empty()) return make_error(ErrorKind::InvalidArgument, "calibration: no magnetometer turn").with_device(rec.path);
  std::vector<Vec3> level_uT, tumble_uT, level_gauss;
  for (const auto* s : in_window(rec, SensorId::Mag, level[0]->start, level[0]->end)) {
    level_uT.push_back(s->value);
    level_gauss.push_back(s->value / 100.0);  // 1 G = 100 µT
  }
  for (const auto* s : in_window(rec, SensorId::Mag, tumble[0]->start, tumble[0]->end)) tumble_uT.push_back(s->value);
  IMULAB_TRY_ASSIGN(const auto mm, calib::thesis_min_max(level_gauss));
  IMULAB_TRY_ASSIGN(const auto iron, estimation::thesis_iron_correction(mm.alpha * 100.0, mm.beta * 100.0, mm.sigma));
  calib::MagSection thesis_section;
  thesis_section.chip_id = "HMC5883L";
  thesis_section.method = "thesis-min-max";
  thesis_section.hard_iron_uT = iron.hard_iron;
  thesis_section.soft_iron = iron.soft_iron;
  ctx.thesis_mag = thesis_section;
  IMULAB_TRY_ASSIGN(const auto ell, calib::calibrate_magnetometer(tumble_uT));
  ctx.ours.mag = calib::to_section(ell, "HMC5883L");
  // The hard iron as the chip sees it: its gain applied to the board's
  // iron (measured = (I+S)(I+M)(soft·B + hard), src/sim/physics.cpp).
  const Mat3 mag_gain = (Mat3::Identity() + Mat3(truth.mag.scale_error.asDiagonal()));
  const Vec3 true_hard = mag_gain * truth.hard_iron_uT;
  {
    report::Table t;
    t.id = "table5_6";
    t.title = "Tables 5–6 — magnetometer hard and soft iron: the thesis's min/max and the ellipsoid fit";
    t.caption = fmt::format("Min/max from a level 360° turn ({} readings at 3 Hz), as the thesis (gauss, x and y "
                            "only); the ellipsoid fit ({}) from a full-sphere tumble ({} readings), residual {:.3f} µT "
                            "rms. Truth: the emulator's hard iron seen through the chip's scale.",
                            level_uT.size(), calib::to_string(ell.method), tumble_uT.size(), ell.quality.residual_rms_uT);
    t.columns = {"quantity", "thesis method (ours)", "thesis published", "ellipsoid fit", "u (1σ)", "truth"};
    t.rows.push_back({txt("hard iron x (α) [G]"), num(mm.alpha, 5), num(thesis::kTable5Alpha_G, 5),
                      num(ell.hard_iron_uT.x() / 100, 5), num(ell.hard_iron_sigma_uT.x() / 100, 5), num(true_hard.x() / 100, 5)});
    t.rows.push_back({txt("hard iron y (β) [G]"), num(mm.beta, 5), num(thesis::kTable5Beta_G, 5),
                      num(ell.hard_iron_uT.y() / 100, 5), num(ell.hard_iron_sigma_uT.y() / 100, 5), num(true_hard.y() / 100, 5)});
    t.rows.push_back({txt("hard iron z [G]"), txt("— (not estimated)"), txt("—"), num(ell.hard_iron_uT.z() / 100, 5),
                      num(ell.hard_iron_sigma_uT.z() / 100, 5), num(true_hard.z() / 100, 5)});
    t.rows.push_back({txt("radius x [G]"), num(mm.radius_x, 5), num(thesis::kTable6RadiusX_G, 5), txt("—"), txt("—"), txt("—")});
    t.rows.push_back({txt("radius y [G]"), num(mm.radius_y, 5), num(thesis::kTable6RadiusY_G, 5), txt("—"), txt("—"), txt("—")});
    t.rows.push_back({txt("σ = rX/rY"), num(mm.sigma, 5), num(thesis::kTable6Sigma, 5),
                      num(ell.soft_iron(1, 1) / ell.soft_iron(0, 0), 5), txt("—"),
                      num(truth.soft_iron(0, 0) * mag_gain(0, 0) / (truth.soft_iron(1, 1) * mag_gain(1, 1)), 5)});
    out.section.blocks.push_back(t);
  }
  {
    report::Figure f;
    f.id = "mag_ellipse";
    f.title = "Figures 8–9 — the level turn's field: raw, after the thesis's min/max, after the ellipsoid fit";
    f.caption = "x against y of every magnetometer reading of the level 360° turn. The raw ellipse is off-centre "
                "(hard iron) and stretched (soft iron); both corrections centre it and make it round.";
    f.x_label = "B x [µT]";
    f.y_label = "B y [µT]";
    f.equal_aspect = true;
    report::Series raw{"raw", {}, {}, {}, {}, report::SeriesStyle::Points};
    report::Series th{"thesis min/max", {}, {}, {}, {}, report::SeriesStyle::Points};
    report::Series el{"ellipsoid fit", {}, {}, {}, {}, report::SeriesStyle::Points};
    for (const auto& m : level_uT) {
      raw.x.push_back(m.x());
      raw.y.push_back(m.y());
      const Vec3 a = thesis_section.apply(m);
      th.x.push_back(a.x());
      th.y.push_back(a.y());
      const Vec3 b = ctx.ours.mag->apply(m);
      el.x.push_back(b.x());
      el.y.push_back(b.y());
    }
    f.series = {raw, th, el};
    out.section.blocks.push_back(f);
  }
  out.results["mag"] = {{"thesis_alpha_G", mm.alpha},
                        {"thesis_beta_G", mm.beta},
                        {"thesis_radius_x_G", mm.radius_x},
                        {"thesis_radius_y_G", mm.radius_y},
                        {"thesis_sigma", mm.sigma},
                        {"ellipsoid_method", calib::to_string(ell.method)},
                        {"ellipsoid_hard_iron_uT", vec(ell.hard_iron_uT)},
                        {"ellipsoid_hard_iron_sigma_uT", vec(ell.hard_iron_sigma_uT)},
                        {"ellipsoid_residual_rms_uT", ell.quality.residual_rms_uT},
                        {"true_hard_iron_uT", vec(true_hard)}};

  // ---- gyroscope: the thesis's first 200 samples, and the whole rest with its interval ----
  const auto rest = rec.plan.in_phase("rest");
  if (rest.empty()) return make_error(ErrorKind::InvalidArgument, "calibration: no gyroscope rest").with_device(rec.path);
  std::array<std::vector<double>, 3> rate_dps;
  for (const auto* s : in_window(rec, SensorId::Gyro, rest[0]->start + from_seconds(1.0), rest[0]->end))
    for (int a = 0; a < 3; ++a) rate_dps[a].push_back(units::rad_to_deg(s->value[a]));
  {
    report::Table t;
    t.id = "gyro_bias";
    t.title = "Gyroscope bias at rest: the thesis's first 200 periods, and the whole rest with its interval";
    t.caption = "Thesis (SPEC §2): the mean of the first 200 samples at every start. Ours: the mean of the whole "
                "still period with its Student-t 95 % interval (type A corrected for autocorrelation). The bias "
                "changes at every power-on (ITG-3200 zero-rate output) and with the die's warm-up: the product "
                "re-estimates it at rest or from a temperature model, not from one calibration.";
    t.columns = {"axis", "first 200 [°/s]", "whole rest [°/s]", "U95 [°/s]", "readings"};
    json gj = json::array();
    for (int a = 0; a < 3; ++a) {
      const auto& v = rate_dps[a];
      if (v.size() < 200) return make_error(ErrorKind::InvalidArgument, "calibration: fewer than 200 gyro readings at rest");
      double first = 0;
      for (size_t i = 0; i < 200; ++i) first += v[i];
      first /= 200.0;
      IMULAB_TRY_ASSIGN(const auto b, stats::uncertainty_budget(v, 0.0));
      t.rows.push_back({txt(std::string(1, "XYZ"[a])), num(first, 4), num(b.mean, 4), num(b.expanded_u, 4),
                        num(static_cast<double>(v.size()), 0)});
      gj.push_back({{"first200_dps", first}, {"rest_mean_dps", b.mean}, {"expanded_u95_dps", b.expanded_u}});
    }
    out.section.blocks.push_back(t);
    out.results["gyro_bias"] = gj;
  }
  out.section.blocks.insert(out.section.blocks.begin(),
                            report::Paragraph{"The board on the virtual rig: the six positions of the thesis, then "
                                              "poses over the sphere for the 12-parameter fit, a level 360° turn "
                                              "(the thesis's magnetometer calibration), a full-sphere tumble (the "
                                              "ellipsoid fit) and a minute of rest (the gyroscope). Later "
                                              "experiments use these calibrations: the thesis's for its method, "
                                              "ours for the product's."});
  return out;
}

}  // namespace imulab::study
