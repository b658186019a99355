// Experiment 6 (beyond the thesis, SPEC §4.8–4.9): a long static recording
// through the overlapping Allan deviation (IEEE Std 952 Annex C; NIST SP
// 1065) with the fitted noise terms and a Kalibr noise file, and the fused
// orientation's error against the rig's truth for every filter of
// src/fusion.
#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "core/units.hpp"
#include "fusion/registry.hpp"
#include "stats/allan.hpp"
#include "stats/noise_fit.hpp"
#include "study/experiment.hpp"

namespace imulab::study {
namespace {

using nlohmann::json;
using record::SensorId;

json term(const stats::NoiseTerm& t) {
  return {{"value", t.value}, {"uncertainty", t.uncertainty}, {"resolved", t.resolved}, {"upper_bound", t.upper_bound}};
}

}  // namespace

// ------------------------------------------------------------------ Allan --

Plan allan_plan(bool quick) {
  PlanBuilder b(Quat::Identity());
  // The die's warm-up (a 300 s time constant, src/sim/physics.cpp) would be
  // a deterministic ramp over the first minutes: IEEE 952 wants thermal
  // equilibrium first. Ten time constants leave 5e-5 of the rise.
  b.hold(quick ? 1500.0 : 3000.0);
  b.record_from_now();
  b.hold(quick ? 1800.0 : 4.0 * 3600.0, "static", "still", json::object());
  return b.build();
}

Result<Analysis> analyse_allan(const Loaded& rec, Context& ctx) {
  Analysis out;
  out.section.id = "allan";
  out.section.title = "6a. Noise: Allan deviation of a long static recording";
  const auto st = rec.plan.in_phase("static");
  if (st.empty()) return make_error(ErrorKind::InvalidArgument, "allan: no static window").with_device(rec.path);
  const double hours = (st[0]->end_s() - st[0]->start_s()) / 3600.0;
  out.section.blocks.push_back(report::Paragraph{fmt::format(
      "{:.2f} h of the board still, after a warm-up to thermal equilibrium, read every 0.1 s (the gyroscope at 10 "
      "Hz output). Overlapping Allan deviation from cumulative sums, τ log-spaced up to T/4, each point with a "
      "68 % chi-squared interval from its equivalent degrees of freedom; the noise terms fitted weighted in log "
      "space (IEEE Std 952 Annex C: quantisation Q, random walk N, bias instability B with the 0.664 factor, rate "
      "random walk K, rate ramp R), each with its standard uncertainty. The gyroscope's fit starts at 100 time "
      "constants of its 5 Hz low-pass (3.2 s), where the filter no longer lowers the curve.",
      hours)});
  std::vector<stats::NoiseModel> accel_models, gyro_models;
  report::Table t;
  t.id = "allan_terms";
  t.title = "Noise terms per axis (IEEE Std 952), with standard uncertainties";
  t.caption = "Gyroscope in °/s units (N in °/√h as well), accelerometer in m/s² units. Per-sample: the white "
              "noise σ per 0.1 s reading, N/√τ0. B from the curve's minimum, σ_min/0.664. '—': not resolved "
              "(its upper bound in brackets).";
  t.columns = {"sensor", "axis", "N (density)", "N per sample", "B", "B from minimum", "K", "Q", "R", "χ²_red", "points"};
  json res = json::object();
  for (SensorId sensor : {SensorId::Gyro, SensorId::Accel}) {
    std::array<std::vector<double>, 3> axis;
    for (const auto& s : rec.samples)
      if (s.sensor == sensor && s.t >= st[0]->start && s.t <= st[0]->end)
        for (int a = 0; a < 3; ++a) axis[a].push_back(s.value[a]);
    const bool gyro = sensor == SensorId::Gyro;
    const double tau0 = 0.1;
    const double unit = gyro ? units::rad_to_deg(1.0) : 1.0;  // shown in °/s for the gyroscope
    const char* u = gyro ? "°/s" : "m/s²";
    report::Figure f;
    f.id = gyro ? "allan_gyro" : "allan_accel";
    f.title = gyro ? "Allan deviation of the gyroscope, with 68 % bands and the fitted model"
                   : "Allan deviation of the accelerometer, with 68 % bands and the fitted model";
    f.x_label = "averaging time τ [s]";
    f.y_label = gyro ? "σ(τ) [°/s]" : "σ(τ) [m/s²]";
    f.log_x = f.log_y = true;
    f.caption = "Points: the overlapping Allan deviation with its confidence band; lines: the fitted noise model.";
    json axes = json::array();
    for (int a = 0; a < 3; ++a) {
      IMULAB_TRY_ASSIGN(const auto curve, stats::overlapping_allan(axis[a], tau0));
      stats::NoiseFitOptions fo;
      if (gyro) fo.min_tau_s = 100.0 / (2.0 * std::numbers::pi * 5.0);
      IMULAB_TRY_ASSIGN(const auto m, stats::fit_noise_model(curve, fo));
      (gyro ? gyro_models : accel_models).push_back(m);
      report::Series pts{fmt::format("{} σ(τ)", "xyz"[a]), {}, {}, {}, {}, report::SeriesStyle::Points};
      report::Series fit{fmt::format("{} model", "xyz"[a]), {}, {}, {}, {}, report::SeriesStyle::Line};
      json cj = json::array();
      for (const auto& p : curve.points) {
        pts.x.push_back(p.tau_s);
        pts.y.push_back(p.adev * unit);
        pts.y_low.push_back(p.interval.low * unit);
        pts.y_high.push_back(p.interval.high * unit);
        fit.x.push_back(p.tau_s);
        fit.y.push_back(m.adev(p.tau_s) * unit);
        cj.push_back({p.tau_s, p.adev, p.interval.low, p.interval.high, p.edf});
      }
      f.series.push_back(pts);
      f.series.push_back(fit);
      const auto cell = [&](const stats::NoiseTerm& x, double scale, int d) {
        return x.resolved ? txt(fmt::format("{:.{}g} ± {:.2g}", x.value * scale, d, x.uncertainty * scale))
                          : txt(fmt::format("— (< {:.2g})", x.upper_bound * scale));
      };
      std::string n_text = fmt::format("{:.4g} ± {:.2g} {}/√Hz", m.white.value * unit, m.white.uncertainty * unit, u);
      if (gyro) n_text += fmt::format(" = {:.4g} °/√h", m.white.value * unit * 60.0);
      t.rows.push_back({txt(gyro ? "gyroscope" : "accelerometer"), txt(std::string(1, "xyz"[a])), txt(n_text),
                        num(m.white_per_sample() * unit, 5), cell(m.bias_instability, unit, 3),
                        txt(fmt::format("{:.3g} {}", m.bias_instability_from_minimum * unit, u)),
                        cell(m.rate_random_walk, unit, 3), cell(m.quantization, unit, 3), cell(m.rate_ramp, unit, 3),
                        num(m.reduced_chi2, 2), num(static_cast<double>(m.points_used), 0)});
      axes.push_back({{"samples", axis[a].size()},
                      {"tau0_s", tau0},
                      {"unit", gyro ? "rad/s" : "m/s^2"},
                      {"white_N", term(m.white)},
                      {"white_per_sample", m.white_per_sample()},
                      {"bias_instability_B", term(m.bias_instability)},
                      {"bias_instability_from_minimum", m.bias_instability_from_minimum},
                      {"bias_instability_from_minimum_interval",
                       {m.bias_instability_from_minimum_interval.low, m.bias_instability_from_minimum_interval.high}},
                      {"tau_at_minimum_s", m.tau_at_minimum_s},
                      {"rate_random_walk_K", term(m.rate_random_walk)},
                      {"quantization_Q", term(m.quantization)},
                      {"rate_ramp_R", term(m.rate_ramp)},
                      {"reduced_chi2", m.reduced_chi2},
                      {"curve_tau_adev_low_high_edf", cj}});
    }
    out.section.blocks.push_back(f);
    res[gyro ? "gyroscope" : "accelerometer"] = axes;
  }
  out.section.blocks.insert(out.section.blocks.begin() + 1, t);
  if (rec.emulated) {
    // The injected truth (src/sim/physics.cpp default_gyro), for comparison:
    // white noise over the chip's compensated bandwidth (see
    // src/emulator/itg3200: B = f_c(2 − a)/a, a = 1 − e^{−2π f_c τ0}) plus
    // the quantisation of one LSB, in Allan terms at τ ≫ the filter.
    const sim::ErrorModels truth = sim::resolve_error_models(rec.config.errors);
    const double fc = 5.0, a = 1.0 - std::exp(-2.0 * std::numbers::pi * fc * 0.1);
    const double bw = fc * (2.0 - a) / a;
    const double lsb = units::kRadPerDeg / 14.375;
    const double n_truth = std::sqrt(truth.gyro.noise_density.x() * truth.gyro.noise_density.x() * bw * 0.1 + lsb * lsb / 12.0 * 0.1);
    out.section.blocks.push_back(report::Paragraph{fmt::format(
        "Injected in the emulator: gyroscope white noise {:.3f} °/s/√Hz, which through the chip's 5 Hz filter and "
        "its 1-LSB quantisation is N = {:.4g} °/s/√Hz in Allan terms at 0.1 s sampling; a Gauss–Markov bias of "
        "{:.3f} °/s (correlation time {:.0f} s) and a rate random walk K = {:.2g} °/s/√s. A Gauss–Markov bias is "
        "not one of IEEE 952's terms: for τ below its correlation time it looks like a rate random walk, and the "
        "fit reports it as one.",
        units::rad_to_deg(truth.gyro.noise_density.x()), units::rad_to_deg(n_truth),
        units::rad_to_deg(truth.gyro.bias_instability), truth.gyro.bias_correlation_time_s,
        units::rad_to_deg(truth.gyro.bias_random_walk))});
    res["injected"] = {{"gyro_white_allan_rad_s_sqrt_hz", n_truth},
                       {"gyro_noise_density_rad_s_sqrt_hz", truth.gyro.noise_density.x()},
                       {"gyro_bias_instability_rad_s", truth.gyro.bias_instability},
                       {"gyro_bias_correlation_time_s", truth.gyro.bias_correlation_time_s},
                       {"gyro_rate_random_walk_rad_s_sqrt_s", truth.gyro.bias_random_walk}};
  }
  ctx.kalibr_yaml = stats::kalibr_yaml(accel_models, gyro_models, 10.0);
  out.section.blocks.push_back(report::Paragraph{
      "The Kalibr noise file (imu.yaml keys: continuous-time noise densities and random walks, the largest axis) "
      "is written beside this report as kalibr_imu.yaml."});
  out.results = res;
  return out;
}

// ----------------------------------------------------------------- fusion --

Plan fusion_plan(bool quick) {
  PlanBuilder b(sim::attitude_from_euler_deg(0, 0, 0));
  b.hold(15.0);  // the filters converge
  b.turn_about(Vec3::UnitZ(), 90.0, 30.0);
  b.hold(5.0);
  b.turn_about(Vec3::UnitX(), 30.0, 20.0);
  b.hold(5.0);
  b.turn_about(Vec3::UnitY(), -40.0, 20.0);
  b.hold(5.0);
  b.turn_about(Vec3::UnitZ(), -180.0, 45.0);
  b.hold(5.0);
  if (!quick) {
    b.turn_about(Vec3::UnitX(), -60.0, 30.0);
    b.hold(5.0);
    b.turn_about(Vec3::UnitZ(), 270.0, 60.0);
    b.hold(5.0);
  }
  b.move_to(sim::attitude_from_euler_deg(0, 0, 0), 6.0);
  b.hold(10.0);
  Plan p = b.build();
  p.windows.push_back({"run", "whole run", Nanos(0), p.duration, json::object()});
  return p;
}

Result<Analysis> analyse_fusion(const Loaded& rec, Context& ctx) {
  Analysis out;
  out.section.id = "fusion";
  out.section.title = "6b. The fused orientation's error on the rig";
  out.section.blocks.push_back(report::Paragraph{
      "The thesis proposed, but never built, a filter that fuses the three sensors (SPEC §4.9). Here every filter "
      "of the product runs over the same recording (each chip at its own rate: gyroscope 125 Hz, accelerometer "
      "100 Hz, magnetometer 15 Hz; our calibration from experiment 1 applied to the accelerometer and the "
      "magnetometer; the gyroscope's bias from the first 11 still seconds) through the product's one processing "
      "path (imulab run --fusion NAME: the filter at the gyroscope's rate, the latest accelerometer and field "
      "held), and its orientation is compared with the rig's truth: the total angle between the two, "
      "the tilt error (the angle between the estimated and true vertical) and the heading error (the filters' magnetic north turned to true north by the WMM declination). The first 15 s "
      "(convergence) are left out."});
  const auto motion = rec.plan.motion();
  const auto* gchip = rec.header.chip(SensorId::Gyro);
  const double period = gchip != nullptr && gchip->output_rate_hz > 0 ? 1.0 / gchip->output_rate_hz : 0.008;
  report::Table t;
  t.id = "fusion_error";
  t.title = "Fused orientation error against the rig, per filter";
  t.columns = {"filter", "rms total [°]", "max total [°]", "rms tilt [°]", "max tilt [°]", "rms heading [°]",
               "max heading [°]", "updates"};
  t.caption = "After 15 s of convergence, every gyroscope sample.";
  report::Figure f;
  f.id = "fusion_error_time";
  f.title = "Total orientation error against time, per filter";
  f.x_label = "time [s]";
  f.y_label = "error [°]";
  f.caption = "The rig holds still, turns about z by 90°, tilts, turns back by 180°…";
  // The gyroscope's turn-on bias (a few °/s, changes at every power-on) from
  // the first still seconds, as the product's rest detection would take it.
  Vec3 gyro_bias = Vec3::Zero();
  {
    size_t n = 0;
    for (const auto& x : rec.samples)
      if (x.sensor == SensorId::Gyro && x.t >= from_seconds(1.0) && x.t <= from_seconds(12.0)) {
        gyro_bias += x.value;
        ++n;
      }
    if (n > 0) gyro_bias /= static_cast<double>(n);
  }
  const Quat to_true_north(Eigen::AngleAxisd(-units::deg_to_rad(declination_deg(rec)), Vec3::UnitZ()));
  json res = json::object();
  // Every filter through the product's one processing path (src/processing:
  // calibration applied, the filter clocked by the gyroscope with the latest
  // accelerometer and field held), as `imulab run --fusion NAME` runs it.
  processing::Options options;
  options.gyro_period_s = period;
  options.calibration = ctx.ours;
  calib::GyroBiasModel still_bias;
  still_bias.method = "rest-average (the first still 1-12 s of this recording)";
  still_bias.bias_rad_s = gyro_bias;
  options.calibration.gyro = still_bias;
  for (const auto& name : fusion::filter_names()) {
    options.fusion_filter = name;
    double sq = 0, mx = 0, sqt = 0, mxt = 0, sqh = 0, mxh = 0;
    size_t n = 0, k = 0;
    report::Series s{name, {}, {}, {}, {}, report::SeriesStyle::Line};
    IMULAB_TRY(feed(rec.samples, options, [&](const StudySample& x, const processing::Estimate& est) {
      if (x.sensor != SensorId::Gyro || !est.fused) return;
      fusion::Estimate e = *est.fused;
      // The filters' north is the field's (magnetic); the rig's is true north:
      // heading_true = heading_magnetic + declination (east positive), a turn
      // about up by −declination.
      e.earth_from_sensor = (to_true_north * e.earth_from_sensor).normalized();
      const double ts = to_seconds(x.t);
      if (ts < 15.0) return;
      const Quat truth = motion->at(x.t).orientation;
      const double total = angle_between_deg(e.earth_from_sensor, truth);
      const Vec3 up_e = e.earth_from_sensor.conjugate() * Vec3::UnitZ();
      const Vec3 up_t = truth.conjugate() * Vec3::UnitZ();
      const double tilt = units::rad_to_deg(std::atan2(up_e.cross(up_t).norm(), up_e.dot(up_t)));
      const double heading = std::abs(wrap180(truth_heading_deg(e.earth_from_sensor) - truth_heading_deg(truth)));
      sq += total * total;
      mx = std::max(mx, total);
      sqt += tilt * tilt;
      mxt = std::max(mxt, tilt);
      sqh += heading * heading;
      mxh = std::max(mxh, heading);
      ++n;
      if (k++ % 25 == 0) {
        s.x.push_back(ts);
        s.y.push_back(total);
      }
    }));
    if (n == 0) return make_error(ErrorKind::InvalidArgument, "fusion: no gyroscope samples after convergence");
    const double rms = std::sqrt(sq / n), rmst = std::sqrt(sqt / n), rmsh = std::sqrt(sqh / n);
    t.rows.push_back({txt(name), num(rms, 3), num(mx, 3), num(rmst, 3), num(mxt, 3), num(rmsh, 3), num(mxh, 3),
                      num(static_cast<double>(n), 0)});
    res[name] = {{"rms_total_deg", rms}, {"max_total_deg", mx}, {"rms_tilt_deg", rmst}, {"max_tilt_deg", mxt},
                 {"rms_heading_deg", rmsh}, {"max_heading_deg", mxh}, {"updates", n}};
    f.series.push_back(s);
  }
  out.section.blocks.push_back(t);
  out.section.blocks.push_back(f);
  out.results = res;
  return out;
}

}  // namespace imulab::study
