// imulab allan: the overlapping Allan deviation of a static recording and
// the noise terms fitted to it (src/stats), per chip axis.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <vector>

#include "commands.hpp"
#include "devices/itg3200/registers.hpp"
#include "record/reader.hpp"
#include "record/time_order.hpp"
#include "stats/allan.hpp"
#include "stats/noise_fit.hpp"

namespace imulab::app {
namespace {

struct AllanOptions {
  std::string file;
  std::string sensor = "gyroscope";
  bool json = false;
  std::string yaml;
  int points_per_decade = 10;
  double min_tau_s = -1.0;  // < 0: from the chip's low-pass filter
};

constexpr size_t kMinSamples = 100;
constexpr double kMinDuration_s = 10.0;
constexpr double kWindow_s = 1.0;
// The longest step between two samples analysed as contiguous, in output
// periods (4 lost reads in a row); a longer gap is refused.
constexpr double kMaxGapPeriods = 5.0;

// A recording is static when no 1 s mean of any axis differs from the
// previous one by more than this (a turn of the rig at even 1 °/s for a
// second, a 1° tilt, a 2 µT change of field seen when the board turns): far
// above the noise of a 1 s mean (gyro ~0.01 °/s, accel ~1 mg), far below a move.
double motion_threshold(record::SensorId s) {
  switch (s) {
    case record::SensorId::Gyro: return 0.5 * std::numbers::pi / 180.0;  // rad/s
    case record::SensorId::Accel: return 0.2;                            // m/s² (~1.2° of tilt)
    case record::SensorId::Mag: return 2.0;                              // µT
  }
  return 0.0;
}

struct Series {
  record::SensorId sensor;
  std::array<std::vector<double>, 3> axis;
  double tau0_s = 0.0;
  double min_tau_s = 0.0;
  // Warnings about the input, printed only when the analysis succeeds (a
  // refused input is one line on stderr: the error).
  std::vector<std::string> notes;
  size_t saturated = 0;  // samples left out as clipped
};

// The chip's first-order low-pass time constant, when the header's register
// snapshot names one (the ITG-3200's DLPF_CFG; the ADXL345's bandwidth is
// ODR/2 and the HMC5883L averages within one sample: none to skip).
double filter_time_constant_s(const record::ChipInfo& chip) {
  if (chip.sensor != record::SensorId::Gyro) return 0.0;
  namespace itg = devices::itg3200;
  for (const auto& [reg, value] : chip.registers)
    if (reg == static_cast<uint8_t>(itg::Register::DLPF_FS))
      if (auto e = itg::dlpf_entry(value & itg::dlpf_fs::kDlpfCfgMask)) return 1.0 / (2.0 * std::numbers::pi * e->bandwidth_hz);
  return 0.0;
}

// What the analysis keeps of a sample: 40 bytes, not a SampleRecord's ~150.
// The recording is scanned (RecordingReader::scan), not loaded whole, so the
// memory is this plus the series, whatever else the file holds.
struct Reading {
  Nanos t{0};
  std::array<double, 3> value{};
  bool saturated = false;
};
using Readings = std::array<std::vector<Reading>, record::kAllSensors.size()>;  // by sensor_index

Result<Series> load_series(const record::Header& header, const std::vector<Reading>& samples, const std::string& file,
                           record::SensorId sensor, double min_tau_override) {
  const char* name = record::sensor_name(sensor);
  const record::ChipInfo* chip = header.chip(sensor);
  if (!chip || samples.empty())
    return make_error(ErrorKind::InvalidArgument, fmt::format("no {} samples in the recording", name)).with_device(file);
  Series s{sensor, {}, 0.0, 0.0};
  // τ0: the chip's configured output rate (the acquisition reads every
  // sample it makes); the time stamps only when the header has none.
  std::vector<double> dt;
  dt.reserve(samples.size());
  for (size_t i = 1; i < samples.size(); ++i) dt.push_back(to_seconds(samples[i].t - samples[i - 1].t));
  double median_dt = 0.0;
  if (!dt.empty()) {
    std::nth_element(dt.begin(), dt.begin() + static_cast<std::ptrdiff_t>(dt.size() / 2), dt.end());
    median_dt = dt[dt.size() / 2];
  }
  s.tau0_s = chip->output_rate_hz > 0.0 ? 1.0 / chip->output_rate_hz : median_dt;
  const double duration_s = static_cast<double>(samples.size()) * s.tau0_s;
  if (samples.size() < kMinSamples || duration_s < kMinDuration_s || !(s.tau0_s > 0.0))
    return make_error(ErrorKind::InvalidArgument,
                      fmt::format("{} {} samples ({:.1f} s): too short, an Allan analysis needs at least {} samples "
                                  "and {:.0f} s (N/4 sets the longest averaging time)",
                                  samples.size(), name, duration_s, kMinSamples, kMinDuration_s))
        .with_device(file);
  if (median_dt > 0.0 && std::abs(median_dt - s.tau0_s) > 0.01 * s.tau0_s)
    s.notes.push_back(fmt::format("{}: time stamps are {:.6g} s apart, the header's rate says {:.6g} s: using the rate",
                                  name, median_dt, s.tau0_s));
  // The overlapping estimator assumes one sample every τ0 (SP 1065 §5.2.4):
  // time going back or standing still is a broken file (record::TimeOrderCheck,
  // shared with calibrate --from), and a gap of more
  // than kMaxGapPeriods output periods would splice two stretches of noise
  // together at the wrong averaging times: both refused, naming the sample.
  // A shorter gap (at most a few lost reads) is counted and the samples are
  // analysed as contiguous.
  size_t gaps = 0;
  record::TimeOrderCheck order(sensor);
  for (size_t i = 0; i < samples.size(); ++i) {
    Status in_order = order.next(samples[i].t);
    if (!in_order) return std::move(in_order.error()).with_device(file);
    if (i == 0) continue;
    const double t1 = to_seconds(samples[i].t);
    const double step = t1 - to_seconds(samples[i - 1].t);
    if (step > kMaxGapPeriods * s.tau0_s)
      return make_error(ErrorKind::InvalidArgument,
                        fmt::format("{} sample {} (t = {:.6f} s) follows a gap of {:.4g} s ({:.0f} output periods; "
                                    "more than {:.0f}): an Allan analysis needs uniform sampling, analyse the parts "
                                    "apart",
                                    name, i, t1, step, step / s.tau0_s, kMaxGapPeriods))
          .with_device(file);
    gaps += step > 1.5 * s.tau0_s;
  }
  if (gaps > 0)
    s.notes.push_back(fmt::format("{}: {} short gap(s) in the time stamps (at most {:.0f} periods: samples missing): "
                                  "analysed as contiguous",
                                  name, gaps, kMaxGapPeriods));
  // A clipped sample (the driver's saturation flag: an axis at the end of its
  // range, its value the range's end, not the quantity) would put a false
  // step into the averages: left out and counted, like a lost read; a run of
  // them longer than a short gap is refused as one. An overflowed axis (NaN:
  // the HMC5883L's -4096, value invalid) is refused outright.
  std::vector<Nanos> kept_t;
  size_t run = 0;
  for (size_t i = 0; i < samples.size(); ++i) {
    const Reading& smp = samples[i];
    for (int a = 0; a < 3; ++a)
      if (!std::isfinite(smp.value[a]))
        return make_error(ErrorKind::InvalidArgument,
                          fmt::format("{} sample {} (t = {:.3f} s) axis {} overflowed: no Allan deviation across it", name,
                                      i, to_seconds(smp.t), "xyz"[a]))
            .with_device(file);
    if (smp.saturated) {
      ++s.saturated;
      if (++run >= kMaxGapPeriods)
        return make_error(ErrorKind::InvalidArgument,
                          fmt::format("{} samples {} to {} (t = {:.3f} s) saturated: {} in a row left out would be "
                                      "a gap of {} periods (more than {:.0f}), and an Allan analysis needs uniform "
                                      "sampling",
                                      name, i + 1 - run, i, to_seconds(smp.t), run, run + 1, kMaxGapPeriods))
            .with_device(file);
      continue;
    }
    run = 0;
    kept_t.push_back(smp.t);
    for (int a = 0; a < 3; ++a) s.axis[a].push_back(smp.value[a]);
  }
  if (s.saturated > 0)
    s.notes.push_back(fmt::format("{}: {} saturated sample(s) (an axis at the end of its range) left out", name,
                                  s.saturated));
  // A constant axis (a stuck chip, or a flat line written by something
  // else): its Allan deviation is 0 at every τ, and a noise model fitted to
  // zeros says nothing: refused rather than reported as a perfect sensor.
  for (int a = 0; a < 3; ++a) {
    const auto [lo, hi] = std::minmax_element(s.axis[a].begin(), s.axis[a].end());
    if (*lo == *hi)
      return make_error(ErrorKind::InvalidArgument,
                        fmt::format("{} axis {} is constant (every one of its {} samples {:.6g} {}): a stuck chip, "
                                    "no noise to analyse",
                                    name, "xyz"[a], s.axis[a].size(), *lo, record::sensor_unit(sensor)))
          .with_device(file);
  }
  // Static: consecutive 1 s means.
  const auto per_window = std::max<size_t>(1, static_cast<size_t>(std::llround(kWindow_s / s.tau0_s)));
  const double threshold = motion_threshold(sensor);
  for (int a = 0; a < 3; ++a) {
    double previous = 0.0;
    for (size_t w = 0; (w + 1) * per_window <= kept_t.size(); ++w) {
      double mean = 0.0;
      for (size_t i = w * per_window; i < (w + 1) * per_window; ++i) mean += s.axis[a][i];
      mean /= static_cast<double>(per_window);
      if (w > 0 && std::abs(mean - previous) > threshold)
        return make_error(ErrorKind::InvalidArgument,
                          fmt::format("not a static recording: the {} axis {} 1 s mean changed by {:.4g} {} at "
                                      "t = {:.1f} s (more than {:.4g} {}): record with the board at rest",
                                      name, "xyz"[a], mean - previous, record::sensor_unit(sensor),
                                      to_seconds(kept_t[w * per_window] - kept_t[0]), threshold,
                                      record::sensor_unit(sensor)))
            .with_device(file);
      previous = mean;
    }
  }
  if (min_tau_override >= 0.0) {
    s.min_tau_s = min_tau_override;
  } else {
    // 100 filter time constants, but leave the fit at least the last
    // decade and a half of τ (up to N/4) on a short recording.
    const double filter_s = 100.0 * filter_time_constant_s(*chip);
    s.min_tau_s = std::min(filter_s, duration_s / 4.0 / 30.0);
    if (s.min_tau_s < filter_s)
      s.notes.push_back(fmt::format("{}: recording short for the low-pass filter: fit from tau {:.3g} s, not {:.3g} s "
                                    "(N a little low)",
                                    name, s.min_tau_s, filter_s));
  }
  // The fit needs points at τ ≥ min τ, and the longest τ is N/4 τ0.
  const double max_tau_s = static_cast<double>(s.axis[0].size() / 4) * s.tau0_s;
  if (s.min_tau_s > max_tau_s / 2.0)
    return make_error(ErrorKind::InvalidArgument,
                      fmt::format("{}: a fit from tau {:.4g} s needs a longer recording: its {} samples reach tau "
                                  "{:.4g} s (N/4 sample periods), and a fit needs averaging times over at least a "
                                  "factor of 2 up to that: record longer or lower --min-tau",
                                  name, s.min_tau_s, s.axis[0].size(), max_tau_s))
        .with_device(file);
  return s;
}

struct AxisResult {
  stats::AllanCurve curve;
  stats::NoiseModel model;
};

Result<std::array<AxisResult, 3>> analyse(const Series& s, int points_per_decade) {
  std::array<AxisResult, 3> out;
  for (int a = 0; a < 3; ++a) {
    IMULAB_TRY_ASSIGN(out[a].curve,
                      stats::overlapping_allan(s.axis[a], s.tau0_s, {.points_per_decade = points_per_decade}));
    IMULAB_TRY_ASSIGN(out[a].model, stats::fit_noise_model(out[a].curve, {.min_tau_s = s.min_tau_s}));
  }
  return out;
}

nlohmann::json term_json(const stats::NoiseTerm& t) {
  return {{"value", t.value}, {"uncertainty", t.uncertainty}, {"resolved", t.resolved}, {"upper_bound", t.upper_bound}};
}

nlohmann::json axis_json(const AxisResult& r, char axis) {
  nlohmann::json points = nlohmann::json::array();
  for (const auto& p : r.curve.points)
    points.push_back({{"tau_s", p.tau_s}, {"m", p.m}, {"adev", p.adev}, {"low", p.interval.low}, {"high", p.interval.high},
                      {"edf", p.edf}, {"noise", stats::to_string(p.noise)}});
  const auto& m = r.model;
  return {{"axis", std::string(1, axis)},
          {"points", points},
          {"terms",
           {{"quantization_Q", term_json(m.quantization)},
            {"white_N", term_json(m.white)},
            {"bias_instability_B", term_json(m.bias_instability)},
            {"rate_random_walk_K", term_json(m.rate_random_walk)},
            {"rate_ramp_R", term_json(m.rate_ramp)}}},
          {"bias_instability_from_minimum",
           {{"value", m.bias_instability_from_minimum},
            {"low", m.bias_instability_from_minimum_interval.low},
            {"high", m.bias_instability_from_minimum_interval.high},
            {"tau_s", m.tau_at_minimum_s}}},
          {"per_sample",
           {{"white", m.white_per_sample()}, {"random_walk", m.random_walk_per_sample()}, {"ramp", m.ramp_per_sample()}}},
          {"reduced_chi2", m.reduced_chi2}};
}

std::string term_text(const char* label, const stats::NoiseTerm& t, const std::string& unit) {
  if (!t.resolved) return fmt::format("  {:<28} not resolved (at most {:.4g} {})\n", label, t.upper_bound, unit);
  return fmt::format("  {:<28} {:.4g} ± {:.2g} {}\n", label, t.value, t.uncertainty, unit);
}

void print_text(const Series& s, const std::array<AxisResult, 3>& r) {
  const std::string u = record::sensor_unit(s.sensor);
  std::printf("%s: %zu samples, tau0 %.6g s; intervals %.1f %% (chi-squared, equivalent degrees of freedom)\n",
              record::sensor_name(s.sensor), s.axis[0].size(), s.tau0_s, 100.0 * r[0].curve.confidence);
  for (int a = 0; a < 3; ++a) {
    std::printf("\naxis %c\n  %12s %12s %12s %12s %9s  %s\n", "xyz"[a], "TAU_S", ("ADEV_" + u).c_str(), "LOW", "HIGH",
                "EDF", "NOISE");
    for (const auto& p : r[a].curve.points)
      std::printf("  %12.5g %12.5g %12.5g %12.5g %9.1f  %s\n", p.tau_s, p.adev, p.interval.low, p.interval.high, p.edf,
                  stats::to_string(p.noise));
    const auto& m = r[a].model;
    std::printf("  fit (tau >= %.3g s, %zu points, reduced chi2 %.2f):\n", s.min_tau_s, m.points_used, m.reduced_chi2);
    std::fputs(term_text("quantisation Q", m.quantization, u + "·s").c_str(), stdout);
    std::fputs(term_text("white N (random walk)", m.white, u + "/√Hz").c_str(), stdout);
    std::fputs(term_text("bias instability B", m.bias_instability, u).c_str(), stdout);
    std::fputs(term_text("rate random walk K", m.rate_random_walk, u + "/√s").c_str(), stdout);
    std::fputs(term_text("rate ramp R", m.rate_ramp, u + "/s").c_str(), stdout);
    std::printf("  %-28s %.4g %s (%.4g .. %.4g) at tau %.4g s\n", "B from the minimum (/0.664)",
                m.bias_instability_from_minimum, u.c_str(), m.bias_instability_from_minimum_interval.low,
                m.bias_instability_from_minimum_interval.high, m.tau_at_minimum_s);
    std::printf("  per sample: white %.4g %s, random-walk step %.4g %s, ramp %.4g %s\n", m.white_per_sample(), u.c_str(),
                m.random_walk_per_sample(), u.c_str(), m.ramp_per_sample(), u.c_str());
  }
}

int run_allan(const AllanOptions& o) {
  const auto sensor = record::sensor_from_name(o.sensor);
  if (!sensor) {
    std::fprintf(stderr, "imulab allan: --sensor %s: not gyroscope, accelerometer or magnetometer\n", o.sensor.c_str());
    return kExitUsage;
  }
  // The sensor analysed, and for --yaml (Kalibr wants both) the other of accelerometer and gyroscope.
  std::array<bool, record::kAllSensors.size()> keep{};
  keep[record::sensor_index(*sensor)] = true;
  if (!o.yaml.empty()) keep[record::sensor_index(record::SensorId::Accel)] = keep[record::sensor_index(record::SensorId::Gyro)] = true;
  Readings readings;
  auto reader = record::RecordingReader::scan(o.file, [&](const record::SampleRecord& r) {
    const size_t i = record::sensor_index(r.sensor);
    if (keep[i]) readings[i].push_back({r.sample.t, {r.sample.value[0], r.sample.value[1], r.sample.value[2]}, r.sample.saturated()});
  });
  if (!reader) return report_failure("allan", reader.error());
  auto series = load_series(reader->header(), readings[record::sensor_index(*sensor)], o.file, *sensor, o.min_tau_s);
  if (!series) return report_failure("allan", series.error());
  auto result = analyse(*series, o.points_per_decade);
  if (!result) return report_failure("allan", std::move(result.error()).with_device(o.file));
  // The input's warnings once it is known to be usable (a refusal is one line).
  if (!reader->recovery().complete()) std::fprintf(stderr, "imulab allan: %s", reader->recovery().to_string().c_str());
  for (const auto& n : series->notes) std::fprintf(stderr, "imulab allan: %s\n", n.c_str());

  if (!o.yaml.empty()) {
    // Kalibr wants both sensors: the other one is analysed too when recorded.
    std::vector<stats::NoiseModel> accel, gyro;
    double rate_hz = 1.0 / series->tau0_s;
    for (auto s : {record::SensorId::Accel, record::SensorId::Gyro}) {
      auto& into = s == record::SensorId::Accel ? accel : gyro;
      std::optional<std::array<AxisResult, 3>> other;
      if (s == *sensor) {
        other = *result;
      } else if (!readings[record::sensor_index(s)].empty()) {
        auto os = load_series(reader->header(), readings[record::sensor_index(s)], o.file, s, -1.0);
        if (!os) return report_failure("allan", os.error());
        auto r = analyse(*os, o.points_per_decade);
        if (!r) return report_failure("allan", std::move(r.error()).with_device(o.file));
        for (const auto& n : os->notes) std::fprintf(stderr, "imulab allan: %s\n", n.c_str());
        other = *r;
        if (s == record::SensorId::Gyro) rate_hz = 1.0 / os->tau0_s;
      }
      if (other)
        for (const auto& a : *other) into.push_back(a.model);
    }
    std::ofstream out(o.yaml);
    out << stats::kalibr_yaml(accel, gyro, rate_hz);
    out.close();
    if (!out) {
      std::fprintf(stderr, "imulab allan: %s: cannot write the YAML file\n", o.yaml.c_str());
      return kExitDeviceError;
    }
    std::fprintf(stderr, "imulab allan: wrote %s\n", o.yaml.c_str());
  }

  if (o.json) {
    nlohmann::json j{{"file", o.file},
                     {"sensor", record::sensor_name(*sensor)},
                     {"unit", record::sensor_unit(*sensor)},
                     {"samples", series->axis[0].size()},
                     {"tau0_s", series->tau0_s},
                     {"fit_min_tau_s", series->min_tau_s},
                     {"confidence", (*result)[0].curve.confidence},
                     {"axes", nlohmann::json::array()}};
    for (int a = 0; a < 3; ++a) j["axes"].push_back(axis_json((*result)[a], "xyz"[a]));
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    print_text(*series, *result);
  }
  return kExitOk;
}

}  // namespace

void add_allan_command(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("allan", "Allan deviation and noise terms of a static recording");
  cmd->footer(
      "Reads a recording made by imulab record with the board at rest, and for each chip axis prints the\n"
      "overlapping Allan deviation (NIST SP 1065) at log-spaced averaging times up to a quarter of the\n"
      "recording, each with its confidence interval (68.3 %, from equivalent degrees of freedom and the\n"
      "noise type identified at that time), and the noise terms fitted to it (IEEE Std 952): quantisation\n"
      "Q, white noise N (angle or velocity random walk), bias instability B (also as the curve's minimum\n"
      "/ 0.664), rate random walk K and rate ramp R, each with its standard uncertainty, in SI units on\n"
      "the chip's axes, and in per-sample form. --yaml writes Kalibr's imu.yaml noise keys.\n"
      "The sample period is the header's output rate. A recording is refused if it is too short (100\n"
      "samples, 10 s) or not static: a 1 s mean of an axis moving by more than 0.5 °/s (gyroscope),\n"
      "0.2 m/s² (accelerometer) or 2 µT (magnetometer) from the one before. For the gyroscope the fit\n"
      "starts at 100 time constants of its low-pass filter (from the recorded DLPF_CFG): below that the\n"
      "filter lowers the curve. Hours of recording resolve K and B; a minute resolves N.\n"
      "Refused, each as one line naming the sample: time stamps out of order or repeated, a gap of more\n"
      "than 5 output periods (the estimator needs uniform sampling; shorter gaps are counted and\n"
      "analysed as contiguous), an overflowed (NaN) axis, a constant axis (a stuck chip: its deviation\n"
      "would be 0 and the fit meaningless), a --min-tau above half the longest averaging time.\n"
      "Saturated samples (the driver's flag) are left out and counted; 5 in a row are a gap.");
  auto o = std::make_shared<AllanOptions>();
  cmd->add_option("file", o->file, "Recording made by imulab record")->required()->check(CLI::ExistingFile);
  cmd->add_option("--sensor", o->sensor, "gyroscope | accelerometer | magnetometer")->capture_default_str();
  cmd->add_flag("--json", o->json, "Machine-readable output");
  cmd->add_option("--yaml", o->yaml, "Write Kalibr noise parameters (accelerometer and gyroscope) to this file")
      ->type_name("OUT");
  cmd->add_option("--points-per-decade", o->points_per_decade, "Averaging times per decade")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  cmd->add_option("--min-tau", o->min_tau_s, "Fit only averaging times from this many seconds (default: see below)")
      ->check(CLI::Range(0.0, 1e9));
  cmd->callback([o, &exit_code] { exit_code = run_allan(*o); });
}

}  // namespace imulab::app
