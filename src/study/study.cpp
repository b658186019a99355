#include "study/study.hpp"

#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <algorithm>
#include <array>
#include <set>

#include <fmt/format.h>

#include "core/units.hpp"
#include "study/acquire.hpp"
#include "study/experiment.hpp"
#include "study/guided.hpp"

namespace imulab::study {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

Error usage(std::string m) { return make_error(ErrorKind::InvalidArgument, std::move(m)); }

Status write_text(const fs::path& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (f) f << text;
  if (f) f.flush();
  if (!f) return make_error(ErrorKind::Io, "cannot write the file", errno).with_device(path.string());
  return {};
}

// DIR must exist (or be made) and take a file.
Status prepare_dir(const fs::path& dir, const char* what) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return make_error(ErrorKind::Io, fmt::format("cannot create {}: {}", what, ec.message())).with_device(dir.string());
  const fs::path probe = dir / ".imulab-write-test";
  std::ofstream f(probe);
  if (!f) return make_error(ErrorKind::Io, fmt::format("cannot write in {}", what), errno).with_device(dir.string());
  f.close();
  fs::remove(probe, ec);
  return {};
}

std::optional<fs::path> find_recording(const fs::path& dir, const std::string& name) {
  for (const fs::path& p : {dir / "recordings" / (name + ".imrec"), dir / (name + ".imrec")}) {
    std::error_code ec;
    if (fs::is_regular_file(p, ec)) return p;
  }
  return std::nullopt;
}

double get(const json& j, std::initializer_list<const char*> path, double fallback = std::nan("")) {
  const json* p = &j;
  for (const char* k : path) {
    if (!p->is_object() || !p->contains(k)) return fallback;
    p = &(*p)[k];
  }
  return p->is_number() ? p->get<double>() : fallback;
}

using record::SensorId;

// The sensors each analysis reads (exp_*.cpp): a recording without one of
// them is of another sensor set.
std::vector<SensorId> sensors_needed(const std::string& experiment) {
  if (experiment == "accel_range" || experiment == "accel_accuracy") return {SensorId::Accel};
  if (experiment == "mag") return {SensorId::Accel, SensorId::Mag};
  if (experiment == "gyro") return {SensorId::Gyro};
  if (experiment == "allan") return {SensorId::Gyro, SensorId::Accel};
  return {SensorId::Accel, SensorId::Mag, SensorId::Gyro};  // calibration, fusion
}

// What a recording must hold for its experiment's analysis, checked before
// it (README "Bad recordings"); what can be left out is, and counted in
// rec.warnings. Errors name the file and the sensor, sample or window.
Status check_for_analysis(Loaded& rec, const std::string& experiment) {
  const auto needed = sensors_needed(experiment);
  std::array<size_t, 3> n{};
  for (const auto& s : rec.samples) ++n[record::sensor_index(s.sensor)];
  std::string names;
  for (SensorId sn : needed) names += (names.empty() ? "" : ", ") + std::string(record::sensor_name(sn));
  for (SensorId sn : needed)
    if (n[record::sensor_index(sn)] == 0)
      return make_error(ErrorKind::InvalidArgument,
                        fmt::format("no {} samples: the {} experiment reads the {} (a recording of another sensor set)",
                                    record::sensor_name(sn), experiment, names))
          .with_device(rec.path);
  const auto is_needed = [&](SensorId sn) { return std::find(needed.begin(), needed.end(), sn) != needed.end(); };

  // Units: a recording holds SI values (FORMAT.md: m/s², µT, rad/s). On the
  // rig the board is still or turns slowly about its centre, so the
  // accelerometer's magnitude averages about g and the magnetometer's the
  // Earth's field (25–65 µT, WMM); values in g, mg, gauss or nT are off by a
  // factor of 10 or more, and every angle from them would be wrong.
  {
    std::array<double, 3> sum{};
    for (const auto& s : rec.samples) sum[record::sensor_index(s.sensor)] += s.value.norm();
    const auto check = [&](SensorId sn, double lo, double hi, const char* expected,
                           std::initializer_list<std::pair<double, const char*>> likely) -> Status {
      const size_t k = record::sensor_index(sn);
      if (!is_needed(sn) || n[k] == 0) return {};
      const double mean = sum[k] / static_cast<double>(n[k]);
      if (mean >= lo && mean <= hi) return {};
      std::string guess;
      for (const auto& [factor, unit] : likely)
        if (mean * factor >= lo && mean * factor <= hi) guess = fmt::format(": they look like {}", unit);
      return make_error(ErrorKind::InvalidArgument,
                        fmt::format("the {}'s values average {:.4g} {} in magnitude, where the rig gives {}{}, not the "
                                    "{} a recording holds (wrong units written)",
                                    record::sensor_name(sn), mean, record::sensor_unit(sn), expected, guess,
                                    record::sensor_unit(sn)))
          .with_device(rec.path);
    };
    IMULAB_TRY(check(SensorId::Accel, 7.0, 13.0, "about g = 9.81 m/s^2",
                     {{units::kStandardGravity_mps2, "g"}, {units::kStandardGravity_mps2 / 1000.0, "mg"}}));
    IMULAB_TRY(check(SensorId::Mag, 10.0, 150.0, "the Earth's field (25 to 65 uT)", {{100.0, "gauss"}, {0.001, "nT"}}));
  }

  // Saturated samples (an axis at the end of its range, the driver's flag)
  // bias every mean and fit they are in: left out and counted, except the
  // gyroscope's in the spins, where reaching the range is what is measured.
  const auto spins = rec.plan.in_phase("spin");
  std::array<size_t, 3> saturated{};
  std::erase_if(rec.samples, [&](const StudySample& s) {
    if (!s.saturated()) return false;
    if (experiment == "gyro" && s.sensor == SensorId::Gyro &&
        std::any_of(spins.begin(), spins.end(), [&](const Window* w) { return s.t >= w->start && s.t <= w->end; }))
      return false;
    ++saturated[record::sensor_index(s.sensor)];
    return true;
  });
  for (SensorId sn : record::kAllSensors)
    if (saturated[record::sensor_index(sn)] > 0)
      rec.warnings.push_back(fmt::format("{}: {} saturated {} sample(s) (an axis at the end of its range) left out",
                                         rec.path, saturated[record::sensor_index(sn)], record::sensor_name(sn)));

  // Every window of the plan must have samples: a recording cut before it,
  // or of another plan, cannot give its numbers.
  Nanos last{0};
  for (const auto& s : rec.samples) last = std::max(last, s.t);
  for (const auto& w : rec.plan.windows) {
    const bool any = std::any_of(rec.samples.begin(), rec.samples.end(), [&](const StudySample& s) {
      return is_needed(s.sensor) && s.t >= w.start && s.t <= w.end;
    });
    if (!any)
      return make_error(ErrorKind::InvalidArgument,
                        fmt::format("no {} samples in the plan's window \"{}\" (t = {:.1f} to {:.1f} s){}", names,
                                    w.name.empty() ? w.phase : w.name, to_seconds(w.start), to_seconds(w.end),
                                    last < w.start ? fmt::format(": the recording ends at t = {:.1f} s (cut short; run "
                                                                 "the study without --from to record it again)",
                                                                 to_seconds(last))
                                                   : !rec.complete && !rec.warnings.empty()
                                                         ? ": samples missing, the recording is damaged (" +
                                                               rec.warnings.front() + ")"
                                                         : std::string(": samples missing")))
          .with_device(rec.path);
  }

  // Gaps in a sensor's stamps inside a window. The Allan deviation needs
  // uniform sampling (one reading per τ0 = 0.1 s): a gap of more than 5
  // periods in its still window is refused, as imulab allan does; elsewhere
  // a window just has fewer readings, and gaps over 1 s are counted.
  const auto in_window = [&](Nanos a, Nanos b, const std::string& phase) -> const Window* {
    for (const auto& w : rec.plan.windows)
      if ((phase.empty() || w.phase == phase) && a < w.end && b > w.start) return &w;
    return nullptr;
  };
  std::array<std::optional<Nanos>, 3> prev;
  std::array<size_t, 3> index{}, gaps{};
  std::array<double, 3> longest{};
  for (const auto& s : rec.samples) {
    const size_t k = record::sensor_index(s.sensor);
    const size_t i = index[k]++;
    const auto before = prev[k];
    prev[k] = s.t;
    if (!before || !is_needed(s.sensor)) continue;
    const double gap_s = to_seconds(s.t - *before);
    if (experiment == "allan" && gap_s > 0.5)
      if (const Window* w = in_window(*before, s.t, "static"))
        return make_error(ErrorKind::InvalidArgument,
                          fmt::format("{} sample {} (t = {:.3f} s) follows a gap of {:.3g} s ({:.0f} periods of 0.1 s) "
                                      "in the window \"{}\": the Allan deviation needs uniform sampling",
                                      record::sensor_name(s.sensor), i, to_seconds(s.t), gap_s, gap_s / 0.1, w->name))
            .with_device(rec.path);
    if (gap_s > 1.0 && in_window(*before, s.t, "") != nullptr) {
      ++gaps[k];
      longest[k] = std::max(longest[k], gap_s);
    }
  }
  for (SensorId sn : record::kAllSensors)
    if (gaps[record::sensor_index(sn)] > 0)
      rec.warnings.push_back(fmt::format("{}: {} gap(s) of over 1 s in the {}'s time stamps inside the plan's windows "
                                         "(the longest {:.3g} s): those windows have fewer readings",
                                         rec.path, gaps[record::sensor_index(sn)], record::sensor_name(sn),
                                         longest[record::sensor_index(sn)]));
  return {};
}

// The first number in `j` that is not finite, as a path ("x.angles[3].bias"):
// an analysis of a bad recording must be an error, never a NaN in results.json.
std::optional<std::string> non_finite(const json& j, const std::string& at) {
  if (j.is_number_float() && !std::isfinite(j.get<double>())) return at;
  if (j.is_object())
    for (const auto& [k, v] : j.items())
      if (auto p = non_finite(v, at.empty() ? k : at + "." + k)) return p;
  if (j.is_array())
    for (size_t i = 0; i < j.size(); ++i)
      if (auto p = non_finite(j[i], at + "[" + std::to_string(i) + "]")) return p;
  return std::nullopt;
}

}  // namespace

uint64_t experiment_seed(uint64_t study_seed, size_t index) { return study_seed * 16 + index + 1; }

json conclusions(const json& ex) {
  json out = json::array();
  // Accelerometer: inclination, from experiments 2 and 3.
  if (ex.contains("accel_accuracy")) {
    const double ex95 = get(ex, {"accel_accuracy", "x", "max_reading_error_95_deg"});
    const double ey95 = get(ex, {"accel_accuracy", "y", "max_reading_error_95_deg"});
    const double cx = get(ex, {"accel_accuracy", "x", "calibrated_max_reading_error_95_deg"});
    const double cy = get(ex, {"accel_accuracy", "y", "calibrated_max_reading_error_95_deg"});
    const double worst = std::max(ex95, ey95);
    const double worst_cal = std::isfinite(cx) && std::isfinite(cy) ? std::max(cx, cy) : std::nan("");
    const double span = std::min(get(ex, {"accel_range", "x", "span_deg"}, 360.0), get(ex, {"accel_range", "y", "span_deg"}, 360.0));
    const double use = std::isfinite(worst_cal) ? worst_cal : worst;
    const std::string application =
        use <= 0.5 ? "precision inclination (levelling, alignment)"
        : use <= 2.0 ? "static tilt sensing (platform attitude, levelling aid)"
                     : "coarse static orientation (which way up, tilt alarms)";
    out.push_back({{"sensor", "accelerometer"},
                   {"application", application},
                   {"error_95_deg", worst},
                   {"error_95_calibrated_deg", std::isfinite(worst_cal) ? json(worst_cal) : json(nullptr)},
                   {"range_deg", span},
                   {"text", fmt::format("Accelerometer (ADXL345): tilt about X and Y over a full turn ({:.0f}° covered). "
                                        "One reading is within ±{:.2f}° (X) and ±{:.2f}° (Y) of the truth at 95 % by "
                                        "the thesis's method with the offset registers only{}. Use: {}. Only at rest "
                                        "or slow motion (any acceleration tilts it), and not for heading.",
                                        span, ex95, ey95,
                                        std::isfinite(worst_cal)
                                            ? fmt::format(", ±{:.2f}° after the 12-parameter calibration", worst_cal)
                                            : std::string(),
                                        application)}});
  }
  if (ex.contains("mag")) {
    const double e = get(ex, {"mag", "max_reading_error_95_deg"});
    const double ep = get(ex, {"mag", "product_max_reading_error_95_deg"});
    const double lo = get(ex, {"mag", "range", "lowest_deg"}), hi = get(ex, {"mag", "range", "highest_deg"});
    const double use = std::isfinite(ep) ? std::min(e, ep) : e;
    const std::string application = use <= 1.0 ? "compass heading (navigation, antenna or panel pointing)"
                                                : "approximate heading (which quadrant)";
    out.push_back({{"sensor", "magnetometer"},
                   {"application", application},
                   {"error_95_deg", e},
                   {"error_95_product_deg", std::isfinite(ep) ? json(ep) : json(nullptr)},
                   {"range_deg", {lo, hi}},
                   {"text", fmt::format("Magnetometer (HMC5883L): heading over {:.0f}..{:.0f}°. One reading within "
                                        "±{:.2f}° at 95 % with the thesis's min/max correction (its Table 11 claimed "
                                        "±0.16°: σ only), ±{:.2f}° with the ellipsoid calibration and tilt "
                                        "compensation. Use: {}, calibrated where it is used, away from iron.",
                                        lo, hi, e, ep, application)}});
  }
  if (ex.contains("gyro")) {
    double worst_slope = 0;
    for (const auto& d : ex["gyro"].value("drift", json::array()))
      worst_slope = std::max(worst_slope, std::abs(d.value("mean_slope_dps", 0.0)));
    const double range = get(ex, {"gyro", "range", "largest_rate_read_dps"});
    double th10 = 0;
    for (const auto& a : ex["gyro"]["dead_zone"].value("axes", json::array()))
      th10 = std::max(th10, a.value("threshold_n10_dps", 0.0));
    const double seconds_per_degree = worst_slope > 0 ? 1.0 / worst_slope : std::nan("");
    double n_arw = std::nan(""), b = std::nan("");
    if (ex.contains("allan") && ex["allan"].contains("gyroscope")) {
      n_arw = 0;
      b = 0;
      for (const auto& a : ex["allan"]["gyroscope"]) {
        n_arw = std::max(n_arw, a["white_N"].value("value", 0.0));
        b = std::max(b, a.value("bias_instability_from_minimum", 0.0));
      }
    }
    out.push_back({{"sensor", "gyroscope"},
                   {"application", "turn rates and short-term rotation angles; long-term orientation only fused"},
                   {"range_dps", range},
                   {"detection_threshold_1s_dps", th10},
                   {"worst_drift_dps", worst_slope},
                   {"seconds_to_1deg", seconds_per_degree},
                   {"arw_rad_s_sqrt_hz", std::isfinite(n_arw) ? json(n_arw) : json(nullptr)},
                   {"bias_instability_rad_s", std::isfinite(b) ? json(b) : json(nullptr)},
                   {"text", fmt::format("Gyroscope (ITG-3200): rates up to {:.0f} °/s read (the ±2000 °/s full scale); "
                                        "a rate of {:.3f} °/s is detected from one second of readings (the thesis's "
                                        "\"dead zone\" of 1 LSB is no limit). With the thesis's start-up bias the "
                                        "angle drifts up to {:.3f} °/s as the die warms: 1° is lost within {:.0f} s. "
                                        "Use: turn rates, and angles over seconds; beyond that only with a bias "
                                        "model (temperature) or fused with the accelerometer and magnetometer.{}",
                                        range, th10, worst_slope, seconds_per_degree,
                                        std::isfinite(n_arw)
                                            ? fmt::format(" Noise: angle random walk {:.3f} °/√h, bias instability "
                                                          "{:.4f} °/s.",
                                                          n_arw * 180.0 / M_PI * 60.0, b * 180.0 / M_PI)
                                            : std::string())}});
  }
  if (ex.contains("fusion") && ex["fusion"].is_object() && !ex["fusion"].empty()) {
    std::string best;
    double best_rms = 1e9;
    for (const auto& [name, v] : ex["fusion"].items()) {
      if (!v.is_object()) continue;  // "recording_complete"
      const double r = v.value("rms_total_deg", 1e9);
      if (r < best_rms) {
        best_rms = r;
        best = name;
      }
    }
    const double mx = get(ex, {"fusion", best.c_str(), "max_total_deg"});
    out.push_back({{"sensor", "fused (all three)"},
                   {"application", "orientation in motion (attitude and heading)"},
                   {"best_filter", best},
                   {"rms_error_deg", best_rms},
                   {"max_error_deg", mx},
                   {"text", fmt::format("All three fused ({} filter, the best here): orientation within {:.2f}° rms, "
                                        "{:.2f}° at worst, while the board turns. Use: attitude and heading in motion, "
                                        "where no sensor alone is good enough.",
                                        best, best_rms, mx)}});
  }
  return out;
}

Result<StudyResult> run_study(const StudyOptions& o, const StudyProgress& progress) {
  std::set<std::string> only(o.only.begin(), o.only.end());
  for (const auto& n : o.only)
    if (find_experiment(n) == nullptr) {
      std::string known;
      for (const auto& e : experiments()) known += (known.empty() ? "" : ", ") + e.name;
      return usage(fmt::format("unknown experiment \"{}\" (known: {})", n, known));
    }
  if (o.from) {
    std::error_code ec;
    if (!fs::is_directory(*o.from, ec)) return usage(fmt::format("--from {}: not a directory", o.from->string()));
    bool any = false;
    for (const auto& e : experiments()) any = any || find_recording(*o.from, e.name).has_value();
    if (!any)
      return usage(fmt::format("--from {}: no study recordings in it (expected recordings/<experiment>.imrec)",
                               o.from->string()));
  }
  IMULAB_TRY(prepare_dir(o.out, "--out"));
  const fs::path rec_dir = o.out / "recordings";
  if (!o.from) IMULAB_TRY(prepare_dir(rec_dir, "the recordings folder"));
  // A DIR of another study (seed, configuration, quick, guided or not, board) is refused, not mixed.
  const std::string identity = o.identity.empty() ? emulator_identity(o, false) : o.identity;
  if (!o.from) IMULAB_TRY(check_identity(o.out, identity));

  StudyResult r;
  Context ctx;
  // A given calibration replaces experiment 1's sections that it has, before
  // the first experiment and again after experiment 1 has made its own.
  const auto apply_given = [&] {
    if (!o.calibration) return;
    if (o.calibration->accel) ctx.ours.accel = o.calibration->accel;
    if (o.calibration->mag) ctx.ours.mag = o.calibration->mag;
    if (o.calibration->gyro) ctx.ours.gyro = o.calibration->gyro;
  };
  apply_given();
  report::Document doc;
  doc.title = "imulab study — reliability and precision of the SparkFun 9DOF Sensor Stick";
  doc.subtitle = "The thesis's experiments (2016) on " +
                 std::string(o.from                  ? "recorded data"
                             : !o.source.empty() ? "a " + o.source + " run, each step prompted and its hold found by rest detection"
                                                 : "the emulated sensor stick, on a virtual rig, in virtual time") +
                 ", with corrected statistics, the Allan deviation and fused orientation";
  doc.provenance = {{"program", "imulab 0.1.0"},
                    {"source", o.from ? "recordings in " + o.from->string() : !o.source.empty() ? o.source : "emulated sensor stick"},
                    {"seed", std::to_string(o.seed)},
                    {"mode", o.quick ? "quick" : "default"},
                    {"calibration", o.calibration ? o.calibration_id : "experiment 1's (the study's own)"}};
  report::Section intro{"about", "About this report", {}};
  intro.blocks.push_back(report::Paragraph{
      "Each section is one experiment of the thesis (SPEC §3), reproduced: its tables beside the thesis's "
      "published values, and the statistics it lacked (SPEC §4): trueness as well as precision, Student-t and "
      "prediction intervals, GUM uncertainty budgets with the protractor's and the quantisation's type B, the "
      "dead zone as a detection threshold, drift as a regression with its standard error, the Allan deviation "
      "and fused orientation. Every experiment's samples are in recordings/<experiment>.imrec; `imulab study "
      "--from DIR` re-analyses them, and results.json holds every number."});
  doc.sections.push_back(intro);

  const auto& list = experiments();
  std::optional<std::pair<std::string, std::string>> first_identity;  // --from: (identity, file) of the first
  json ex = json::object();
  json files = json::object();
  for (size_t i = 0; i < list.size(); ++i) {
    const Experiment& e = list[i];
    if (!only.empty() && !only.count(e.name)) continue;
    const auto report_stage = [&](Stage s, double f) {
      if (progress) progress(i, list.size(), e.name, s, f);
    };
    fs::path path;
    if (o.from) {
      auto p = find_recording(*o.from, e.name);
      if (!p && only.count(e.name))
        return usage(fmt::format("--from {}: no recording of \"{}\" (expected {})", o.from->string(), e.name,
                                 (*o.from / "recordings" / (e.name + ".imrec")).string()));
      if (!p) {
        r.warnings.push_back(fmt::format("--from {}: no recording of \"{}\": not analysed{}", o.from->string(), e.name,
                                         e.name == "calibration" ? " (the later experiments apply no calibration of "
                                                                   "their own)"
                                                                 : ""));
        doc.sections.push_back({e.name, e.title, {report::Paragraph{"No recording of this experiment in " + o.from->string() + "."}}});
        continue;
      }
      path = *p;
    } else {
      path = rec_dir / (e.name + ".imrec");
      if (recording_complete(path.string(), e.name)) {
        r.reused.push_back(e.name);
        report_stage(Stage::Reusing, 1.0);
      } else if (!o.acquire) {
        return usage(fmt::format("{}: not recorded (or cut)", path.string()));
      } else {
        sim::StickConfig cfg = o.config;
        cfg.seed = experiment_seed(o.seed, i);
        IMULAB_TRY(acquire_emulated(path.string(), e.name, e.plan(o.quick), cfg, e.spec,
                                    [&](double f) { report_stage(Stage::Recording, f); }, identity));
        r.recorded.push_back(e.name);
      }
    }
    report_stage(Stage::Analysing, 0.0);
    IMULAB_TRY_ASSIGN(Loaded loaded, load_recording(path.string()));
    if (loaded.experiment != e.name)
      return usage(fmt::format("{}: a recording of \"{}\", not of \"{}\"", path.string(), loaded.experiment, e.name));
    if (o.from) {
      // One study's recordings: another seed, configuration, --quick (other
      // plans) or board would mix two sticks' numbers (experiment 1's
      // calibration applied to another one's data).
      std::string id;
      for (const auto& [k, v] : loaded.header.extra)
        if (k == kIdentityKey) id = v;
      if (!first_identity) first_identity = std::make_pair(id, path.string());
      else if (id != first_identity->first)
        return usage(fmt::format("{}: a recording of another study ({}; {}: {}): analyse each study's folder on its own",
                                 path.string(), id.empty() ? "no study identity" : id, first_identity->second,
                                 first_identity->first.empty() ? "no study identity" : first_identity->first));
    }
    IMULAB_TRY(check_for_analysis(loaded, e.name));
    auto analysis = e.analyse(loaded, ctx);
    if (!analysis) return Error(analysis.error()).with_device(path.string());
    if (auto at = non_finite(analysis->results, ""))
      return usage(fmt::format("{}: the {} analysis gave a result that is not a number ({}) from this recording: its "
                               "samples cannot give that figure",
                               path.string(), e.name, *at));
    analysis->section.title = e.title;
    if (!loaded.complete)
      analysis->section.blocks.insert(analysis->section.blocks.begin(),
                                      report::Paragraph{"Warning: this recording was cut or damaged; only its readable "
                                                        "blocks were analysed."});
    analysis->results["recording_complete"] = loaded.complete;
    analysis->results["warnings"] = loaded.warnings;
    if (!loaded.warnings.empty()) {
      report::Paragraph p{"Warnings about this recording:"};
      for (const auto& w : loaded.warnings) p.text += " " + w + ".";
      analysis->section.blocks.insert(analysis->section.blocks.begin(), p);
    }
    r.warnings.insert(r.warnings.end(), loaded.warnings.begin(), loaded.warnings.end());
    ex[e.name] = analysis->results;
    files[e.name] = fs::relative(path, o.from ? *o.from : o.out).string();
    ctx.results[e.name] = analysis->results;
    apply_given();
    doc.sections.push_back(std::move(analysis->section));
    report_stage(Stage::Done, 1.0);
  }
  const json concl = conclusions(ex);
  report::Section cs{"conclusions", "Conclusions per sensor", {}};
  cs.blocks.push_back(report::Paragraph{"Computed from the results above (results.json \"conclusions\"): which "
                                        "sensor for which application, with which error and range."});
  report::Table ct;
  ct.id = "conclusions";
  ct.title = "Which sensor for which application";
  ct.columns = {"sensor", "application", "error / range"};
  for (const auto& c : concl) {
    cs.blocks.push_back(report::Paragraph{c.value("text", "")});
    std::string what;
    if (c.contains("error_95_deg")) what = fmt::format("±{:.2f}° (95 %, one reading)", c["error_95_deg"].get<double>());
    if (c.contains("worst_drift_dps")) what = fmt::format("drift up to {:.3f} °/s; ±{:.0f} °/s", c["worst_drift_dps"].get<double>(), c["range_dps"].get<double>());
    if (c.contains("rms_error_deg")) what = fmt::format("{:.2f}° rms ({})", c["rms_error_deg"].get<double>(), c["best_filter"].get<std::string>());
    ct.rows.push_back({txt(c.value("sensor", "")), txt(c.value("application", "")), txt(what)});
  }
  cs.blocks.push_back(ct);
  // The thesis's own conclusions (SPEC §3) beside ours.
  cs.blocks.push_back(report::Paragraph{"The thesis concluded: magnetometer heading good to a few tenths of a degree, "
                                        "accelerometer inclination within ±3°, gyroscope 1°."});
  doc.sections.push_back(cs);

  r.results = {{"schema", "imulab-study/1"},
               {"seed", o.seed},
               {"quick", o.quick},
               {"source", !o.source.empty() ? o.source : o.from ? "recordings" : "emulator"},
               {"recordings", files},
               {"experiments", ex},
               {"warnings", r.warnings},
               {"conclusions", concl},
               // Which calibration the experiments after the first applied.
               {"calibration", o.calibration ? json{{"source", "file"}, {"id", o.calibration_id}}
                                             : json{{"source", "experiment 1"}}}};
  IMULAB_TRY(write_text(o.out / "results.json", r.results.dump(2) + "\n"));
  IMULAB_TRY(write_text(o.out / "report.html", report::render_html(doc)));
  IMULAB_TRY(write_text(o.out / "report.json", report::to_json(doc).dump(1) + "\n"));
  IMULAB_TRY(prepare_dir(o.out / "tables", "the tables folder"));
  IMULAB_TRY(report::write_table_csvs(doc, o.out / "tables"));
  if (!ctx.kalibr_yaml.empty()) IMULAB_TRY(write_text(o.out / "kalibr_imu.yaml", ctx.kalibr_yaml));
  r.document = std::move(doc);
  return r;
}

}  // namespace imulab::study
