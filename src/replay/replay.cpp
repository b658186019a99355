#include "replay/replay.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <iterator>

#include "devices/probe/probe.hpp"
#include "devices/stick/sensor_stick.hpp"
#include "replay/replay_bus.hpp"
#include "runtime/periodic_executor.hpp"

namespace imulab::replay {
namespace {

using devices::sensor_index;
using devices::sensor_name;

// After the last recorded sample is due, how long the replay waits for the
// drivers to read what is left before it gives up on it.
constexpr Nanos kGrace{1'000'000'000};

std::string ms(Nanos d) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3f ms", to_seconds(d) * 1e3);
  return b;
}

runtime::AcquisitionConfig acquisition_config(runtime::Schedule s) {
  return s == runtime::Schedule::EveryCycle ? runtime::AcquisitionConfig::thesis() : runtime::AcquisitionConfig{};
}

// Every chip of the header found by the probe where the recording had it,
// as the part it was.
Status check_probe(const record::Header& header, const devices::ProbeReport& probe) {
  for (const record::ChipInfo& c : header.chips) {
    const auto found = std::find_if(probe.chips.begin(), probe.chips.end(),
                                    [&](const devices::ProbedChip& p) { return p.role == sensor_name(c.sensor); });
    const bool usable = found != probe.chips.end() && found->address == c.address && found->found_part == c.part &&
                        (found->verdict == devices::Verdict::Genuine || found->verdict == devices::Verdict::Clone);
    if (!usable) {
      char where[48];
      std::snprintf(where, sizeof where, "%s@0x%02X", c.part.c_str(), c.address);
      const std::string detail = found == probe.chips.end() ? "not probed" : found->detail;
      return make_error(ErrorKind::Unsupported, std::string("recording header: ") + where +
                                                    ": the replay cannot serve it where the probe looks (" + detail +
                                                    ")");
    }
  }
  return {};
}

// What the drivers started: one error naming each chip of the header that
// did not start.
Status check_started(const record::Header& header, devices::SensorStick& stick, const std::vector<std::string>& notes) {
  for (const record::ChipInfo& c : header.chips) {
    const bool started = c.sensor == SensorId::Accel ? stick.has_accel()
                         : c.sensor == SensorId::Gyro ? stick.has_gyro()
                                                      : stick.has_mag();
    if (started) continue;
    std::string why;
    for (const auto& n : notes) why += (why.empty() ? "" : "; ") + n;
    return make_error(ErrorKind::Unsupported, "replay: the " + c.part + " driver did not start on the recorded registers: " + why);
  }
  return {};
}

std::vector<devices::SensorSample> samples_of(const std::vector<devices::SensorSample>& all, SensorId s) {
  std::vector<devices::SensorSample> out;
  std::copy_if(all.begin(), all.end(), std::back_inserter(out), [s](const devices::SensorSample& r) { return r.sensor == s; });
  return out;
}

// What the notes say per sensor: samples not read back, samples that
// waited, times off by more than an output period, re-initialisations.
void note_read_back(const ReplayBus& replay, SensorId s, const std::vector<devices::SensorSample>& recorded,
                    Reacquired& out) {
  const std::string name = sensor_name(s);
  const std::vector<devices::SensorSample> want = samples_of(recorded, s), got = samples_of(out.samples, s);
  if (got.size() < want.size())
    out.notes.push_back(name + ": " + std::to_string(want.size() - got.size()) + " of " + std::to_string(want.size()) +
                        " recorded samples were not read back (" + std::to_string(replay.served(s)) +
                        " reached the chip's registers)");
  if (replay.held(s) > 0)
    out.notes.push_back(name + ": " + std::to_string(replay.held(s)) +
                        " samples waited past their time for the one before to be read (a real chip overwrites it)");
  // The k-th sample read back against the k-th recorded one.
  const Nanos period = replay.setup().output_period[sensor_index(s)];
  size_t late = 0;
  Nanos worst{0};
  for (size_t k = 0; k < std::min(got.size(), want.size()); ++k) {
    const Nanos d(std::abs((got[k].sample.t - want[k].sample.t).count()));
    worst = std::max(worst, d);
    if (d > period) ++late;
  }
  if (late > 0)
    out.notes.push_back(name + ": " + std::to_string(late) + " samples read back more than one output period (" +
                        ms(period) + ") from their recorded time, the worst by " + ms(worst));
  const uint64_t reconfigurations = got.empty() ? 0 : got.back().sample.counters.reconfigurations;
  if (reconfigurations > 0)
    out.notes.push_back(name + ": the driver found its configuration changed and re-initialised the chip " +
                        std::to_string(reconfigurations) + " times");
}

}  // namespace

const char* schedule_name(runtime::Schedule s) {
  return s == runtime::Schedule::EveryCycle ? "thesis" : "multi-rate";
}

Result<runtime::Schedule> parse_schedule(const std::string& name) {
  if (name == "multi-rate") return runtime::Schedule::WhenDue;
  if (name == "thesis") return runtime::Schedule::EveryCycle;
  return make_error(ErrorKind::Parse, "schedule '" + name + "': expected multi-rate or thesis");
}

Result<std::optional<runtime::Schedule>> recorded_schedule(const record::Header& header) {
  for (const auto& [key, value] : header.extra) {
    if (key != kScheduleKey) continue;
    auto s = parse_schedule(value);
    if (!s) return make_error(ErrorKind::Parse, std::string("recording header: ") + kScheduleKey + ": " + s.error().message);
    return std::optional<runtime::Schedule>(*s);
  }
  return std::optional<runtime::Schedule>();
}

Result<runtime::AcquisitionConfig> recorded_loop(const record::Header& header) {
  IMULAB_TRY_ASSIGN(const std::optional<runtime::Schedule> schedule, recorded_schedule(header));
  runtime::AcquisitionConfig loop = acquisition_config(schedule.value_or(runtime::Schedule::WhenDue));
  for (const auto& [key, value] : header.extra) {
    if (key != kPeriodKey) continue;
    char* end = nullptr;
    const double period_s = std::strtod(value.c_str(), &end);
    if (value.empty() || end != value.c_str() + value.size() || !(period_s > 0.0 && period_s <= 3600.0))
      return make_error(ErrorKind::Parse, std::string("recording header: ") + kPeriodKey + ": '" + value +
                                              "' is not a period in seconds (0, 3600]");
    loop.base_period = from_seconds(period_s);
  }
  return loop;
}

Result<Reacquired> reacquire(const record::Header& header, const std::vector<devices::SensorSample>& recorded,
                             const ReacquireOptions& options) {
  IMULAB_TRY_ASSIGN(const std::optional<runtime::Schedule> named, recorded_schedule(header));
  IMULAB_TRY_ASSIGN(const runtime::AcquisitionConfig made_with, recorded_loop(header));
  const bool other_schedule = options.schedule && *options.schedule != made_with.schedule;
  const runtime::AcquisitionConfig ac = other_schedule ? acquisition_config(*options.schedule) : made_with;
  // The period of the recording's loop, whose cycles are where its samples
  // were read; when the header does not name it, the replay's.
  const Nanos recording_poll = named ? made_with.base_period : ac.base_period;
  IMULAB_TRY_ASSIGN(auto replay, ReplayBus::create(header, recorded, recording_poll));
  VirtualClock& clock = replay->clock();

  Reacquired out;
  out.notes = replay->setup().notes;
  const devices::ProbeReport probe = devices::probe_sensor_stick(replay->bus());
  IMULAB_TRY(check_probe(header, probe));
  std::vector<std::string> open_notes;
  IMULAB_TRY_ASSIGN(auto stick, devices::SensorStick::open(replay->bus(), clock, probe, replay->setup().drivers, open_notes));
  IMULAB_TRY(check_started(header, *stick, open_notes));
  const auto changed = replay->differences(replay->recorded_configuration(), replay->configuration());
  if (!changed.empty()) {
    std::string list;
    for (const auto& c : changed) list += (list.empty() ? "" : "; ") + c;
    return make_error(ErrorKind::ConfigMismatch, "replay: the drivers configured the chips otherwise than recorded (" +
                                                     list + "): the recorded counts would be served in another format");
  }
  auto* hmc = stick->hmc5883l();
  if (hmc != nullptr && hmc->config().mode == devices::hmc5883l::OperatingMode::kContinuous) {
    // The driver drops the first set after its configuration, still
    // measured with the old gain (DS p.13). The recording's loop, running
    // from right after its drivers started, read that set before its first
    // recorded one; the replay's starts at the cycle of the first recorded
    // read, so the chip's own set is taken now, the way the loop takes a
    // set (Acquisition::service_mag: ready bit, one re-check, data), which
    // keeps the driver's re-check round robin where the recording's was.
    clock.sleep_for(devices::hmc5883l::kMeasurementTime);
    auto ready = hmc->data_ready();
    const Status recheck = hmc->check_next_config_register();
    auto dropped = hmc->read();
    if (!ready || !*ready || !recheck || dropped || dropped.error().kind != ErrorKind::NotReady)
      return make_error(ErrorKind::Unsupported, "replay: the HMC5883L did not give its driver the first set to drop");
  }

  Nanos longest = ac.base_period;
  for (Nanos p : replay->setup().output_period) longest = std::max(longest, p);
  const Nanos deadline = replay->last_available() + kGrace + 2 * longest;

  runtime::SampleRing ring(1024);  // emptied after every cycle
  runtime::Acquisition acquisition({stick->accel(), stick->gyro(), stick->hmc5883l(), stick->qmc5883l()}, clock, ring, ac);
  std::array<size_t, kSensorCount> acquired{};
  const auto collect = [&] {
    devices::SensorSample r;
    while (ring.try_pop(r)) {
      r.sample.t -= replay->shift();
      ++acquired[sensor_index(r.sensor)];
      out.samples.push_back(r);
    }
  };
  const auto all_read = [&] {
    for (SensorId s : devices::kAllSensors)
      if (acquired[sensor_index(s)] < replay->recorded(s)) return false;
    return true;
  };
  std::vector<ChipRegister> started_with;
  runtime::FunctionTask task(
      [&]() -> Status {
        IMULAB_TRY(acquisition.initialise());
        started_with = replay->configuration();
        // The first cycle where the recording's loop had its first one, so
        // that the acquisition starts from where the recording's started
        // (see ReplayBus::first_cycle).
        Nanos start = replay->first_cycle() - ac.base_period;
        while (start < clock.now()) start += ac.base_period;
        clock.sleep_until(start);
        return {};
      },
      [&](const runtime::CycleInfo&) {
        acquisition.cycle();
        collect();
        return all_read() || clock.now() >= deadline ? runtime::CycleAction::Stop : runtime::CycleAction::Continue;
      },
      [&] {
        acquisition.finalise();
        collect();
      });
  runtime::ExecutorConfig ec;
  ec.period = ac.base_period;
  runtime::PeriodicExecutor executor(clock, ec);
  IMULAB_TRY_ASSIGN(const runtime::LoopSummary loop, executor.run(task));
  out.counters = acquisition.counters();

  if (loop.stop_reason != runtime::StopReason::Task)
    out.notes.push_back(std::string("replay stopped early: ") + runtime::to_string(loop.stop_reason));
  for (const auto& c : replay->differences(started_with, replay->configuration()))
    out.notes.push_back("changed during the replay: " + c);
  if (stick->accel() != nullptr) {
    const bool fifo_now = stick->accel()->config().fifo_mode != devices::adxl345::FifoMode::Bypass;
    const bool fifo_then = std::any_of(recorded.begin(), recorded.end(), [](const devices::SensorSample& r) {
      return r.sensor == SensorId::Accel && (r.sample.flags & devices::kFromFifo) != 0;
    });
    if (fifo_now != fifo_then && replay->recorded(SensorId::Accel) > 0)
      out.notes.push_back(std::string("accelerometer: recorded ") + (fifo_then ? "through" : "without") +
                          " its FIFO, replayed " + (fifo_now ? "through" : "without") + " it (schedule " +
                          schedule_name(ac.schedule) + "): the from-FIFO flags and time stamps differ");
  }
  for (SensorId s : devices::kAllSensors) {
    if (replay->has(s)) note_read_back(*replay, s, recorded, out);
  }
  return out;
}

}  // namespace imulab::replay
