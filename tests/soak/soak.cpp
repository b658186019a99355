#include "soak.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <random>
#include <cstdlib>
#include <unistd.h>

#include "bus/fault_bus.hpp"
#include "record/reader.hpp"
#include "record/writer.hpp"
#include "runtime/acquisition.hpp"
#include "runtime/periodic_executor.hpp"
#include "sim/stick.hpp"

namespace imulab::soak {

using devices::SensorId;
using devices::sensor_index;
using runtime::Acquisition;

const char* fault_name(FaultKind k) {
  switch (k) {
    case FaultKind::Nack: return "nack";
    case FaultKind::Timeout: return "timeout";
    case FaultKind::Reset: return "reset";
    case FaultKind::StuckData: return "stuck-data";
    case FaultKind::ReadyMasked: return "ready-masked";
    case FaultKind::Saturation: return "saturation";
    case FaultKind::Magnet: return "magnet";
  }
  return "?";
}

namespace {

constexpr size_t kind_index(FaultKind k) { return static_cast<size_t>(k); }
// An episode's traces must show within this after it ends (a reset is found
// by the one-register re-check within tens of ms; a stall needs 3 periods).
const Nanos kSettle = from_seconds(2.0);
constexpr std::array<SensorId, 3> kSensors{SensorId::Accel, SensorId::Gyro, SensorId::Mag};

uint16_t address_of(SensorId s) {
  switch (s) {
    case SensorId::Accel: return 0x53;
    case SensorId::Gyro: return 0x68;
    case SensorId::Mag: return 0x1E;
  }
  return 0;
}

int64_t rss_kib() {
  FILE* f = std::fopen("/proc/self/statm", "r");
  if (f == nullptr) return -1;
  long size = 0, resident = 0;
  const int n = std::fscanf(f, "%ld %ld", &size, &resident);
  std::fclose(f);
  return n == 2 ? resident * (sysconf(_SC_PAGESIZE) / 1024) : -1;
}

bool in_window(const Fault& f, Nanos t, Nanos extra) { return t >= f.start && t <= f.start + f.duration + extra; }

// Static board, plus the saturation episodes: a 5 g shock along the board's
// Z (up) beyond the ADXL345's ±2 g (DS p.3), a 2500 °/s turn about Z beyond
// the ITG-3200's ±2000 °/s (DS p.7). The orientation is not integrated: the
// soak checks counts and flags, not attitude.
// The episodes of one kind, sorted by start and not overlapping: the one
// active at `rel`, if any (binary search: the physics asks at every sample).
const Fault* active(const std::vector<Fault>& episodes, Nanos rel) {
  auto it = std::upper_bound(episodes.begin(), episodes.end(), rel,
                             [](Nanos t, const Fault& f) { return t < f.start; });
  if (it == episodes.begin()) return nullptr;
  --it;
  return in_window(*it, rel, Nanos(0)) ? &*it : nullptr;
}

// Static board, plus the saturation episodes: a 5 g shock along the board's
// Z (up) beyond the ADXL345's ±2 g (DS p.3), a 2500 °/s turn about Z beyond
// the ITG-3200's ±2000 °/s (DS p.7). The orientation is not integrated: the
// soak checks counts and flags, not attitude.
class SoakMotion final : public sim::MotionProfile {
 public:
  SoakMotion(Nanos t0, std::vector<Fault> saturations) : t0_(t0), episodes_(std::move(saturations)) {}
  sim::MotionState at(Nanos t) const override {
    sim::MotionState s{Quat::Identity(), Vec3::Zero(), Vec3::Zero()};
    const Fault* f = active(episodes_, t - t0_);
    if (f != nullptr && f->sensor == SensorId::Accel) s.linear_acceleration_mps2 = Vec3(0.0, 0.0, 4.0 * 9.80665);
    if (f != nullptr && f->sensor == SensorId::Gyro) s.angular_rate_rad_s = Vec3(0.0, 0.0, 2500.0 * M_PI / 180.0);
    return s;
  }

 private:
  Nanos t0_;
  std::vector<Fault> episodes_;
};

std::vector<Fault> of_kind(const std::vector<Fault>& ledger, FaultKind k) {
  std::vector<Fault> out;
  for (const Fault& f : ledger)
    if (f.kind == k) out.push_back(f);
  return out;
}

// The faults of a run, seeded: one-transfer faults as two Poisson streams
// (NACK, timeout) on random chips; episodes one after the other with
// kSettle between, kind and chip drawn uniformly.
std::vector<Fault> make_schedule(const SoakConfig& c) {
  std::mt19937_64 rng(c.seed);
  std::vector<Fault> out;
  const Nanos begin = from_seconds(2.0), end = c.duration - from_seconds(5.0);
  std::uniform_int_distribution<int> chip(0, 2);
  for (FaultKind k : {FaultKind::Nack, FaultKind::Timeout}) {
    std::exponential_distribution<double> gap(1.0 / to_seconds(c.mean_point_gap));
    for (Nanos t = begin + from_seconds(gap(rng)); t < end; t += from_seconds(gap(rng)))
      out.push_back({k, kSensors[chip(rng)], t, Nanos(0)});
  }
  std::exponential_distribution<double> gap(1.0 / to_seconds(c.mean_episode_gap));
  std::uniform_int_distribution<int> kind(0, 4);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (Nanos t = begin + from_seconds(gap(rng));; t += from_seconds(gap(rng))) {
    Fault f{};
    switch (kind(rng)) {
      case 0: f = {FaultKind::Reset, kSensors[chip(rng)], t, Nanos(0)}; break;
      // 16 identical samples are needed to see it: 1.1 s at the 15 Hz magnetometer.
      case 1: f = {FaultKind::StuckData, kSensors[chip(rng)], t, from_seconds(2.0 + 6.0 * u(rng))}; break;
      case 2: f = {FaultKind::ReadyMasked, kSensors[chip(rng)], t, from_seconds(0.5 + 2.5 * u(rng))}; break;
      case 3:
        f = {FaultKind::Saturation, u(rng) < 0.5 ? SensorId::Accel : SensorId::Gyro, t, from_seconds(0.1 + 0.4 * u(rng))};
        break;
      default: f = {FaultKind::Magnet, SensorId::Mag, t, from_seconds(1.0 + 3.0 * u(rng))}; break;
    }
    if (f.start + f.duration + kSettle >= end) break;
    out.push_back(f);
    t = f.start + f.duration + kSettle;
  }
  std::sort(out.begin(), out.end(), [](const Fault& a, const Fault& b) { return a.start < b.start; });
  return out;
}

bool is_episode(FaultKind k) { return k != FaultKind::Nack && k != FaultKind::Timeout; }

// What the acquisition and the drivers have counted so far, per sensor.
struct Snapshot {
  std::array<uint64_t, 3> stalls{}, stuck{}, reconfigurations{}, saturated{}, overflows{};
};

}  // namespace

std::string SoakReport::to_string() const {
  std::string s;
  char line[512];
  std::snprintf(line, sizeof line, "soak: %zu faults scheduled; fired:", ledger.size());
  s += line;
  for (size_t k = 0; k < kFaultKinds; ++k) {
    std::snprintf(line, sizeof line, " %s %llu", fault_name(static_cast<FaultKind>(k)), (unsigned long long)injected[k]);
    s += line;
  }
  s += "\n";
  for (SensorId id : kSensors) {
    const SensorFigures& f = sensor[sensor_index(id)];
    std::snprintf(line, sizeof line,
                  "  %-13s pushed %llu recorded %llu expected %lld (destroyed bound %lld) gaps %llu (unexplained gaps %llu, late stamps %llu) | errors %llu "
                  "bus_errors %llu reconfigurations %llu stalls %llu stuck %llu saturated %llu overflows %llu\n",
                  devices::sensor_name(id), (unsigned long long)f.pushed, (unsigned long long)f.recorded,
                  (long long)f.expected, (long long)f.destroyed_bound, (unsigned long long)f.lost_in_gaps, (unsigned long long)f.unexplained_gaps,
                  (unsigned long long)f.late_stamps,
                  (unsigned long long)f.errors, (unsigned long long)f.bus_errors,
                  (unsigned long long)f.reconfigurations, (unsigned long long)f.stalls, (unsigned long long)f.stuck,
                  (unsigned long long)f.saturated, (unsigned long long)f.overflows);
    s += line;
  }
  std::snprintf(line, sizeof line,
                "  recordings %llu complete %s; RSS KiB start %lld after warm-up %lld max %lld end %lld; wall %.1f s\n",
                (unsigned long long)recordings, recordings_complete ? "yes" : "NO", (long long)rss_start_kib,
                (long long)rss_after_warmup_kib, (long long)rss_max_kib, (long long)rss_end_kib, wall_s);
  s += line;
  for (const auto& u : unmatched) s += "  unmatched: " + u + "\n";
  for (const auto& p : problems) s += "  problem: " + p + "\n";
  return s;
}

SoakReport run_soak(const SoakConfig& config) {
  const auto wall0 = std::chrono::steady_clock::now();
  SoakReport rep;
  rep.ledger = config.inject ? make_schedule(config) : std::vector<Fault>{};
  const std::vector<Fault>& ledger = rep.ledger;
  auto problem = [&](std::string p) { rep.problems.push_back(std::move(p)); };

  VirtualClock clock;
  sim::StickConfig sc;
  sc.seed = config.seed;
  sim::EmulatedStick stick(sc, clock);
  const Nanos t0 = clock.now();
  stick.physics().set_motion(std::make_shared<SoakMotion>(t0, of_kind(ledger, FaultKind::Saturation)));
  // A magnet passing by: a sin² bump of 1500 µT along board X, far beyond
  // the HMC5883L's ±0.88 Ga = ±88 µT range (DS p.13 Table 9): overflow.
  stick.physics().set_field_disturbance([t0, magnets = of_kind(ledger, FaultKind::Magnet)](Nanos t) {
    const Nanos rel = t - t0;
    const Fault* f = active(magnets, rel);
    if (f == nullptr) return Vec3(Vec3::Zero());
    const double x = std::sin(M_PI * to_seconds(rel - f->start) / to_seconds(f->duration));
    return Vec3(1500.0 * x * x, 0.0, 0.0);
  });
  bus::FaultBus faults(stick.bus(), [&](uint16_t a) { return stick.bus().reset_device(a); });
  devices::adxl345::Adxl345 accel(faults, 0x53, clock);
  devices::itg3200::Itg3200 gyro(faults, 0x68, clock);
  devices::hmc5883l::Config mc;
  mc.rate = devices::hmc5883l::OutputRate::k15Hz;
  devices::hmc5883l::Hmc5883l mag(faults, 0x1E, clock, mc);
  for (Status st : {accel.initialise(), gyro.initialise(), mag.initialise()}) {
    if (!st) {
      problem("initialise: " + st.error().to_string());
      return rep;
    }
  }
  auto driver_counters = [&](SensorId s) -> const devices::DeviceCounters& {
    switch (s) {
      case SensorId::Accel: return accel.counters();
      case SensorId::Gyro: return gyro.counters();
      case SensorId::Mag: break;
    }
    return mag.counters();
  };

  runtime::SampleRing ring(4096);
  runtime::AcquisitionConfig ac;  // WhenDue, 2.5 ms, accelerometer FIFO in stream mode
  Acquisition acq({&accel, &gyro, &mag, nullptr}, clock, ring, ac);

  // Recordings, one per segment; appended counts per sensor to compare.
  std::filesystem::create_directories(config.directory);
  std::vector<std::string> files;
  std::vector<std::array<uint64_t, 3>> appended;
  std::unique_ptr<record::RecordingWriter> writer;
  auto open_segment = [&]() {
    if (writer) {
      if (auto st = writer->close(); !st) problem("close: " + st.error().to_string());
    }
    record::Header h = record::header_for_now();
    h.emulated = true;
    h.emulator_seed = config.seed;
    const std::string path = config.directory + "/soak-" + std::to_string(files.size()) + ".imu";
    record::WriterOptions wo;
    wo.sync_each_block = false;  // the soak checks the content, not the durability
    wo.overwrite = true;
    auto w = record::RecordingWriter::create(path, h, wo);
    if (!w) {
      problem("create: " + w.error().to_string());
      writer.reset();
      return;
    }
    writer = std::move(*w);
    files.push_back(path);
    appended.push_back({});
  };
  auto drain = [&]() {
    devices::SensorSample r;
    while (ring.try_pop(r)) {
      if (!writer) continue;
      if (auto st = writer->append(r); !st) {
        problem("append: " + st.error().to_string());
        continue;
      }
      ++appended.back()[sensor_index(r.sensor)];
    }
  };
  open_segment();

  // The timeline: each fault's start, each episode's end, each episode's check (end + kSettle).
  struct Action {
    Nanos at;
    size_t fault;
    int what;  // 0 start, 1 end, 2 check
  };
  std::vector<Action> actions;
  for (size_t i = 0; i < ledger.size(); ++i) {
    actions.push_back({ledger[i].start, i, 0});
    if (is_episode(ledger[i].kind)) {
      actions.push_back({ledger[i].start + ledger[i].duration, i, 1});
      actions.push_back({ledger[i].start + ledger[i].duration + kSettle, i, 2});
    }
  }
  std::stable_sort(actions.begin(), actions.end(), [](const Action& a, const Action& b) { return a.at < b.at; });
  std::vector<size_t> rule(ledger.size(), SIZE_MAX);
  std::vector<Snapshot> before(ledger.size());
  auto snapshot = [&]() {
    Snapshot s;
    for (SensorId id : kSensors) {
      const size_t i = sensor_index(id);
      s.stalls[i] = acq.counters()[id].stalls;
      s.stuck[i] = acq.counters()[id].stuck;
      s.reconfigurations[i] = driver_counters(id).reconfigurations;
      s.saturated[i] = driver_counters(id).saturated;
      s.overflows[i] = driver_counters(id).overflows;
    }
    return s;
  };
  // Every rule laid out disarmed before the run (its memory taken before
  // the RSS is watched), armed when its fault starts.
  auto make_rule = [&](size_t i) {
    const Fault& f = ledger[i];
    const uint16_t a = address_of(f.sensor);
    bus::FaultRule r;
    r.address = a;
    switch (f.kind) {
      case FaultKind::Nack: r.kind = bus::FaultRule::Kind::NackAddress; r.count = 1; break;
      case FaultKind::Timeout: r.kind = bus::FaultRule::Kind::Timeout; r.count = 1; break;
      case FaultKind::Reset: r.kind = bus::FaultRule::Kind::ResetDevice; r.count = 1; break;
      case FaultKind::StuckData:
        r.kind = bus::FaultRule::Kind::StuckData;
        // The data registers: ADXL345 DATAX0.. (0x32, DS p.24), HMC5883L
        // DXRA.. (0x03, DS p.11), ITG-3200 GYRO_XOUT_H.. inside its
        // 0x1A INT_STATUS burst (byte 3, DS p.22; the status stays live).
        if (f.sensor == SensorId::Accel) r.reg = 0x32;
        if (f.sensor == SensorId::Mag) r.reg = 0x03;
        if (f.sensor == SensorId::Gyro) {
          r.reg = 0x1A;
          r.byte_index = 3;
        }
        break;
      case FaultKind::ReadyMasked:
        r.kind = bus::FaultRule::Kind::ClearBits;
        // ADXL345 in stream mode: FIFO_STATUS entries (0x39 bits 5:0, DS
        // p.28); ITG-3200 INT_STATUS RAW_DATA_RDY (0x1A bit 0, DS p.26);
        // HMC5883L SR RDY (0x09 bit 0, DS p.16).
        if (f.sensor == SensorId::Accel) { r.reg = 0x39; r.xor_mask = 0x3F; }
        if (f.sensor == SensorId::Gyro) { r.reg = 0x1A; r.xor_mask = 0x01; }
        if (f.sensor == SensorId::Mag) { r.reg = 0x09; r.xor_mask = 0x01; }
        break;
      case FaultKind::Saturation:
      case FaultKind::Magnet: return;  // in the physics
    }
    rule[i] = faults.add(r, false);
  };
  for (size_t i = 0; i < ledger.size(); ++i) make_rule(i);
  auto start_fault = [&](size_t i) {
    if (rule[i] != SIZE_MAX) faults.arm(rule[i]);
  };
  size_t next_action = 0;
  auto check_episode = [&](size_t i) {
    const Fault& f = ledger[i];
    const Snapshot now = snapshot();
    const size_t s = sensor_index(f.sensor);
    bool ok = true;
    switch (f.kind) {
      case FaultKind::Reset: ok = now.reconfigurations[s] - before[i].reconfigurations[s] == 1; break;
      case FaultKind::StuckData: ok = now.stuck[s] - before[i].stuck[s] == 1; break;
      case FaultKind::ReadyMasked: ok = now.stalls[s] - before[i].stalls[s] == 1; break;
      case FaultKind::Saturation: ok = now.saturated[s] > before[i].saturated[s]; break;
      case FaultKind::Magnet: ok = now.overflows[s] > before[i].overflows[s]; break;
      default: break;
    }
    if (!ok) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "%s on the %s at %.3f s for %.3f s: no trace in its counter", fault_name(f.kind),
                    devices::sensor_name(f.sensor), to_seconds(f.start), to_seconds(f.duration));
      rep.unmatched.push_back(buf);
    }
  };

  std::vector<int64_t> rss;
  rss.reserve(static_cast<size_t>(to_seconds(config.duration) / 60.0) + 4);
  rep.rss_start_kib = rss_kib();
  Nanos next_rss{0}, next_segment = config.segment;
  uint64_t cycles = 0;

  runtime::ExecutorConfig ec;
  ec.period = ac.base_period;
  ec.duration = config.duration;
  runtime::PeriodicExecutor ex(clock, ec);
  runtime::FunctionTask task([&] { return acq.initialise(); },
                             [&](const runtime::CycleInfo&) {
                               const Nanos rel = clock.now() - t0;
                               while (next_action < actions.size() && actions[next_action].at <= rel) {
                                 const Action& a = actions[next_action++];
                                 if (a.what == 0) {
                                   before[a.fault] = snapshot();
                                   start_fault(a.fault);
                                 } else if (a.what == 1) {
                                   // (A reset is a one-transfer rule: it disarms itself.)
                                   if (rule[a.fault] != SIZE_MAX && ledger[a.fault].kind != FaultKind::Reset)
                                     faults.remove(rule[a.fault]);
                                 } else {
                                   check_episode(a.fault);
                                 }
                               }
                               acq.cycle();
                               if (++cycles % 32 == 0) drain();
                               if (rel >= next_segment) {
                                 drain();
                                 open_segment();
                                 next_segment += config.segment;
                               }
                               if (rel >= next_rss) {
                                 rss.push_back(rss_kib());
                                 next_rss += from_seconds(60.0);
                               }
                               return runtime::CycleAction::Continue;
                             },
                             [&] {
                               acq.finalise();
                               drain();
                             });
  auto run = ex.run(task);
  if (!run) problem("run: " + run.error().to_string());
  if (writer) {
    if (auto st = writer->close(); !st) problem("close: " + st.error().to_string());
  }
  rep.rss_end_kib = rss_kib();
  // Warm-up: the first tenth of the run, at least the first two minutes.
  const size_t warm = std::max<size_t>(2, rss.size() / 10);
  if (rss.size() > warm) {
    rep.rss_after_warmup_kib = rss[warm];
    rep.rss_max_kib = *std::max_element(rss.begin() + static_cast<long>(warm), rss.end());
  }

  // Every fault that fired, from the bus's own count (a one-transfer fault
  // fires at the chip's next transfer) or the physics (always).
  for (size_t i = 0; i < ledger.size(); ++i) {
    const bool fired = rule[i] == SIZE_MAX ? ledger[i].start < config.duration : faults.fired(rule[i]) > 0;
    if (!fired) continue;
    ++rep.injected[kind_index(ledger[i].kind)];
    ++rep.fired[sensor_index(ledger[i].sensor)][kind_index(ledger[i].kind)];
    // What it can destroy: a one-transfer fault one sample (the retry a
    // cycle later finds it overwritten); a masked ready bit what the chip
    // made meanwhile, plus the stall's 3 periods and one; a reset what the
    // chip would have made in 0.5 s (standby / default rate until the
    // re-check finds it, tens of ms here). Stuck data, saturation and the
    // magnet destroy none: those samples are recorded, with their flags.
    const Fault& f = ledger[i];
    const double rate_hz = 1.0 / to_seconds(acq.output_period(f.sensor));
    int64_t& bound = rep.sensor[sensor_index(f.sensor)].destroyed_bound;
    switch (f.kind) {
      case FaultKind::Nack:
      case FaultKind::Timeout: bound += 1; break;
      case FaultKind::ReadyMasked: bound += int64_t(std::ceil(to_seconds(f.duration) * rate_hz)) + runtime::kStallPeriods + 1; break;
      case FaultKind::Reset: bound += int64_t(std::ceil(0.5 * rate_hz)); break;
      default: break;
    }
  }

  // Every chip's registers hold the configuration (all reset chips were
  // reconfigured): a whole round of re-checks, fault-free, finds no mismatch.
  faults.clear();
  for (SensorId id : kSensors) {
    const uint64_t m0 = driver_counters(id).config_mismatches;
    for (int k = 0; k < 9; ++k) {
      Status st = id == SensorId::Accel  ? accel.check_next_config_register()
                  : id == SensorId::Gyro ? gyro.check_next_config_register()
                                         : mag.check_next_config_register();
      if (!st) problem(std::string("final re-check of the ") + devices::sensor_name(id) + ": " + st.error().to_string());
    }
    rep.sensor[sensor_index(id)].config_mismatches_after = driver_counters(id).config_mismatches - m0;
  }

  // The recordings, read back one at a time.
  rep.recordings = files.size();
  std::array<Nanos, 3> first{}, last{};
  std::array<bool, 3> seen{};
  for (size_t fi = 0; fi < files.size(); ++fi) {
    auto rd = record::RecordingReader::open(files[fi]);
    if (!rd) {
      problem(rd.error().to_string());
      rep.recordings_complete = false;
      continue;
    }
    if (!rd->recovery().complete()) {
      rep.recordings_complete = false;
      problem(rd->recovery().to_string());
    }
    std::array<uint64_t, 3> got{};
    for (const auto& r : rd->samples()) {
      const size_t s = sensor_index(r.sensor);
      ++got[s];
      const Nanos t = r.sample.t - t0;
      const Nanos period = acq.output_period(r.sensor);
      if (seen[s]) {
        const Nanos dt = t - last[s];
        if (dt <= Nanos(0)) problem(std::string(devices::sensor_name(r.sensor)) + ": time not increasing");
        // A gap: more than 1.75 periods. Stamps that are late by up to 3/4
        // of a period (a deferred read) are counted as jitter, not as loss:
        // the sample is there.
        if (dt * 4 > period * 3 * 2 && dt * 4 <= period * 7) {
          if (rep.sensor[s].late_stamps++ < 3 && std::getenv("IMULAB_SOAK_DEBUG") != nullptr)
            std::fprintf(stderr, "late %s %.4f -> %.4f\n", devices::sensor_name(r.sensor), to_seconds(last[s]), to_seconds(t));
        }
        if (dt * 4 > period * 7) {
          const uint64_t lost = static_cast<uint64_t>(std::llround(double(dt.count()) / double(period.count()))) - 1;
          rep.sensor[s].lost_in_gaps += lost;
          // Faults that destroy samples: one-transfer faults (a read
          // retried a cycle later may find the sample overwritten), resets
          // (until reconfigured), a masked data-ready bit.
          bool explained = false;
          for (const Fault& f : ledger) {
            if (f.sensor != r.sensor) continue;
            const Nanos extra = f.kind == FaultKind::ReadyMasked || f.kind == FaultKind::Reset ? kSettle
                                : is_episode(f.kind) ? Nanos(-1)
                                                     : from_seconds(0.05);
            if (extra < Nanos(0)) continue;
            if (f.start <= t && f.start + f.duration + extra >= last[s]) explained = true;
          }
          if (!explained) {
            ++rep.sensor[s].unexplained_gaps;
            if (std::getenv("IMULAB_SOAK_DEBUG") != nullptr)
              std::fprintf(stderr, "gap %s %.4f -> %.4f lost %llu\n", devices::sensor_name(r.sensor), to_seconds(last[s]),
                           to_seconds(t), (unsigned long long)lost);
          }
        }
      } else {
        first[s] = t;
        seen[s] = true;
      }
      last[s] = t;
    }
    for (size_t s = 0; s < 3; ++s) {
      rep.sensor[s].recorded += got[s];
      if (got[s] != appended[fi][s]) {
        problem(files[fi] + ": " + std::to_string(got[s]) + " samples of sensor " + std::to_string(s) + " read, " +
                std::to_string(appended[fi][s]) + " written");
      }
    }
    std::error_code ec_rm;
    std::filesystem::remove(files[fi], ec_rm);
  }

  for (SensorId id : kSensors) {
    SensorFigures& f = rep.sensor[sensor_index(id)];
    const size_t s = sensor_index(id);
    const auto& k = acq.counters()[id];
    const auto& d = driver_counters(id);
    f.pushed = k.samples;
    f.errors = k.errors;
    f.stalls = k.stalls;
    f.stuck = k.stuck;
    f.bus_errors = d.bus_errors;
    f.reconfigurations = d.reconfigurations;
    f.saturated = d.saturated;
    f.overflows = d.overflows;
    if (seen[s]) f.expected = std::llround(double((last[s] - first[s]).count()) / double(acq.output_period(id).count())) + 1;
    if (k.dropped != 0) problem(std::string(devices::sensor_name(id)) + ": " + std::to_string(k.dropped) + " dropped by the ring");
  }
  rep.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return rep;
}

}  // namespace imulab::soak
