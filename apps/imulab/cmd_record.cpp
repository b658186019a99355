// imulab record / export: acquisition into a crash-safe recording
// (src/record/FORMAT.md), and its export to CSV (one file per sensor) and
// HDF5. The periodic loop only reads chips and pushes into a ring; a writer
// thread does the file I/O (issue 3).
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <thread>

#include <fmt/format.h>

#include "commands.hpp"
#include "iio/iio.hpp"
#include "mqtt/stream.hpp"
#include "processing/output.hpp"
#include "processing/processor.hpp"
#include "record/export.hpp"
#include "record/reader.hpp"
#include "record/rotating_writer.hpp"
#include "record/writer.hpp"
#include "replay/chip_description.hpp"
#include "replay/replay.hpp"
#include "runtime/acquisition.hpp"
#include "runtime/periodic_executor.hpp"
#include "runtime/ring_writer.hpp"
#include "runtime/stop_signal.hpp"
#include "session.hpp"

namespace imulab::app {
namespace {

// How the acquisition loop runs (record and run share it).
struct LoopOptions {
  double duration_s = 10.0;
  bool thesis_loop = false;
  std::optional<double> period_s;  // --period; default: the schedule's (2.5 ms multi-rate, 0.1 s thesis)
  std::optional<int> fifo_priority;
  bool lock_memory = false;
  std::vector<int> cpus;
  // --bus iio: the buffered scans instead of one-shot sysfs reads, and the trigger to set.
  bool iio_buffered = false;
  std::string iio_trigger;
};

struct RecordOptions {
  BusOptions bus;
  DriverOptions drivers;
  LoopOptions loop;
  ProcessingOptions processing;
  std::string output;
  std::string angles_out;  // JSON lines of the processing, "" = none
  double display_period_s = 0.5;
  bool overwrite = false;
  std::string publish;    // mqtt://HOST[:PORT]/TOPIC, "" = none (src/mqtt/PAYLOAD.md)
  std::string subscribe;  // record a remote board instead of the local chips
  std::string messages_out;  // --subscribe: its orientation and health messages, JSON lines
  bool duration_given = false;
  // --rotate-size MB, --rotate-interval S, --keep-files N, --keep-size MB (0 = not given).
  double rotate_size_mb = 0.0;
  double rotate_interval_s = 0.0;
  uint64_t keep_files = 0;
  double keep_size_mb = 0.0;
};

constexpr double kBytesPerMb = 1e6;  // MB as SD cards and df -H count them

record::RotationOptions rotation_options(const RecordOptions& o) {
  record::RotationOptions r;
  r.max_part_bytes = static_cast<uint64_t>(std::llround(o.rotate_size_mb * kBytesPerMb));
  r.max_part_span = from_seconds(o.rotate_interval_s);
  r.keep_parts = o.keep_files;
  r.keep_bytes = static_cast<uint64_t>(std::llround(o.keep_size_mb * kBytesPerMb));
  return r;
}

struct RunOptions {
  BusOptions bus;
  DriverOptions drivers;
  LoopOptions loop;
  ProcessingOptions processing;
  double display_period_s = 0.5;
  bool angles = false;
  bool json = false;
  bool stats = false;
  std::string publish;  // mqtt://HOST[:PORT]/TOPIC, "" = none
};

runtime::AcquisitionConfig loop_config(const LoopOptions& o) {
  runtime::AcquisitionConfig c = o.thesis_loop ? runtime::AcquisitionConfig::thesis() : runtime::AcquisitionConfig{};
  if (o.period_s) c.base_period = from_seconds(*o.period_s);
  return c;
}

// The chips a loop command reads: through the i2c drivers (a /dev/i2c-N or
// the emulator), or through the kernel's own drivers (--bus iio).
struct LoopInput {
  std::unique_ptr<Session> session;  // i2c
  devices::ProbeReport probe;
  std::unique_ptr<devices::SensorStick> stick;
  std::optional<iio::IioStick> iio;  // --bus iio
  iio::Paths iio_paths;
  // The kernel stamps buffered scans on CLOCK_MONOTONIC (start_buffer asks
  // for it), this clock's epoch 0: the scans' times need no offset.
  MonotonicClock iio_clock;

  Clock& clock() { return session ? session->clock() : iio_clock; }
  // The emulator on virtual time: the loop and a publisher wait for room rather than drop.
  bool virtual_time() { return dynamic_cast<VirtualClock*>(&clock()) != nullptr; }
  const sim::StickConfig* emulated() { return session && session->stick() ? &session->stick()->config() : nullptr; }
};

// The part the kernel's driver name stands for (the names of iio::spec).
std::string iio_part(const std::string& driver_name) {
  if (driver_name == "adxl345") return "ADXL345";
  if (driver_name == "hmc5883l" || driver_name == "hmc5883") return "HMC5883L";
  if (driver_name == "hmc5843") return "HMC5843";
  if (driver_name == "hmc5983") return "HMC5983";
  if (driver_name == "itg3200") return "ITG-3200";
  return driver_name;
}

// One periodic task for either input: the i2c acquisition (each chip when
// it has a sample, runtime::Acquisition), or the IIO devices: every cycle
// the buffered scans that arrived, or a one-shot sysfs read of each chip
// when due at its sampling_frequency.
class LoopSource {
 public:
  LoopSource(LoopInput& in, const LoopOptions& o, runtime::SampleRing& ring, const char* command)
      : in_(in), o_(o), ring_(ring), command_(command) {
    if (!in.iio)
      acquisition_.emplace(runtime::AcquisitionDevices{in.stick->accel(), in.stick->gyro(), in.stick->hmc5883l(),
                                                       in.stick->qmc5883l()},
                           in.clock(), ring, loop_config(o));
  }
  Nanos period() const { return loop_config(o_).base_period; }

  Status initialise() {
    if (acquisition_) return acquisition_->initialise();
    const Nanos now = in_.clock().now();
    for (auto& s : in_.iio->sensors) {
      const size_t i = devices::sensor_index(s.sensor());
      if (o_.iio_buffered) {
        std::string note;
        const std::optional<std::string> trigger =
            o_.iio_trigger.empty() ? std::nullopt : std::optional<std::string>(o_.iio_trigger);
        IMULAB_TRY(s.start_buffer(256, trigger, &note));
        if (!note.empty()) std::fprintf(stderr, "imulab %s: %s\n", command_, note.c_str());
      } else {
        IMULAB_TRY_ASSIGN(const double hz, s.sampling_frequency_hz());
        if (!(hz > 0.0))
          return make_error(ErrorKind::Unsupported, "sampling_frequency must be > 0 Hz for one-shot reads")
              .with_device(in_.iio_paths.sysfs_root + "/" + s.dir() + "/sampling_frequency");
        every_[i] = from_seconds(1.0 / hz);
        next_due_[i] = now;
      }
      present_[i] = true;
    }
    scratch_.reserve(1024);
    return {};
  }

  void cycle() {
    if (acquisition_) {
      acquisition_->cycle();
      return;
    }
    for (auto& s : in_.iio->sensors) {
      const size_t i = devices::sensor_index(s.sensor());
      scratch_.clear();
      Status st;
      if (o_.iio_buffered) {
        st = s.read_buffered(in_.clock(), scratch_);
      } else {
        const Nanos now = in_.clock().now();
        if (now < next_due_[i]) continue;
        // The next read one period on, or now when the loop fell behind (missed reads are not made up).
        next_due_[i] = std::max(next_due_[i] + every_[i], now);
        auto one = s.read_oneshot(in_.clock());
        if (one) scratch_.push_back(*one);
        else st = std::move(one.error());
      }
      if (!st) ++errors_[i];
      for (const auto& x : scratch_) {
        if (ring_.try_push(x)) ++samples_[i];
        else ++dropped_[i];
      }
    }
  }

  void finalise() {
    if (acquisition_) {
      acquisition_->finalise();
      return;
    }
    if (o_.iio_buffered)
      for (auto& s : in_.iio->sensors) (void)s.stop_buffer();
  }

  // The i2c acquisition's own counters of a sensor (saturation, retries,
  // reconfigurations); nullptr for IIO input or a sensor that is not there.
  const runtime::SensorCounters* acquisition_counters(devices::SensorId sensor) const {
    return acquisition_ && acquisition_->present(sensor) ? &acquisition_->counters()[sensor] : nullptr;
  }

  // Samples pushed, dropped (ring full) and read errors of a sensor that is there.
  std::optional<mqtt::RunTotals::Sensor> counts(devices::SensorId sensor) const {
    if (acquisition_) {
      if (!acquisition_->present(sensor)) return std::nullopt;
      const auto& sc = acquisition_->counters()[sensor];
      return mqtt::RunTotals::Sensor{sc.samples, sc.dropped, sc.errors};
    }
    const size_t i = devices::sensor_index(sensor);
    if (!present_[i]) return std::nullopt;
    return mqtt::RunTotals::Sensor{samples_[i], dropped_[i], errors_[i]};
  }

 private:
  LoopInput& in_;
  const LoopOptions& o_;
  runtime::SampleRing& ring_;
  const char* command_;
  std::optional<runtime::Acquisition> acquisition_;
  std::vector<devices::SensorSample> scratch_;
  std::array<bool, 3> present_{};
  std::array<Nanos, 3> every_{}, next_due_{};
  std::array<uint64_t, 3> samples_{}, dropped_{}, errors_{};
};

// The acquisition loop: the periodic task reads the chips into a ring, a
// consumer thread hands each sample to `sink` (file or screen I/O happens
// there, never in the loop) and calls `flush` when the ring runs dry. Prints
// the loop's timing summary and per-sensor counts on stderr.
// With `stream`: its health messages get the loop's live counters, and its
// final one the run's totals.
Result<runtime::LoopSummary> run_loop(LoopInput& in, const LoopOptions& o, const char* command,
                                      std::function<void(const devices::SensorSample&)> sink,
                                      std::function<void()> flush, bool print_summary = true,
                                      mqtt::Stream* stream = nullptr) {
  runtime::SampleRing ring(1 << 14);  // a few seconds of every sensor
  runtime::RingWriter<devices::SensorSample> drain(ring, std::move(sink), std::move(flush));
  LoopSource source(in, o, ring, command);
  runtime::ExecutorConfig ec;
  ec.period = source.period();
  // --duration 0: until Ctrl-C or SIGTERM (systemctl stop), as a service records.
  if (o.duration_s > 0.0) ec.duration = from_seconds(o.duration_s);
  if (o.fifo_priority) ec.realtime.fifo_priority = *o.fifo_priority;
  ec.realtime.lock_memory = o.lock_memory;
  ec.realtime.cpus = o.cpus;
  // Said when applied: with --duration 0 (a service) the end summary may be days away.
  size_t told_warnings = 0;
  ec.on_realtime = [command, &o, &told_warnings](const runtime::RealtimeOutcome& r) {
    for (const auto& w : r.warnings) std::fprintf(stderr, "imulab %s: %s\n", command, w.c_str());
    told_warnings = r.warnings.size();
    if (r.fifo) std::fprintf(stderr, "imulab %s: the loop runs SCHED_FIFO at priority %d\n", command, *o.fifo_priority);
    if (r.memory_locked) std::fprintf(stderr, "imulab %s: memory locked (mlockall)\n", command);
  };
  runtime::LiveLoopCounts live;
  if (stream != nullptr) {
    ec.live = &live;
    stream->set_loop_counts([&live] {
      return mqtt::LoopCounts{live.cycles.load(std::memory_order_relaxed), live.overruns.load(std::memory_order_relaxed),
                              live.skipped_periods.load(std::memory_order_relaxed)};
    });
  }
  const bool virtual_time = in.virtual_time();
  runtime::FunctionTask task([&] { return source.initialise(); },
                             [&](const runtime::CycleInfo&) {
                               source.cycle();
                               // Virtual time outruns any disk or terminal: wait (in real time
                               // only) for the consumer instead of dropping samples.
                               while (virtual_time && ring.size() > ring.capacity() / 2)
                                 std::this_thread::sleep_for(std::chrono::microseconds(200));
                               return runtime::CycleAction::Continue;
                             },
                             [&] { source.finalise(); });
  auto signals = runtime::ScopedStopSignals::install();  // Ctrl-C ends the loop; finalise still runs
  if (!signals) return signals.error();
  drain.start();
  runtime::PeriodicExecutor executor(in.clock(), ec);
  auto summary = executor.run(task);
  drain.stop();
  if (stream != nullptr) stream->set_loop_counts({});  // `live` ends here
  if (!summary && o.period_s && !o.thesis_loop && summary.error().kind == ErrorKind::InvalidArgument)
    summary.error().message += " (--period " + fmt::format("{}", *o.period_s) +
                               ": --thesis-loop reads every chip once per period instead)";
  if (!summary) {
    if (stream != nullptr) stream->finish();
    return summary;
  }
  // The rest: what restoring the previous policy reported.
  for (size_t i = told_warnings; i < summary->realtime.warnings.size(); ++i)
    std::fprintf(stderr, "imulab %s: %s\n", command, summary->realtime.warnings[i].c_str());
  if (print_summary) std::fprintf(stderr, "%s", runtime::to_text(*summary).c_str());
  mqtt::RunTotals totals;
  totals.loop = {summary->cycles, summary->overruns, summary->skipped_periods};
  for (auto sensor : devices::kAllSensors) {
    const auto sc = source.counts(sensor);
    if (!sc) continue;
    std::string health;
    if (const runtime::SensorCounters* a = source.acquisition_counters(sensor))
      health = fmt::format(", {} saturated, {} retried, {} reconfigurations, {} stalls, {} stuck", a->saturated,
                           a->retries, a->reconfigurations, a->stalls, a->stuck);
    std::fprintf(stderr, "imulab %s: %s: %llu samples, %llu dropped, %llu errors%s\n", command,
                 devices::sensor_name(sensor), static_cast<unsigned long long>(sc->samples),
                 static_cast<unsigned long long>(sc->dropped), static_cast<unsigned long long>(sc->errors),
                 health.c_str());
    totals.sensors[devices::sensor_index(sensor)] = *sc;
  }
  if (stream != nullptr) stream->finish(totals);
  return summary;
}

// record --subscribe: a remote board's stream into FILE.
int run_record_subscribed(const std::string& url, const std::string& output, bool overwrite,
                          std::optional<double> max_wall_s, const std::string& messages_out) {
  auto signals = runtime::ScopedStopSignals::install();  // Ctrl-C ends it; the file is closed cleanly
  if (!signals) return report_failure("record", signals.error());
  auto summary = mqtt::record_subscribed(url, output, overwrite, max_wall_s, [] { return runtime::stop_requested(); },
                                         messages_out);
  if (!summary) return report_failure("record", summary.error());
  std::fprintf(stderr, "%s", mqtt::to_text(*summary, "imulab record").c_str());
  std::fprintf(stderr, "imulab record: wrote %s\n", output.c_str());
  if (!messages_out.empty()) std::fprintf(stderr, "imulab record: wrote %s\n", messages_out.c_str());
  return summary->complete() ? kExitOk : kExitCheckFailed;
}

// Opens the bus and the chips for a loop command (--bus iio: the kernel's
// IIO devices, found by driver name).
Result<std::unique_ptr<LoopInput>> open_input(const BusOptions& bus, const DriverOptions& driver_options,
                                              const LoopOptions& loop, const char* command) {
  auto in = std::make_unique<LoopInput>();
  if (bus.bus == "iio") {
    if (loop.thesis_loop)
      return make_error(ErrorKind::InvalidArgument,
                        "--thesis-loop polls the chips over I2C every 0.1 s; with --bus iio the kernel's drivers "
                        "deliver each chip at its sampling_frequency");
    in->iio_paths = {bus.iio_sysfs_root, bus.iio_dev_root};
    IMULAB_TRY_ASSIGN(in->iio, open_iio_stick(bus, command, loop.iio_buffered ? "buffered" : "one-shot sysfs reads"));
    return in;
  }
  if (loop.iio_buffered || !loop.iio_trigger.empty())
    return make_error(ErrorKind::InvalidArgument, "--iio-buffered and --iio-trigger are for --bus iio");
  IMULAB_TRY_ASSIGN(auto drivers, stick_driver_config(driver_options));
  IMULAB_TRY_ASSIGN(in->session, Session::open(bus));
  in->probe = devices::probe_sensor_stick(in->session->bus());
  std::vector<std::string> notes;
  auto stick = devices::SensorStick::open(in->session->bus(), in->session->clock(), in->probe, drivers, notes);
  for (const auto& n : notes) std::fprintf(stderr, "imulab %s: %s\n", command, n.c_str());
  IMULAB_TRY_ASSIGN(in->stick, std::move(stick));
  return in;
}

// What produced the data, and how it is to be processed: replay builds its
// Processor from this header as the live loop does (gyro_sample_period_s).
record::Header make_header(LoopInput& in, const LoopOptions& loop, const std::optional<LoadedCalibration>& calibration) {
  record::Header h = record::header_for_now();
  h.software_version = "imulab 0.1.0";
  if (calibration) {
    h.calibration_id = calibration->id;
    h.calibration_toml = calibration->toml;
  }
  const runtime::AcquisitionConfig ac = loop_config(loop);
  h.extra.emplace_back(replay::kScheduleKey, replay::schedule_name(ac.schedule));
  h.extra.emplace_back(replay::kPeriodKey, fmt::format("{}", to_seconds(ac.base_period)));
  if (in.iio) {
    // The kernel owns the chips: no register snapshot and no identification
    // registers (the driver checked them when it bound); the source says so.
    h.extra.emplace_back("source", "iio");
    h.extra.emplace_back("iio_mode", loop.iio_buffered ? "buffered" : "one-shot");
    for (auto& s : in.iio->sensors) {
      record::ChipInfo c;
      c.sensor = s.sensor();
      c.part = iio_part(s.name());
      c.bus = "iio:" + in.iio_paths.sysfs_root + "/" + s.dir();
      c.address = iio::i2c_address(in.iio_paths, s.dir()).value_or(0);
      const double lsb = 1.0 / s.scale_si();
      c.lsb_per_unit = {lsb, lsb, lsb};
      auto hz = s.sampling_frequency_hz();
      c.output_rate_hz = hz ? *hz : 0.0;
      h.chips.push_back(std::move(c));
    }
    return h;
  }
  Session& s = *in.session;
  h.emulated = s.emulated();
  if (s.stick() != nullptr) {
    h.emulator_seed = s.stick()->config().seed;
    h.scenario_toml = sim::to_toml(s.stick()->config());
  }
  if (!s.turn().empty()) h.extra.emplace_back("emulator_turn", s.turn());
  h.chips = replay::describe_chips(s.bus(), in.probe, *in.stick);
  return h;
}

Result<std::optional<LoadedCalibration>> calibration_option(const ProcessingOptions& o) {
  if (o.calibration_path.empty()) return std::optional<LoadedCalibration>();
  IMULAB_TRY_ASSIGN(auto loaded, load_calibration_option(o.calibration_path));
  return std::optional<LoadedCalibration>(std::move(loaded));
}

// The processing of the live samples, as replay will redo it from the header.
Result<processing::Processor> live_processor(const ProcessingOptions& o, LoopInput& in, const record::Header& header,
                                             const std::optional<LoadedCalibration>& calibration,
                                             const char* command) {
  IMULAB_TRY_ASSIGN(const double gyro_period_s, gyro_sample_period_s(header));
  const double declination = resolve_declination(o, in.emulated(), command);
  return make_processor(o, gyro_period_s, declination, calibration ? calibration->file : calib::CalibrationFile{});
}

// Creates FILE for writing, refusing to replace it unless asked.
Result<std::FILE*> create_text_file(const std::string& path, bool overwrite) {
  std::FILE* f = std::fopen(path.c_str(), overwrite ? "w" : "wx");
  if (f != nullptr) return f;
  Error e = make_error(ErrorKind::Io, errno == EEXIST ? "exists (--overwrite replaces it)" : "cannot create the file",
                       errno == EEXIST ? 0 : errno);
  e.device = path;
  return e;
}

int run_record(const RecordOptions& o) {
  auto calibration = calibration_option(o.processing);
  if (!calibration) return report_failure("record", calibration.error());
  auto opened = open_input(o.bus, o.drivers, o.loop, "record");
  if (!opened) return report_failure("record", opened.error());
  LoopInput& in = **opened;
  const record::Header header = make_header(in, o.loop, *calibration);

  // --angles-out: the processing of every sample as it is recorded, at full precision.
  std::optional<processing::Processor> processor;
  if (!o.angles_out.empty() || (!o.publish.empty() && !o.processing.fusion_filter.empty())) {
    auto p = live_processor(o.processing, in, header, *calibration, "record");
    if (!p) return report_failure("record", p.error());
    processor = std::move(*p);
  }
  // --publish with --fusion: the stream runs its own copy (same options, so
  // the same orientation as --angles-out and replay).
  std::optional<processing::Processor> stream_fusion;
  if (processor && !o.processing.fusion_filter.empty()) stream_fusion = *processor;
  if (o.angles_out.empty()) processor.reset();

  if (processor && !o.overwrite && std::filesystem::exists(o.angles_out))  // before FILE is created
    return report_failure("record", create_text_file(o.angles_out, false).error());
  record::WriterOptions wo;
  wo.overwrite = o.overwrite;
  // Either one file, or parts that rotate (each a whole recording, FORMAT.md §10).
  const record::RotationOptions rotation = rotation_options(o);
  std::unique_ptr<record::RecordingWriter> single;
  std::unique_ptr<record::RotatingWriter> rotating;
  if (rotation.rotates()) {
    // Called on the writer thread, between blocks: a line per part and per deletion.
    auto events = [](const record::RotatingWriter::Event& e) {
      switch (e.kind) {
        case record::RotatingWriter::Event::Kind::Started:
          std::fprintf(stderr, "imulab record: writing %s\n", e.path.c_str());
          break;
        case record::RotatingWriter::Event::Kind::Deleted:
          std::fprintf(stderr, "imulab record: deleted %s (--keep-files/--keep-size)\n", e.path.c_str());
          break;
        case record::RotatingWriter::Event::Kind::DeleteFailed:
          std::fprintf(stderr, "imulab record: retention: %s\n", e.detail.c_str());
          break;
      }
    };
    auto w = record::RotatingWriter::create(o.output, header, rotation, wo, events);
    if (!w) return report_failure("record", w.error());
    rotating = std::move(*w);
  } else {
    auto w = record::RecordingWriter::create(o.output, header, wo);
    if (!w) return report_failure("record", w.error());
    single = std::move(*w);
  }
  const auto append = [&](const devices::SensorSample& r) { return rotating ? rotating->append(r) : single->append(r); };
  const auto flush = [&] { return rotating ? rotating->flush() : single->flush(); };
  std::FILE* angles_file = nullptr;
  std::unique_ptr<ProcessedLines> lines;
  if (processor) {
    auto f = create_text_file(o.angles_out, o.overwrite);
    if (!f) return report_failure("record", f.error());
    angles_file = *f;
    lines = std::make_unique<ProcessedLines>(std::move(*processor), processing::LineFormat::Json,
                                             from_seconds(o.display_period_s), angles_file, "record");
  }

  std::unique_ptr<mqtt::Stream> stream;
  if (!o.publish.empty()) {
    auto started = mqtt::Stream::start(o.publish, header, in.virtual_time(), "record", std::move(stream_fusion));
    if (!started) return report_failure("record", started.error());
    stream = std::move(*started);
  }
  std::optional<Error> write_error;
  auto summary = run_loop(
      in, o.loop, "record",
      [&](const devices::SensorSample& r) {
        if (stream) stream->feed(r);
        if (write_error) return;
        if (auto a = append(r); !a) write_error = a.error();
        if (lines) lines->feed(r);
      },
      [&] {
        if (!write_error)
          if (auto f = flush(); !f) write_error = f.error();
        if (angles_file != nullptr) std::fflush(angles_file);
      },
      true, stream.get());
  const Status closed = write_error ? Status(*write_error) : rotating ? rotating->close() : single->close();
  if (angles_file != nullptr && (std::ferror(angles_file) != 0 || std::fclose(angles_file) != 0)) {
    Error e = make_error(ErrorKind::Io, "cannot write the processing output", errno);
    e.device = o.angles_out;
    return report_failure("record", e);
  }
  if (!summary) return report_failure("record", summary.error());
  if (!closed) return report_failure("record", closed.error());
  if (rotating)
    std::fprintf(stderr, "imulab record: wrote %zu part(s) of %s: %s .. %s\n", rotating->parts().size(),
                 o.output.c_str(), rotating->parts().front().c_str(), rotating->parts().back().c_str());
  else
    std::fprintf(stderr, "imulab record: wrote %s\n", o.output.c_str());
  if (!o.angles_out.empty()) std::fprintf(stderr, "imulab record: wrote %s\n", o.angles_out.c_str());
  return kExitOk;
}

// Live values or angles at a readable rate from the same loop as record,
// through the same processing as replay.
int run_run(const RunOptions& o) {
  auto calibration = calibration_option(o.processing);
  if (!calibration) return report_failure("run", calibration.error());
  auto opened = open_input(o.bus, o.drivers, o.loop, "run");
  if (!opened) return report_failure("run", opened.error());
  LoopInput& in = **opened;
  const record::Header header = make_header(in, o.loop, *calibration);
  auto processor = live_processor(o.processing, in, header, *calibration, "run");
  if (!processor) return report_failure("run", processor.error());
  const auto format = o.json     ? processing::LineFormat::Json
                      : o.angles ? processing::LineFormat::Angles
                                 : processing::LineFormat::Values;
  // Consumer thread only: every sample is processed, a line every display period of sample time.
  std::optional<processing::Processor> stream_fusion;
  if (!o.processing.fusion_filter.empty()) stream_fusion = *processor;  // --publish's orientation, same options
  ProcessedLines lines(std::move(*processor), format, from_seconds(o.display_period_s), stdout, "run");
  std::unique_ptr<mqtt::Stream> stream;
  if (!o.publish.empty()) {
    auto started = mqtt::Stream::start(o.publish, header, in.virtual_time(), "run", std::move(stream_fusion));
    if (!started) return report_failure("run", started.error());
    stream = std::move(*started);
  }
  auto summary = run_loop(
      in, o.loop, "run",
      [&](const devices::SensorSample& r) {
        if (stream) stream->feed(r);
        lines.feed(r);
      },
      [] { std::fflush(stdout); }, o.stats, stream.get());
  if (!summary) return report_failure("run", summary.error());
  return kExitOk;
}

int run_export(const std::string& input, const std::string& csv_dir, const std::string& hdf5_path) {
  auto reader = record::RecordingReader::open(input);
  if (!reader) return report_failure("export", reader.error());
  const auto& rec = reader->recovery();
  if (!rec.complete()) std::fprintf(stderr, "imulab export: %s", rec.to_string().c_str());
  const std::vector<record::SampleRecord> samples = reader->samples();
  if (!csv_dir.empty()) {
    auto files = record::export_csv(reader->header(), samples, csv_dir);
    if (!files) return report_failure("export", files.error());
    for (const auto& f : *files) std::fprintf(stderr, "imulab export: wrote %s\n", f.c_str());
  }
  if (!hdf5_path.empty()) {
    if (auto h = record::export_hdf5(reader->header(), samples, hdf5_path); !h) return report_failure("export", h.error());
    std::fprintf(stderr, "imulab export: wrote %s\n", hdf5_path.c_str());
  }
  std::fprintf(stderr, "imulab export: %zu samples%s\n", samples.size(),
               rec.complete() ? "" : " (the recording was cut or damaged: every complete block kept)");
  return rec.complete() ? kExitOk : kExitCheckFailed;
}

void add_loop_options(CLI::App& cmd, LoopOptions& o, BusOptions& bus) {
  cmd.add_option("--duration", o.duration_s, "Seconds to run (0: until Ctrl-C or SIGTERM)")
      ->check(CLI::Range(0.0, 1e7) & CLI::Validator(
                                         [](std::string& text) -> std::string {
                                           double v = 0.0;
                                           if (CLI::detail::lexical_cast(text, v) && v > 0.0 && v < 0.01)
                                             return "at least 0.01 s, or 0 for until stopped";
                                           return {};
                                         },
                                         "", "0 or >= 0.01"))
      ->capture_default_str();
  cmd.add_flag("--thesis-loop", o.thesis_loop, "The thesis's loop: every chip read once each period (0.1 s unless --period)");
  cmd.add_option("--period", o.period_s,
                 "Loop period in seconds (default 0.0025: each chip read when its sample is due, at most half its "
                 "output period; with --thesis-loop 0.1, as the thesis)")
      ->check(CLI::Range(0.0005, 10.0))
      ->type_name("S");
  cmd.add_flag("--realtime", bus.realtime, "Emulator paced by the wall clock (default: virtual time)");
  cmd.add_option("--fifo-priority", o.fifo_priority, "SCHED_FIFO priority 1..99 for the loop (warns if refused)")
      ->check(CLI::Range(1, 99))
      ->group("Real time");
  cmd.add_flag("--mlock", o.lock_memory, "mlockall() the process (warns if refused)")->group("Real time");
  cmd.add_option("--cpu", o.cpus, "Pin the loop to these CPUs")->group("Real time");
  cmd.add_flag("--iio-buffered", o.iio_buffered,
               "--bus iio: read the buffered scans of /dev/iio:deviceN (kernel time stamps) instead of one-shot "
               "sysfs _raw reads at each chip's sampling_frequency")
      ->group("Linux hardware");
  cmd.add_option("--iio-trigger", o.iio_trigger,
                 "--iio-buffered: the IIO trigger to write to each device's trigger/current_trigger (default: "
                 "the one set, else the device's own NAME-devN when there is one; said on stderr)")
      ->type_name("NAME")
      ->group("Linux hardware");
}

}  // namespace

void add_record_commands(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("record", "Record every sample of the three chips to a crash-safe file");
  cmd->footer(
      "Acquires each chip at its own output rate (ADXL345 100 Hz through its FIFO, ITG-3200 125 Hz,\n"
      "HMC5883L 3 Hz; --thesis-loop: one read of each every 0.1 s), time-stamped at acquisition, into\n"
      "FILE: a header (chip IDs, register snapshot, scales, emulator seed and scenario, the schedule,\n"
      "--calibration FILE's text and id, host, start time) and checksummed blocks synced to disk as they\n"
      "fill (src/record/FORMAT.md). The samples are stored as measured: the calibration is not applied\n"
      "to them, imulab replay applies it from the header. Ctrl-C stops cleanly; a killed recorder leaves\n"
      "every synced block readable. Prints the loop's timing at the end.\n"
      "--angles-out OUT.jsonl also runs every sample through the processing (the --method and\n"
      "calibration options, as imulab run) and writes a JSON line every --display seconds of sample\n"
      "time, numbers printed round-trip exact: `imulab replay FILE --json` with the same options prints\n"
      "the same lines, byte for byte.\n"
      "For days of recording (a Raspberry Pi from boot: packaging/systemd/README.md), --duration 0 records\n"
      "until Ctrl-C or SIGTERM, and --rotate-size MB and/or --rotate-interval S split it into parts: -o\n"
      "DIR/STEM.EXT gives DIR/STEM.NNNNNN.YYYYMMDDTHHMMSSZ.EXT, numbered past any already there (names sort\n"
      "in the order written, even if the wall clock jumps), each a complete recording with the same header\n"
      "and its own end block; the parts' samples in name order are the unrotated recording's, none lost or\n"
      "repeated. --keep-files N and --keep-size MB then delete the oldest parts (MB = 10^6 bytes).");
  auto o = std::make_shared<RecordOptions>();
  add_bus_options(*cmd, o->bus);
  add_driver_options(*cmd, o->drivers);
  cmd->add_option("-o,--output", o->output, "Recording file to create")->required()->type_name("FILE");
  add_loop_options(*cmd, o->loop, o->bus);
  cmd->add_flag("--overwrite", o->overwrite, "Replace FILE (and OUT.jsonl) if it exists");
  const char* rotation_group = "Rotation (FILE names the parts)";
  cmd->add_option("--rotate-size", o->rotate_size_mb,
                      "Start a new part when this one reaches MB (10^6 bytes; at the next block, <= 16 KB over)")
          ->check(CLI::Range(0.1, 1e6))
          ->type_name("MB")
          ->group(rotation_group);
  cmd->add_option("--rotate-interval", o->rotate_interval_s,
                      "Start a new part every S seconds of sample time (at the first sample past each multiple "
                      "of S after the first)")
          ->check(CLI::Range(1.0, 1e7))
          ->type_name("S")
          ->group(rotation_group);
  cmd->add_option("--keep-files", o->keep_files,
                  "Keep at most N parts of FILE in its folder (earlier runs' included): delete the oldest")
      ->check(CLI::Range(uint64_t{1}, uint64_t{1'000'000}))
      ->type_name("N")
      ->group(rotation_group);
  cmd->add_option("--keep-size", o->keep_size_mb,
                  "Keep FILE's parts within MB in total, the current one counted at its full --rotate-size: "
                  "delete the oldest")
      ->check(CLI::Range(0.1, 1e9))
      ->type_name("MB")
      ->group(rotation_group);
  add_processing_options(*cmd, o->processing);
  cmd->add_option("--angles-out", o->angles_out, "Also write the processing's output to this file, one JSON line each")
      ->type_name("OUT.jsonl")
      ->group("Processing");
  add_display_option(*cmd, o->display_period_s, "Seconds of sample time between --angles-out lines");
  cmd->add_option("--publish", o->publish, "Also stream the samples, health and (with --fusion) orientation to an MQTT broker (src/mqtt/PAYLOAD.md)")
      ->type_name("mqtt://HOST[:PORT]/TOPIC[?format=binary]")
      ->group("MQTT");
  cmd->add_option("--subscribe", o->subscribe,
                  "Record a remote board from its MQTT stream instead of the local chips (until its status goes "
                  "offline, Ctrl-C, or --duration seconds of wall time)")
      ->type_name("mqtt://HOST[:PORT]/TOPIC")
      ->group("MQTT");
  cmd->add_option("--messages-out", o->messages_out,
                  "With --subscribe: also write the stream's orientation and health messages here, one JSON object a "
                  "line (the recording holds the samples; replay --fusion recomputes the orientation)")
      ->type_name("OUT.jsonl")
      ->needs("--subscribe")
      ->group("MQTT");
  cmd->callback([o, cmd, &exit_code] {
    const bool rotates = o->rotate_size_mb > 0.0 || o->rotate_interval_s > 0.0;
    const auto usage = [&exit_code](const std::string& why) {
      std::fprintf(stderr, "imulab record: %s\n", why.c_str());
      exit_code = kExitUsage;
    };
    if (rotates && !o->subscribe.empty()) return usage("--rotate-size/--rotate-interval record the local chips, not --subscribe");
    if (!o->subscribe.empty()) {
      o->duration_given = cmd->get_option("--duration")->count() > 0;
      exit_code = run_record_subscribed(o->subscribe, o->output, o->overwrite,
                                        o->duration_given ? std::optional<double>(o->loop.duration_s) : std::nullopt,
                                        o->messages_out);
      return;
    }
    if (!rotates && (o->keep_files > 0 || o->keep_size_mb > 0.0))
      return usage("--keep-files/--keep-size delete old parts: give --rotate-size MB or --rotate-interval S too");
    if (rotates && o->overwrite)
      return usage("--overwrite with --rotate-size/--rotate-interval: parts are numbered past the existing ones and never replace a file");
    if (o->keep_size_mb > 0.0 && o->rotate_size_mb > 0.0 && o->keep_size_mb < 2.0 * o->rotate_size_mb) {
      char why[200];
      std::snprintf(why, sizeof why,
                    "--keep-size %g MB must be at least twice --rotate-size (%g MB): the current part plus one finished",
                    o->keep_size_mb, o->rotate_size_mb);
      return usage(why);
    }
    exit_code = run_record(*o);
  });

  auto* run = app.add_subcommand("run", "Run the acquisition loop and show live values or angles");
  run->footer(
      "The same loop as record (each chip at its own rate, or --thesis-loop), without a file. Every\n"
      "sample goes through the processing that imulab angles and imulab replay use (calibration, then\n"
      "the --method's angles); a line every --display seconds of sample time shows the latest calibrated\n"
      "values (m/s², µT, °/s), or with --angles the tilt, heading, rotated and gyro angles (degrees), or\n"
      "with --json everything as one JSON object (numbers round-trip exact). --stats prints the loop's\n"
      "timing at the end like cyclictest (wake-up lateness min/mean/p99/max, histogram, overruns,\n"
      "skipped periods). Ctrl-C ends it cleanly (the chips' FIFOs are drained, the summary printed).");
  auto ro = std::make_shared<RunOptions>();
  add_bus_options(*run, ro->bus);
  add_driver_options(*run, ro->drivers);
  add_loop_options(*run, ro->loop, ro->bus);
  add_processing_options(*run, ro->processing);
  add_display_option(*run, ro->display_period_s, "Seconds of sample time between displayed lines");
  run->add_flag("--angles", ro->angles, "Show the angles instead of the values");
  run->add_flag("--json", ro->json, "One JSON object per line: values and angles");
  run->add_flag("--stats", ro->stats, "Print the loop's timing statistics at the end");
  run->add_option("--publish", ro->publish, "Stream the samples, health and (with --fusion) orientation to an MQTT broker (src/mqtt/PAYLOAD.md)")
      ->type_name("mqtt://HOST[:PORT]/TOPIC[?format=binary]")
      ->group("MQTT");
  run->callback([ro, &exit_code] { exit_code = run_run(*ro); });

  auto* ex = app.add_subcommand("export", "Export a recording to CSV (one file per sensor) and/or HDF5");
  ex->footer(
      "CSV: DIR/accelerometer.csv, magnetometer.csv, gyroscope.csv with a header row naming each column\n"
      "and its unit (t_s, raw counts, m/s² | µT | rad/s, flags, °C). HDF5: one group per sensor (t_s, raw,\n"
      "value with its unit, flags), the header as attributes. A cut or damaged file is exported as far as\n"
      "it is readable, with the byte offsets of the damage on stderr, and exit status 1.");
  auto input = std::make_shared<std::string>();
  auto csv = std::make_shared<std::string>();
  auto h5 = std::make_shared<std::string>();
  ex->add_option("file", *input, "Recording made by imulab record")->required()->check(CLI::ExistingFile);
  ex->add_option("--csv", *csv, "Directory for the CSV files (created if missing)")->type_name("DIR");
  ex->add_option("--hdf5", *h5, "HDF5 file to write")->type_name("FILE");
  ex->callback([input, csv, h5, &exit_code] {
    if (csv->empty() && h5->empty()) {
      std::fprintf(stderr, "imulab export: nothing to do: give --csv DIR and/or --hdf5 FILE\n");
      exit_code = kExitUsage;
      return;
    }
    exit_code = run_export(*input, *csv, *h5);
  });
}

}  // namespace imulab::app
