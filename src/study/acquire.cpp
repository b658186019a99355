#include "study/acquire.hpp"

#include <array>
#include <filesystem>
#include <optional>

#include <fmt/format.h>

#include "devices/probe/probe.hpp"
#include "devices/stick/sensor_stick.hpp"
#include "record/reader.hpp"
#include "record/time_order.hpp"
#include "record/writer.hpp"
#include "replay/chip_description.hpp"
#include "replay/replay.hpp"
#include "runtime/acquisition.hpp"

namespace imulab::study {
namespace {

using nlohmann::json;

devices::hmc5883l::OutputRate mag_rate(double hz) {
  using R = devices::hmc5883l::OutputRate;
  for (R r : {R::k0_75Hz, R::k1_5Hz, R::k3Hz, R::k7_5Hz, R::k15Hz, R::k30Hz, R::k75Hz})
    if (std::abs(devices::hmc5883l::output_rate_hz(r) - hz) < 1e-9) return r;
  return R::k3Hz;
}

json spec_json(const AcquireSpec& s) {
  return {{"thesis_loop", s.thesis_loop}, {"gyro_rate_divider", s.gyro_rate_divider}, {"mag_rate_hz", s.mag_rate_hz}};
}

}  // namespace

Status acquire_emulated(const std::string& path, const std::string& experiment, const Plan& plan,
                        const sim::StickConfig& config, const AcquireSpec& spec, const ProgressFn& progress,
                        const std::string& identity) {
  VirtualClock clock;
  sim::EmulatedStick emu(config, clock);
  emu.physics().set_motion(plan.motion());
  const devices::ProbeReport probe = devices::probe_sensor_stick(emu.bus());
  devices::StickConfig drivers;
  drivers.gyro.sample_rate_divider = spec.gyro_rate_divider;
  drivers.hmc5883l.rate = mag_rate(spec.mag_rate_hz);
  std::vector<std::string> notes;
  IMULAB_TRY_ASSIGN(auto stick, devices::SensorStick::open(emu.bus(), clock, probe, drivers, notes));

  const runtime::AcquisitionConfig ac = spec.thesis_loop ? runtime::AcquisitionConfig::thesis() : runtime::AcquisitionConfig{};
  record::Header h = record::header_for_now();
  h.software_version = "imulab 0.1.0";
  h.emulated = true;
  h.emulator_seed = config.seed;
  h.scenario_toml = sim::to_toml(config);
  h.extra.emplace_back(replay::kScheduleKey, replay::schedule_name(ac.schedule));
  h.extra.emplace_back(kExperimentKey, experiment);
  h.extra.emplace_back(kPlanKey, to_json(plan).dump());
  h.extra.emplace_back(kSpecKey, spec_json(spec).dump());
  if (!identity.empty()) h.extra.emplace_back("study_identity", identity);
  h.chips = replay::describe_chips(emu.bus(), probe, *stick);

  std::error_code ec;
  std::filesystem::remove(path, ec);  // a cut file of an interrupted run is redone from the start
  record::WriterOptions wo;
  // Larger blocks than the recorder's: virtual time outruns the disk, and
  // each complete block is still made durable (fdatasync) as it is written.
  wo.max_samples_per_block = 4096;
  wo.max_block_span = Nanos(20'000'000'000);
  IMULAB_TRY_ASSIGN(auto writer, record::RecordingWriter::create(path, h, wo));

  runtime::SampleRing ring(1 << 12);
  runtime::Acquisition acq({stick->accel(), stick->gyro(), stick->hmc5883l(), stick->qmc5883l()}, clock, ring, ac);
  IMULAB_TRY(acq.initialise());
  const auto drain = [&]() -> Status {
    devices::SensorSample s;
    while (ring.try_pop(s))
      if (s.sample.t >= plan.record_from) IMULAB_TRY(writer->append(s));
    return {};
  };
  const Nanos start = clock.now();
  const Nanos end = std::max(plan.duration, start);
  const int64_t cycles = (end - start) / ac.base_period + 1;
  const int64_t report_every = std::max<int64_t>(1, cycles / 200);
  for (int64_t k = 1; k <= cycles; ++k) {
    clock.sleep_until(start + ac.base_period * k);
    acq.cycle();
    IMULAB_TRY(drain());
    if (progress && k % report_every == 0) progress(static_cast<double>(k) / static_cast<double>(cycles));
  }
  acq.finalise();
  IMULAB_TRY(drain());
  for (auto sensor : devices::kAllSensors) {
    const auto& c = acq.counters()[sensor];
    if (acq.present(sensor) && c.dropped > 0)
      return make_error(ErrorKind::Io, fmt::format("{}: {} samples dropped by a full ring", devices::sensor_name(sensor),
                                                   c.dropped))
          .with_device(path);
  }
  IMULAB_TRY(writer->close());
  if (progress) progress(1.0);
  return {};
}

StudySample StudySample::from(const record::SampleRecord& r) {
  StudySample s;
  s.t = r.sample.t;
  s.value = r.sample.value;
  s.temperature_c = r.temperature_c.value_or(std::nan(""));
  s.flags = r.sample.flags;
  s.sensor = r.sensor;
  return s;
}

record::SampleRecord StudySample::record() const {
  record::SampleRecord r;
  r.sensor = sensor;
  r.sample.t = t;
  r.sample.value = value;
  r.sample.flags = flags;
  if (!std::isnan(temperature_c)) r.temperature_c = temperature_c;
  return r;
}

namespace {

using record::SensorId;

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  size_t from = 0;
  while (from < text.size()) {
    const size_t nl = text.find('\n', from);
    const std::string line = text.substr(from, nl == std::string::npos ? std::string::npos : nl - from);
    if (!line.empty()) lines.push_back(line);
    if (nl == std::string::npos) break;
    from = nl + 1;
  }
  return lines;
}

// The header's study fields into `out` (experiment, plan, acquisition, emulator).
Status read_study_header(Loaded& out) {
  const std::string& path = out.path;
  const auto extra = [&](const char* key) -> const std::string* {
    for (const auto& [k, v] : out.header.extra)
      if (k == key) return &v;
    return nullptr;
  };
  const std::string* name = extra(kExperimentKey);
  const std::string* plan = extra(kPlanKey);
  if (name == nullptr || plan == nullptr)
    return make_error(ErrorKind::InvalidArgument, "not a study recording (no study_plan in its header)").with_device(path);
  out.experiment = *name;
  try {
    IMULAB_TRY_ASSIGN(out.plan, plan_from_json(json::parse(*plan)));
    if (const std::string* spec = extra(kSpecKey)) {
      const json j = json::parse(*spec);
      out.spec.thesis_loop = j.at("thesis_loop").get<bool>();
      out.spec.gyro_rate_divider = j.at("gyro_rate_divider").get<uint8_t>();
      out.spec.mag_rate_hz = j.at("mag_rate_hz").get<double>();
    }
  } catch (const json::exception& e) {
    return make_error(ErrorKind::InvalidArgument, std::string("study plan: ") + e.what()).with_device(path);
  }
  out.emulated = out.header.emulated;
  if (out.emulated && !out.header.scenario_toml.empty()) {
    IMULAB_TRY_ASSIGN(out.config, sim::parse_stick_config(out.header.scenario_toml, path + " (emulator scenario)"));
  }
  return {};
}

}  // namespace

Result<Loaded> load_recording(const std::string& path) {
  Loaded out;
  out.path = path;
  // A record takes at least 46 bytes in the file (FORMAT.md "Sample record"):
  // reserving file size / 46 samples bounds the count from above, so the
  // vector never grows by copying (which would hold the old and the new
  // array at once); the pages beyond the samples read are never touched.
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (!ec) out.samples.reserve(static_cast<size_t>(size / 46 + 1));
  // Checked as the samples stream by (the sink cannot return: the first
  // problem is kept and the rest of the file is only skipped through).
  std::array<record::TimeOrderCheck, 3> order{record::TimeOrderCheck(SensorId::Accel),
                                              record::TimeOrderCheck(SensorId::Mag),
                                              record::TimeOrderCheck(SensorId::Gyro)};
  std::array<size_t, 3> count{}, overflowed{};
  std::array<Vec3, 3> lo, hi;
  std::optional<Error> bad;
  IMULAB_TRY_ASSIGN(auto reader, record::RecordingReader::scan(path, [&](const record::SampleRecord& s) {
                      if (bad) return;
                      const size_t k = record::sensor_index(s.sensor);
                      if (auto st = order[k].next(s.sample.t); !st) {
                        bad = st.error();
                        return;
                      }
                      const size_t index = count[k]++;
                      bool finite = true;
                      for (int a = 0; a < 3; ++a) {
                        if (std::isfinite(s.sample.value[a])) continue;
                        finite = false;
                        // The HMC5883L's −4096 (DS p. 15): the driver's NaN, flagged; anything else is a broken file.
                        if ((s.sample.flags & devices::kOverflow) == 0 || !std::isnan(s.sample.value[a])) {
                          bad = make_error(ErrorKind::InvalidArgument,
                                           fmt::format("{} sample {} (t = {:.6f} s): axis {} is {} without the "
                                                       "chip's overflow flag",
                                                       record::sensor_name(s.sensor), index, to_seconds(s.sample.t),
                                                       "xyz"[a], s.sample.value[a]));
                          return;
                        }
                      }
                      if (!finite) {
                        ++overflowed[k];  // an overflowed reading: no value to analyse
                        return;
                      }
                      if (count[k] - overflowed[k] == 1) lo[k] = hi[k] = s.sample.value;
                      lo[k] = lo[k].cwiseMin(s.sample.value);
                      hi[k] = hi[k].cwiseMax(s.sample.value);
                      out.samples.push_back(StudySample::from(s));
                    }));
  if (bad) return Error(std::move(*bad)).with_device(path);
  out.header = reader.header();
  out.complete = reader.recovery().complete();
  IMULAB_TRY(read_study_header(out));
  for (SensorId sensor : record::kAllSensors) {
    const size_t k = record::sensor_index(sensor);
    const size_t n = count[k] - overflowed[k];
    for (int a = 0; a < 3 && n > 1; ++a)
      if (lo[k][a] == hi[k][a])
        return make_error(ErrorKind::InvalidArgument,
                          fmt::format("{} axis {} is constant (every one of its {} samples {:.6g} {}): a stuck chip or "
                                      "an edited file, no experiment holds a sensor that still",
                                      record::sensor_name(sensor), "xyz"[a], n, lo[k][a], record::sensor_unit(sensor)))
            .with_device(path);
    if (overflowed[k] > 0)
      out.warnings.push_back(fmt::format("{}: {} overflowed {} sample(s) (a NaN axis, flagged by the driver) left out",
                                         path, overflowed[k], record::sensor_name(sensor)));
  }
  if (!out.complete)
    for (const auto& line : split_lines(reader.recovery().to_string())) out.warnings.push_back(line);
  return out;
}

bool recording_complete(const std::string& path, const std::string& experiment) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return false;
  // Only the header and the blocks' checks are needed: the samples are not kept.
  auto reader = record::RecordingReader::scan(path, [](const record::SampleRecord&) {});
  if (!reader || !reader->recovery().complete()) return false;
  Loaded l;
  l.path = path;
  l.header = reader->header();
  return read_study_header(l).ok() && l.experiment == experiment;
}

}  // namespace imulab::study
