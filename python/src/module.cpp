// The Python module imulab._imulab (python/README.md): thin pybind11
// wrappers over the project's C++ APIs, numpy arrays in and out. No
// algorithm lives here: each function converts arrays, calls the library,
// and converts the result (errors become exceptions with the library's
// message). Frames and units are the library's: board x forward, y left,
// z up; earth ENU; quaternions scalar first (w, x, y, z), board → ENU; SI
// units named in every key (src/fusion/filter.hpp, src/sim/physics.hpp).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "calib/accel_calibration.hpp"
#include "calib/mag_calibration.hpp"
#include "core/result.hpp"
#include "core/time.hpp"
#include "core/vec.hpp"
#include "fusion/filter.hpp"
#include "fusion/registry.hpp"
#include "record/reader.hpp"
#include "record/recording.hpp"
#include "sim/physics.hpp"
#include "stats/allan.hpp"
#include "stats/noise_fit.hpp"

namespace py = pybind11;
using namespace imulab;

namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

// A library error as a Python exception: bad input is a ValueError, the
// rest (files, parsing) a RuntimeError; the message is the library's.
[[noreturn]] void raise(const Error& e) {
  if (e.kind == ErrorKind::InvalidArgument) throw py::value_error(e.to_string());
  throw std::runtime_error(e.to_string());
}
template <class T>
T take(Result<T>&& r) {
  if (!r.ok()) raise(r.error());
  return std::move(r).value();
}

// (N, 3) float array → Vec3 rows; `name` for the message.
std::vector<Vec3> rows3(const Array& a, const char* name) {
  if (a.ndim() != 2 || a.shape(1) != 3) throw py::value_error(std::string(name) + ": expected an (N, 3) array");
  auto v = a.unchecked<2>();
  std::vector<Vec3> out(static_cast<size_t>(a.shape(0)));
  for (py::ssize_t i = 0; i < a.shape(0); ++i) out[static_cast<size_t>(i)] = Vec3(v(i, 0), v(i, 1), v(i, 2));
  return out;
}
Vec3 vec3(const Array& a, const char* name) {
  if (a.size() != 3) throw py::value_error(std::string(name) + ": expected 3 values");
  return Vec3(a.data()[0], a.data()[1], a.data()[2]);
}
Array to_array(const Vec3& v) {
  Array out(3);
  for (int i = 0; i < 3; ++i) out.mutable_data()[i] = v[i];
  return out;
}
Array to_array(const Mat3& m) {
  Array out({3, 3});
  auto o = out.mutable_unchecked<2>();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) o(r, c) = m(r, c);
  return out;
}
Array rows_to_array(const std::vector<Vec3>& rows) {
  Array out({static_cast<py::ssize_t>(rows.size()), py::ssize_t{3}});
  auto o = out.mutable_unchecked<2>();
  for (size_t i = 0; i < rows.size(); ++i)
    for (int k = 0; k < 3; ++k) o(static_cast<py::ssize_t>(i), k) = rows[i][k];
  return out;
}
Array quats_to_array(const std::vector<Quat>& qs) {
  Array out({static_cast<py::ssize_t>(qs.size()), py::ssize_t{4}});
  auto o = out.mutable_unchecked<2>();
  for (size_t i = 0; i < qs.size(); ++i) {
    const auto r = static_cast<py::ssize_t>(i);
    o(r, 0) = qs[i].w(), o(r, 1) = qs[i].x(), o(r, 2) = qs[i].y(), o(r, 3) = qs[i].z();
  }
  return out;
}
template <class T>
py::array_t<T> vector_to_array(const std::vector<T>& v) {
  py::array_t<T> out(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), out.mutable_data());
  return out;
}

// ---- recordings ----

const char* value_key(record::SensorId s) {
  switch (s) {
    case record::SensorId::Accel: return "acc_mps2";
    case record::SensorId::Mag: return "mag_uT";
    case record::SensorId::Gyro: return "gyr_rad_s";
  }
  return "value";
}

py::dict open_recording(const std::string& path) {
  record::RecordingReader reader = take(record::RecordingReader::open(path));
  const record::Header& h = reader.header();
  py::dict out;
  py::dict header;
  header["emulated"] = h.emulated;
  header["emulator_seed"] = h.emulator_seed;
  header["calibration_id"] = h.calibration_id;
  header["calibration_toml"] = h.calibration_toml;
  header["scenario_toml"] = h.scenario_toml;
  header["software_version"] = h.software_version;
  header["host_name"] = h.host_name;
  header["start_time_utc"] = h.start_time_utc;
  header["start_monotonic_ns"] = h.start_monotonic_ns;
  py::dict extra;
  for (const auto& [k, v] : h.extra) extra[py::str(k)] = v;
  header["extra"] = extra;
  py::list chips;
  for (const record::ChipInfo& c : h.chips) {
    py::dict chip;
    chip["sensor"] = record::sensor_name(c.sensor);
    chip["part"] = c.part;
    chip["chip_id"] = c.chip_id;
    chip["bus"] = c.bus;
    chip["address"] = c.address;
    chip["lsb_per_unit"] = c.lsb_per_unit;
    chip["unit"] = record::sensor_unit(c.sensor);
    chip["output_rate_hz"] = c.output_rate_hz;
    chips.append(chip);
  }
  header["chips"] = chips;
  out["header"] = header;

  for (record::SensorId id : record::kAllSensors) {
    const std::vector<record::SampleRecord> samples = reader.samples(id);
    const auto n = static_cast<py::ssize_t>(samples.size());
    py::array_t<int64_t> t_ns(n);
    Array t_s(n), value({n, py::ssize_t{3}}), temperature(n);
    py::array_t<int16_t> raw({n, py::ssize_t{3}});
    py::array_t<uint32_t> flags(n);
    static constexpr const char* kCounterNames[] = {"samples", "bus_errors", "not_ready", "saturated",
                                                    "overflows", "config_checks", "config_mismatches",
                                                    "reconfigurations"};
    std::vector<py::array_t<uint64_t>> counters;
    for (size_t k = 0; k < std::size(kCounterNames); ++k) counters.emplace_back(n);
    auto v = value.mutable_unchecked<2>();
    auto r = raw.mutable_unchecked<2>();
    bool any_temperature = false;
    for (py::ssize_t i = 0; i < n; ++i) {
      const record::SampleRecord& s = samples[static_cast<size_t>(i)];
      t_ns.mutable_data()[i] = s.sample.t.count();
      t_s.mutable_data()[i] = to_seconds(s.sample.t);
      for (int k = 0; k < 3; ++k) v(i, k) = s.sample.value[k], r(i, k) = s.sample.raw[static_cast<size_t>(k)];
      flags.mutable_data()[i] = s.sample.flags;
      temperature.mutable_data()[i] = s.temperature_c.value_or(NAN);
      any_temperature = any_temperature || s.temperature_c.has_value();
      const devices::DeviceCounters& c = s.sample.counters;
      const uint64_t values[] = {c.samples, c.bus_errors, c.not_ready, c.saturated,
                                 c.overflows, c.config_checks, c.config_mismatches, c.reconfigurations};
      for (size_t k = 0; k < std::size(kCounterNames); ++k) counters[k].mutable_data()[i] = values[k];
    }
    py::dict sensor;
    sensor["t_ns"] = t_ns;
    sensor["t_s"] = t_s;
    sensor[value_key(id)] = value;
    sensor["raw_counts"] = raw;
    sensor["flags"] = flags;
    if (any_temperature) sensor["temperature_c"] = temperature;
    py::dict counter_dict;
    for (size_t k = 0; k < std::size(kCounterNames); ++k) counter_dict[kCounterNames[k]] = counters[k];
    sensor["counters"] = counter_dict;
    out[record::sensor_name(id)] = sensor;
  }
  const record::RecoveryReport& rep = reader.recovery();
  py::dict recovery;
  recovery["complete"] = rep.complete();
  recovery["has_end"] = rep.has_end;
  recovery["data_blocks"] = rep.data_blocks;
  py::list issues;
  for (const record::RecoveryIssue& i : rep.issues) issues.append(i.message);
  recovery["issues"] = issues;
  out["recovery"] = recovery;
  return out;
}

// ---- fusion ----

fusion::ParamMap to_params(const std::optional<py::dict>& params) {
  fusion::ParamMap out;
  if (params)
    for (auto item : *params) out[py::cast<std::string>(item.first)] = py::cast<double>(item.second);
  return out;
}

py::dict fuse(const Array& t_s, const Array& gyr, const Array& acc, const std::optional<Array>& mag,
              const std::string& filter_name, const std::optional<py::dict>& params,
              std::optional<double> sample_period_s) {
  if (t_s.ndim() != 1) throw py::value_error("t_s: expected a 1-D array");
  const auto n = static_cast<size_t>(t_s.shape(0));
  const std::vector<Vec3> g = rows3(gyr, "gyr_rad_s"), a = rows3(acc, "acc_mps2");
  std::vector<Vec3> m;
  if (mag) m = rows3(*mag, "mag_uT");
  if (g.size() != n || a.size() != n || (mag && m.size() != n))
    throw py::value_error("t_s, gyr_rad_s, acc_mps2 and mag_uT must have the same number of rows");
  if (n < 2 && !sample_period_s) throw py::value_error("sample_period_s is needed with fewer than two samples");
  // The filters run at a fixed period (filter.hpp): the mean spacing of t_s
  // unless given.
  const double period_s = sample_period_s ? *sample_period_s
                                          : (t_s.data()[n - 1] - t_s.data()[0]) / static_cast<double>(n - 1);
  auto filter = take(fusion::make_filter(filter_name, period_s, to_params(params)));
  std::vector<Quat> q(n);
  std::vector<Vec3> bias(n);
  std::vector<uint32_t> flags(n);
  {
    py::gil_scoped_release release;  // one C++ loop, no Python object touched
    for (size_t i = 0; i < n; ++i) {
      fusion::ImuSample s;
      s.gyr_rad_s = g[i];
      s.acc_mps2 = a[i];
      // A row with a NaN is a missing magnetometer reading: a 6D update.
      if (mag && m[i].allFinite()) s.mag_uT = m[i];
      const fusion::Estimate e = filter->update(s);
      q[i] = e.earth_from_sensor;
      bias[i] = e.gyro_bias_rad_s;
      flags[i] = e.flags;
    }
  }
  py::dict out;
  out["q_wxyz"] = quats_to_array(q);
  out["gyro_bias_rad_s"] = rows_to_array(bias);
  out["flags"] = vector_to_array(flags);
  out["sample_period_s"] = period_s;
  out["filter"] = filter->name();
  return out;
}

py::list filters() {
  py::list out;
  for (const fusion::FilterInfo& f : fusion::filter_infos()) {
    py::dict d;
    d["name"] = f.name;
    d["summary"] = f.summary;
    py::list ps;
    for (const fusion::ParamInfo& p : f.params) {
      py::dict pd;
      pd["key"] = p.key, pd["unit"] = p.unit, pd["default"] = p.default_value, pd["min"] = p.min,
      pd["max"] = p.max, pd["doc"] = p.doc;
      ps.append(pd);
    }
    d["params"] = ps;
    out.append(d);
  }
  return out;
}

// ---- calibration ----

py::dict fit_accel(const Array& pose_means, double gravity_mps2) {
  calib::AccelFitOptions options;
  options.gravity_mps2 = gravity_mps2;
  const calib::AccelCalibration c = take(calib::fit_accel_calibration(rows3(pose_means, "pose_means_mps2"), options));
  py::dict out;
  out["bias_mps2"] = to_array(c.bias_mps2);
  out["bias_sigma_mps2"] = to_array(c.bias_sigma_mps2);
  out["scale"] = to_array(c.scale);
  out["scale_sigma"] = to_array(c.scale_sigma);
  out["misalignment_rad"] = to_array(c.misalignment_rad);
  out["misalignment_sigma_rad"] = to_array(c.misalignment_sigma_rad);
  out["correction"] = to_array(c.correction());
  out["residual_rms_mps2"] = c.residual_rms_mps2;
  out["residual_max_mps2"] = c.residual_max_mps2;
  out["raw_residual_rms_mps2"] = c.raw_residual_rms_mps2;
  out["poses"] = c.poses;
  return out;
}

py::dict fit_accel_reference(const Array& pose_means, const Array& references) {
  const std::vector<Vec3> means = rows3(pose_means, "pose_means_mps2"), refs = rows3(references, "reference_mps2");
  if (means.size() != refs.size()) throw py::value_error("pose_means_mps2 and reference_mps2 differ in length");
  std::vector<calib::ReferencePose> poses(means.size());
  for (size_t i = 0; i < means.size(); ++i) poses[i].mean_mps2 = means[i], poses[i].reference_mps2 = refs[i];
  const calib::AccelReferenceCalibration c = take(calib::fit_accel_reference(poses));
  py::dict out;
  out["sensitivity"] = to_array(c.sensitivity);
  out["sensitivity_sigma"] = to_array(c.sensitivity_sigma);
  out["bias_mps2"] = to_array(c.bias_mps2);
  out["bias_sigma_mps2"] = to_array(c.bias_sigma_mps2);
  out["scale"] = to_array(c.parts.scale);
  out["misalignment_rad"] = to_array(c.parts.misalignment_rad);
  out["mounting_rotation_rad"] = to_array(c.parts.mounting_rotation_rad);
  out["residual_rms_mps2"] = c.residual_rms_mps2;
  out["magnitude_residual_rms_mps2"] = c.magnitude_residual_rms_mps2;
  out["poses"] = c.poses;
  return out;
}

py::dict detect_poses(const Array& t_s, const Array& acc) {
  const std::vector<Vec3> a = rows3(acc, "acc_mps2");
  if (t_s.ndim() != 1 || static_cast<size_t>(t_s.shape(0)) != a.size())
    throw py::value_error("t_s and acc_mps2 must have the same number of rows");
  std::vector<calib::AccelSample> samples(a.size());
  for (size_t i = 0; i < a.size(); ++i) samples[i] = {t_s.data()[i], a[i]};
  const calib::RestDetection d = take(calib::detect_static_poses(samples, calib::RestDetectionParams{}));
  std::vector<Vec3> means, sds;
  std::vector<double> t0, t1;
  std::vector<uint64_t> counts;
  for (const calib::StaticPose& p : d.poses) {
    means.push_back(p.mean_mps2), sds.push_back(p.stddev_mps2), t0.push_back(p.t_start_s), t1.push_back(p.t_end_s);
    counts.push_back(p.count);
  }
  py::dict out;
  out["mean_mps2"] = rows_to_array(means);
  out["stddev_mps2"] = rows_to_array(sds);
  out["t_start_s"] = vector_to_array(t0);
  out["t_end_s"] = vector_to_array(t1);
  out["count"] = vector_to_array(counts);
  out["distinct_poses"] = d.distinct_poses;
  return out;
}

py::dict fit_mag(const Array& mag, std::optional<double> expected_field_uT,
                 std::optional<double> expected_horizontal_uT) {
  calib::MagFitOptions options;
  options.expected_field_uT = expected_field_uT;
  options.expected_horizontal_uT = expected_horizontal_uT;
  const calib::MagCalibration c = take(calib::calibrate_magnetometer(rows3(mag, "mag_uT"), options));
  py::dict out;
  out["method"] = calib::to_string(c.method);
  out["note"] = c.note;
  out["hard_iron_uT"] = to_array(c.hard_iron_uT);
  out["hard_iron_sigma_uT"] = to_array(c.hard_iron_sigma_uT);
  out["soft_iron"] = to_array(c.soft_iron);
  out["soft_iron_sigma"] = to_array(c.soft_iron_sigma);
  out["radius_uT"] = c.radius_uT;
  out["residual_rms_uT"] = c.quality.residual_rms_uT;
  out["coverage"] = c.quality.coverage;
  out["heading_error_deg"] = c.quality.heading_error_deg;
  out["uncorrected_axis"] = c.uncorrected_axis ? py::object(to_array(*c.uncorrected_axis)) : py::none();
  return out;
}

// ---- Allan deviation ----

std::span<const double> span1(const Array& x) {
  if (x.ndim() != 1) throw py::value_error("expected a 1-D array");
  return {x.data(), static_cast<size_t>(x.shape(0))};
}

stats::AllanCurve curve_of(const Array& x, double rate_hz, int per_decade, double confidence) {
  if (!(rate_hz > 0.0)) throw py::value_error("rate_hz must be positive");
  stats::AllanOptions options;
  options.points_per_decade = per_decade;
  options.confidence = confidence;
  return take(stats::overlapping_allan(span1(x), 1.0 / rate_hz, options));
}

py::dict allan(const Array& x, double rate_hz, int per_decade, double confidence) {
  const stats::AllanCurve c = curve_of(x, rate_hz, per_decade, confidence);
  const auto n = static_cast<py::ssize_t>(c.points.size());
  Array tau(n), adev(n), low(n), high(n), edf(n);
  py::array_t<uint64_t> m(n), terms(n);
  py::list noise;
  for (py::ssize_t i = 0; i < n; ++i) {
    const stats::AllanPoint& p = c.points[static_cast<size_t>(i)];
    tau.mutable_data()[i] = p.tau_s, adev.mutable_data()[i] = p.adev, low.mutable_data()[i] = p.interval.low,
    high.mutable_data()[i] = p.interval.high, edf.mutable_data()[i] = p.edf, m.mutable_data()[i] = p.m,
    terms.mutable_data()[i] = p.terms;
    noise.append(stats::to_string(p.noise));
  }
  py::dict out;
  out["tau_s"] = tau, out["adev"] = adev, out["adev_low"] = low, out["adev_high"] = high, out["edf"] = edf,
  out["m"] = m, out["terms"] = terms, out["noise"] = noise, out["confidence"] = c.confidence,
  out["tau0_s"] = c.tau0_s, out["samples"] = c.samples;
  return out;
}

py::dict term(const stats::NoiseTerm& t) {
  py::dict d;
  d["value"] = t.value, d["uncertainty"] = t.uncertainty, d["resolved"] = t.resolved, d["upper_bound"] = t.upper_bound;
  return d;
}

py::dict noise_terms(const Array& x, double rate_hz, double min_tau_s, int per_decade) {
  const stats::AllanCurve c = curve_of(x, rate_hz, per_decade, 0.683);
  stats::NoiseFitOptions options;
  options.min_tau_s = min_tau_s;
  const stats::NoiseModel mdl = take(stats::fit_noise_model(c, options));
  py::dict out;
  out["quantization"] = term(mdl.quantization);
  out["white"] = term(mdl.white);
  out["bias_instability"] = term(mdl.bias_instability);
  out["rate_random_walk"] = term(mdl.rate_random_walk);
  out["rate_ramp"] = term(mdl.rate_ramp);
  out["bias_instability_from_minimum"] = mdl.bias_instability_from_minimum;
  out["tau_at_minimum_s"] = mdl.tau_at_minimum_s;
  out["reduced_chi2"] = mdl.reduced_chi2;
  out["points_used"] = mdl.points_used;
  out["white_per_sample"] = mdl.white_per_sample();
  return out;
}

// ---- the emulator ----

std::shared_ptr<const sim::MotionProfile> motion_from(const py::object& motion) {
  // None: level, x north. (roll, pitch, heading) in degrees: held still.
  // A list of (t_s, roll_deg, pitch_deg, heading_deg): keyframes (ScriptedMotion).
  if (motion.is_none()) return std::make_shared<sim::StaticMotion>(sim::attitude_from_euler_deg(0, 0, 0));
  const auto items = py::cast<std::vector<py::object>>(motion);
  if (items.empty()) throw py::value_error("motion: empty");
  if (py::isinstance<py::float_>(items[0]) || py::isinstance<py::int_>(items[0])) {
    const auto e = py::cast<std::vector<double>>(motion);
    if (e.size() != 3) throw py::value_error("motion: (roll_deg, pitch_deg, heading_deg) or keyframes");
    return std::make_shared<sim::StaticMotion>(sim::attitude_from_euler_deg(e[0], e[1], e[2]));
  }
  std::vector<sim::ScriptedMotion::Keyframe> keys;
  for (const py::object& o : items) {
    const auto k = py::cast<std::vector<double>>(o);
    if (k.size() != 4) throw py::value_error("motion keyframe: (t_s, roll_deg, pitch_deg, heading_deg)");
    if (!keys.empty() && !(from_seconds(k[0]) > keys.back().t))
      throw py::value_error("motion keyframes: times must increase strictly");
    keys.push_back({from_seconds(k[0]), sim::attitude_from_euler_deg(k[1], k[2], k[3])});
  }
  return std::make_shared<sim::ScriptedMotion>(std::move(keys));
}

py::dict emulate(double duration_s, double rate_hz, const py::object& motion, uint64_t seed, bool calibrated,
                 const std::optional<Array>& accel_bias, const std::optional<Array>& accel_scale_error,
                 const std::optional<Array>& accel_misalignment, const std::optional<Array>& gyro_bias,
                 const std::optional<Array>& hard_iron, const std::optional<Array>& soft_iron, bool gyro_drift) {
  if (!(rate_hz > 0.0) || !(duration_s > 0.0)) throw py::value_error("duration_s and rate_hz must be positive");
  sim::ErrorModels e;
  if (calibrated) {  // as tests/fusion/emulated_run.cpp: white noise and the gyro's drift only
    for (sim::TriaxialErrorModel* m : {&e.accel, &e.mag, &e.gyro}) {
      m->bias.setZero(), m->turn_on_bias_sigma.setZero(), m->scale_error.setZero();
      m->misalignment_rad.setZero(), m->bias_temperature_coefficient.setZero();
    }
    e.accel.bias_instability = 0.0;
    e.hard_iron_uT.setZero();
    e.soft_iron.setIdentity();
  }
  if (!gyro_drift) e.gyro.bias_instability = 0.0, e.gyro.bias_random_walk = 0.0;
  if (accel_bias) e.accel.bias = vec3(*accel_bias, "accel_bias_mps2");
  if (accel_scale_error) e.accel.scale_error = vec3(*accel_scale_error, "accel_scale_error");
  if (accel_misalignment) e.accel.misalignment_rad = vec3(*accel_misalignment, "accel_misalignment_rad");
  if (gyro_bias) e.gyro.bias = vec3(*gyro_bias, "gyro_bias_rad_s");
  if (hard_iron) e.hard_iron_uT = vec3(*hard_iron, "hard_iron_uT");
  if (soft_iron) {
    if (soft_iron->size() != 9) throw py::value_error("soft_iron: expected a 3×3 matrix");
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) e.soft_iron(r, c) = soft_iron->data()[r * 3 + c];
  }
  auto physics = std::make_shared<sim::Physics>(sim::Site{}, e, motion_from(motion), seed);
  auto acc = physics->accel_input();
  auto gyr = physics->gyro_input();
  auto mag = physics->mag_input();
  const Vec3 field = physics->earth_field_enu_uT();
  // Magnetic north lies `declination` east of true north: turning the earth
  // frame by it about up puts magnetic north on y (a 9D filter's north).
  const Quat to_magnetic(Eigen::AngleAxisd(std::atan2(field.x(), field.y()), Vec3::UnitZ()));
  const double dt_s = 1.0 / rate_hz;
  const double bandwidth_hz = rate_hz / 2.0;  // each channel filtered to its Nyquist band
  const auto n = static_cast<size_t>(std::llround(duration_s * rate_hz));
  std::vector<double> t(n);
  std::vector<Vec3> a(n), g(n), m(n), rate(n);
  std::vector<Quat> truth(n), truth_mag(n);
  {
    py::gil_scoped_release release;
    for (size_t i = 0; i < n; ++i) {
      t[i] = static_cast<double>(i) * dt_s;
      const Nanos tn = from_seconds(t[i]);
      // The gyro sample is the mean rate over the period before t (a
      // sensor's filter averages the past): the mid-period rate.
      g[i] = gyr->sample(tn - from_seconds(0.5 * dt_s), bandwidth_hz);
      a[i] = acc->sample(tn, bandwidth_hz);
      m[i] = mag->sample(tn, bandwidth_hz);
      const sim::MotionState s = physics->truth(tn);
      truth[i] = s.orientation;
      truth_mag[i] = to_magnetic * s.orientation;
      rate[i] = s.angular_rate_rad_s;
    }
  }
  py::dict out;
  out["t_s"] = vector_to_array(t);
  out["acc_mps2"] = rows_to_array(a);
  out["gyr_rad_s"] = rows_to_array(g);
  out["mag_uT"] = rows_to_array(m);
  out["truth_q_wxyz"] = quats_to_array(truth);
  out["truth_magnetic_q_wxyz"] = quats_to_array(truth_mag);
  out["truth_rate_rad_s"] = rows_to_array(rate);
  out["field_enu_uT"] = to_array(field);
  out["declination_deg"] = physics->declination_deg();
  out["gravity_mps2"] = physics->gravity_mps2();
  py::dict errors;
  errors["accel_bias_mps2"] = to_array(e.accel.bias);
  errors["accel_scale_error"] = to_array(e.accel.scale_error);
  errors["accel_misalignment_rad"] = to_array(e.accel.misalignment_rad);
  errors["accel_noise_density_mps2_per_rthz"] = to_array(e.accel.noise_density);
  errors["gyro_bias_rad_s"] = to_array(e.gyro.bias);
  errors["gyro_noise_density_rad_s_per_rthz"] = to_array(e.gyro.noise_density);
  errors["hard_iron_uT"] = to_array(e.hard_iron_uT);
  errors["soft_iron"] = to_array(e.soft_iron);
  out["errors"] = errors;
  return out;
}

}  // namespace

PYBIND11_MODULE(_imulab, mod) {
  mod.doc() =
      "imulab: the SparkFun 9DOF Sensor Stick toolkit's C++ library from Python. Frames: board x forward, "
      "y left, z up; earth ENU (x east, y north, z up). Quaternions (w, x, y, z), scalar first, board -> ENU. "
      "SI units, named in every key: _s, _mps2 (m/s^2), _uT, _rad_s (rad/s), _deg.";
  mod.def("open_recording", &open_recording, py::arg("path"),
          "Read an imulab recording (imulab record -o FILE).\n\n"
          "Returns a dict: 'header' (chips with part, lsb_per_unit, output_rate_hz; calibration; emulator seed "
          "and scenario), 'recovery' (complete, issues), and per sensor 'accelerometer', 'magnetometer', "
          "'gyroscope' a dict of arrays: t_ns (int64, CLOCK_MONOTONIC or virtual time), t_s (s), the value in SI "
          "units in chip axes (acc_mps2 | mag_uT | gyr_rad_s, (N, 3), as measured: no calibration applied), "
          "raw_counts ((N, 3) int16), flags (uint32: bit 0-2 saturated x/y/z, 3 overflow, 4 from FIFO), "
          "temperature_c (gyroscope: die temperature, °C) and counters (dict of uint64 arrays: samples, "
          "bus_errors, not_ready, saturated, overflows, config_checks, config_mismatches, reconfigurations). "
          "A damaged or cut file gives what is readable, with recovery['issues'].");
  mod.def("fuse", &fuse, py::arg("t_s"), py::arg("gyr_rad_s"), py::arg("acc_mps2"), py::arg("mag_uT") = py::none(),
          py::arg("filter") = "vqf", py::arg("params") = py::none(), py::arg("sample_period_s") = py::none(),
          "Run an orientation filter over arrays in one call (the loop runs in C++).\n\n"
          "t_s (N,) s; gyr_rad_s (N, 3) rad/s; acc_mps2 (N, 3) m/s^2 (+g up at rest); mag_uT (N, 3) µT or None "
          "(6D); a row of mag_uT with a NaN is a 6D update. Sensor frame: board x forward, y left, z up. filter: "
          "one of filters() ('complementary', 'madgwick', 'mahony', 'ekf', 'vqf'); params: dict of the filter's "
          "parameters by key (units in the key, see filters()); sample_period_s: the filter's fixed period, by "
          "default the mean spacing of t_s.\n\nReturns a dict: q_wxyz (N, 4), scalar first, board -> ENU with y "
          "towards MAGNETIC north; gyro_bias_rad_s (N, 3), the filter's bias estimate (zero if it has none); "
          "flags (N,) uint32 (1 initialising, 2 at rest, 4 rejecting accel, 8 rejecting mag, 16 mag unavailable, "
          "32 invalid gyro); sample_period_s; filter.");
  mod.def("filters", &filters,
          "The orientation filters: a list of dicts name, summary, params (key, unit, default, min, max, doc).");
  mod.def("fit_accel_calibration", &fit_accel, py::arg("pose_means_mps2"), py::arg("gravity_mps2") = 9.80665,
          "Accelerometer calibration from static poses (9 parameters; src/calib/accel_calibration.hpp).\n\n"
          "pose_means_mps2 (P, 3), m/s^2, chip axes, P >= 10 distinct poses (e.g. detect_static_poses()['mean_mps2']); "
          "gravity_mps2: the magnitude every pose should read. Model raw = diag(scale)(I + K) f + bias, K symmetric "
          "cross-axis (K_xy, K_xz, K_yz). Returns bias_mps2, scale (1.035 = +3.5 %), misalignment_rad, their "
          "standard uncertainties (*_sigma*), correction (M = A^-1: calibrated = M (raw - bias)), residuals.");
  mod.def("fit_accel_reference", &fit_accel_reference, py::arg("pose_means_mps2"), py::arg("reference_mps2"),
          "Accelerometer calibration with known attitudes (12 parameters, the mounting rotation included).\n\n"
          "pose_means_mps2 (P, 3) m/s^2, chip axes; reference_mps2 (P, 3) m/s^2: the specific force each pose's "
          "known attitude gives, board frame (g R^T z). P >= 6. Model raw = A f_board + bias. Returns "
          "sensitivity A (3, 3), bias_mps2, scale, misalignment_rad, mounting_rotation_rad, uncertainties, residuals.");
  mod.def("detect_static_poses", &detect_poses, py::arg("t_s"), py::arg("acc_mps2"),
          "Find the static poses in an accelerometer series (t_s (N,) s, acc_mps2 (N, 3) m/s^2) by the spread "
          "of a 0.5 s window (below 0.2 m/s^2 on every axis). Returns mean_mps2 (P, 3), stddev_mps2, t_start_s, "
          "t_end_s, count, distinct_poses. Needs at least 10 distinct poses.");
  mod.def("fit_magnetometer", &fit_mag, py::arg("mag_uT"), py::arg("expected_field_uT") = py::none(),
          py::arg("expected_horizontal_uT") = py::none(),
          "Hard- and soft-iron calibration: ellipsoid fit, or a 2-D fit of a planar turn "
          "(src/calib/mag_calibration.hpp).\n\nmag_uT (N, 3) µT, chip axes, N >= 50, covering the sphere (or a "
          "full level turn); expected_field_uT / expected_horizontal_uT: |B| and H at the site (WMM), µT. "
          "Returns method, hard_iron_uT, soft_iron (3, 3) with calibrated = soft_iron (raw - hard_iron), their "
          "uncertainties, radius_uT, residual_rms_uT, coverage, heading_error_deg, uncorrected_axis (2-D only).");
  mod.def("allan_deviation", &allan, py::arg("x"), py::arg("rate_hz"), py::arg("points_per_decade") = 10,
          py::arg("confidence") = 0.683,
          "Overlapping Allan deviation of a rate series x (N,) (any unit U, e.g. rad/s) sampled at rate_hz (Hz).\n\n"
          "Returns tau_s, adev (U), adev_low / adev_high (the confidence interval from the equivalent degrees of "
          "freedom, NIST SP 1065), edf, m, terms, noise (identified power law per tau).");
  mod.def("noise_terms", &noise_terms, py::arg("x"), py::arg("rate_hz"), py::arg("min_tau_s") = 0.0,
          py::arg("points_per_decade") = 10,
          "IEEE 952 noise terms fitted to the Allan deviation of x (N,) in U at rate_hz (Hz).\n\n"
          "Returns dicts (value, uncertainty, resolved, upper_bound) for quantization Q (U s), white N (U/sqrt(Hz): "
          "ARW of a gyro in rad/s/sqrt(Hz), VRW of an accelerometer), bias_instability B (U), rate_random_walk K "
          "(U/sqrt(s)), rate_ramp R (U/s); bias_instability_from_minimum (U), tau_at_minimum_s, reduced_chi2, "
          "white_per_sample (U, N/sqrt(tau0)). min_tau_s: points below it left out of the fit.");
  mod.def("emulate", &emulate, py::arg("duration_s"), py::arg("rate_hz") = 100.0, py::arg("motion") = py::none(),
          py::arg("seed") = 1, py::arg("calibrated") = true, py::arg("accel_bias_mps2") = py::none(),
          py::arg("accel_scale_error") = py::none(), py::arg("accel_misalignment_rad") = py::none(),
          py::arg("gyro_bias_rad_s") = py::none(), py::arg("hard_iron_uT") = py::none(),
          py::arg("soft_iron") = py::none(), py::arg("gyro_drift") = true,
          "Synthetic samples with ground truth from the emulator's physics (src/sim: WGS84 gravity and the "
          "WMM2025 field at its site, seeded noise), sampled at rate_hz without the register layer.\n\n"
          "motion: None (level, x north), (roll_deg, pitch_deg, heading_deg) held still, or keyframes "
          "[(t_s, roll_deg, pitch_deg, heading_deg), ...] (constant-rate turns between them; heading clockwise "
          "from true north). calibrated=True removes the emulator's calibration errors (bias, scale, "
          "misalignment, iron, temperature): white noise and the gyro's drift remain (gyro_drift=False removes "
          "that too); the keyword errors are then injected: accel_bias_mps2, accel_scale_error (fraction), "
          "accel_misalignment_rad (K_xy, K_xz, K_yz), gyro_bias_rad_s, hard_iron_uT, soft_iron (3, 3).\n\n"
          "Returns t_s, acc_mps2, gyr_rad_s, mag_uT ((N, 3), board axes), truth_q_wxyz (board -> ENU, true north), "
          "truth_magnetic_q_wxyz (the same with y towards magnetic north: what fuse() estimates), "
          "truth_rate_rad_s, field_enu_uT, declination_deg, gravity_mps2 and errors (the error models in force).");
}
