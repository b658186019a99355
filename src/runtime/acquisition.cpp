#include "runtime/acquisition.hpp"

#include <algorithm>
#include <cstdio>
#include <string>

namespace imulab::runtime {

using namespace imulab::devices;

namespace {

constexpr std::array<SensorId, kSensorCount> kSensors{SensorId::Accel, SensorId::Gyro, SensorId::Mag};

std::string ms(Nanos d) {
  char text[32];
  std::snprintf(text, sizeof text, "%g ms", to_seconds(d) * 1e3);
  return text;
}

}  // namespace

Acquisition::Acquisition(AcquisitionDevices devices, Clock& clock, SampleRing& ring, AcquisitionConfig config)
    : dev_(devices), clock_(clock), ring_(ring), config_(config) {}

Status Acquisition::initialise() {
  if (config_.base_period <= Nanos(0)) return make_error(ErrorKind::InvalidArgument, "base period must be > 0 s");
  if (!(config_.budget_fraction > 0.0 && config_.budget_fraction <= 1.0))
    return make_error(ErrorKind::InvalidArgument, "budget fraction must be in (0, 1]");
  if (dev_.hmc5883l != nullptr && dev_.qmc5883l != nullptr)
    return make_error(ErrorKind::InvalidArgument, "two magnetometers given; the stick has one");
  if (dev_.accel == nullptr && dev_.gyro == nullptr && dev_.hmc5883l == nullptr && dev_.qmc5883l == nullptr)
    return make_error(ErrorKind::InvalidArgument, "no sensor to acquire from");

  state_ = {};
  sequence_ = {};
  counters_ = {};
  next_recheck_ = 0;
  fifo_grid_valid_ = false;
  auto& accel = state_[devices::sensor_index(SensorId::Accel)];
  auto& gyro = state_[devices::sensor_index(SensorId::Gyro)];
  auto& mag = state_[devices::sensor_index(SensorId::Mag)];

  if (dev_.accel != nullptr) {
    if (config_.schedule == Schedule::WhenDue && config_.accel_stream_fifo &&
        dev_.accel->config().fifo_mode == adxl345::FifoMode::Bypass) {
      // Stream mode keeps the newest 32 samples (datasheet p. 21): a cycle
      // that comes late loses nothing, and drain_fifo() back-dates them.
      adxl345::Config c = dev_.accel->config();
      c.fifo_mode = adxl345::FifoMode::Stream;
      IMULAB_TRY(dev_.accel->configure(c));
    }
    accel.present = true;
    accel.period = dev_.accel->sample_period();
  }
  if (dev_.gyro != nullptr) {
    gyro.present = true;
    gyro.period = dev_.gyro->config().sample_period();
  }
  if (dev_.hmc5883l != nullptr) {
    const auto& c = dev_.hmc5883l->config();
    if (c.mode != hmc5883l::OperatingMode::kContinuous)
      return make_error(ErrorKind::InvalidArgument, "HMC5883L: periodic acquisition needs continuous mode");
    mag.present = true;
    mag.period = from_seconds(1.0 / hmc5883l::output_rate_hz(c.rate));
  }
  if (dev_.qmc5883l != nullptr) {
    const auto& c = dev_.qmc5883l->config();
    if (c.mode != qmc5883l::Mode::kContinuous)
      return make_error(ErrorKind::InvalidArgument, "QMC5883L: periodic acquisition needs continuous mode");
    mag.present = true;
    mag.period = from_seconds(1.0 / qmc5883l::output_rate_hz(c.rate));
  }

  if (config_.schedule == Schedule::WhenDue) {
    // Without a FIFO a chip holds one sample: it must be collected within
    // its output period or the next one overwrites it.
    for (SensorId s : kSensors) {
      const State& st = state_[devices::sensor_index(s)];
      const bool buffered = s == SensorId::Accel && dev_.accel != nullptr &&
                            dev_.accel->config().fifo_mode != adxl345::FifoMode::Bypass;
      if (st.present && !buffered && config_.base_period * 2 > st.period) {
        return make_error(ErrorKind::InvalidArgument,
                          std::string("base period ") + ms(config_.base_period) + " is more than half the " +
                              devices::sensor_name(s) + "'s output period " + ms(st.period) +
                              ": samples would be overwritten before they are read");
      }
      // The ADXL345's FIFO holds 32 samples (datasheet p. 21); in stream
      // mode the oldest are overwritten, so drain it within half its span.
      if (st.present && buffered && config_.base_period * 2 > st.period * adxl345::kFifoDepth) {
        return make_error(ErrorKind::InvalidArgument,
                          std::string("base period ") + ms(config_.base_period) + " is more than half the " +
                              std::to_string(adxl345::kFifoDepth) + " samples the " + devices::sensor_name(s) +
                              "'s FIFO holds (" + ms(st.period * adxl345::kFifoDepth) +
                              "): samples would be overwritten before they are read");
      }
    }
  }
  const Nanos now = clock_.now();
  for (State& st : state_) st.next_due = now;
  return {};
}

void Acquisition::note_error(SensorId s, const Error& e) {
  SensorCounters& k = c(s);
  ++k.errors;
  k.last_error = ErrorNote{e.kind, e.errno_value, e.reg};
  State& st = state_[devices::sensor_index(s)];
  st.retry_pending = true;
  // Try again next cycle, behind the others (as after an empty poll).
  st.next_due = clock_.now() + config_.base_period;
}

void Acquisition::empty_poll(SensorId s) {
  ++c(s).empty_polls;
  State& st = state_[devices::sensor_index(s)];
  if (st.has_sample && !st.stalled && poll_start_ - st.last_sample > st.period * kStallPeriods) {
    st.stalled = true;
    ++c(s).stalls;
  }
  // A silent magnetometer is re-checked anyway, one register per output
  // period: its re-check otherwise rides on its reads (service_mag), and an
  // HMC5883L reset behind the driver's back comes up in single-measurement
  // mode (MR reset value 0x01, DS p.14 Table 10): one measurement, then RDY
  // never again, so the re-check that would find the reset never ran (the
  // soak found it dead for good after one reset). Reading MR locks the data
  // registers (DS p.16), which costs nothing while no data come; the driver
  // releases a stale lock when data come back.
  if (st.stalled && config_.recheck_config && s == SensorId::Mag && poll_start_ - st.last_stall_check >= st.period) {
    st.last_stall_check = poll_start_;
    recheck(s);
  }
  st.last_empty_poll = poll_start_;
  // Poll again next cycle, behind the sensors that fell due before: a chip
  // that is not ready yet must not keep the head of the queue (and the
  // cycle's budget) from the others.
  st.next_due = clock_.now() + config_.base_period;
}

void Acquisition::push(SensorId s, const VectorSample& v, std::optional<double> temperature_c) {
  devices::SensorSample r;
  r.sensor = s;
  r.sequence = sequence_[devices::sensor_index(s)]++;
  r.sample = v;
  r.temperature_c = temperature_c;
  SensorCounters& k = c(s);
  k.reconfigurations = v.counters.reconfigurations;
  const bool clipped = v.saturated();
  if (clipped) ++k.saturated;
  State& st = state_[devices::sensor_index(s)];
  st.has_sample = true;
  st.stalled = false;
  st.last_sample = clock_.now();
  if (clipped || (v.flags & kOverflow) != 0) {
    st.repeats = 0;
  } else if (v.raw == st.last_raw) {
    if (++st.repeats == kStuckRepeats) ++k.stuck;
  } else {
    st.repeats = 0;
  }
  st.last_raw = v.raw;
  if (ring_.try_push(r)) {
    ++k.samples;
  } else {
    ++k.dropped;
  }
}

Nanos Acquisition::made_at(SensorId s, Nanos read_time) {
  State& st = state_[devices::sensor_index(s)];
  // The chip made this sample after the last poll that found nothing and
  // before the read; it makes samples on a grid of its output period. Keep
  // the grid while it fits those bounds, move it to the nearest bound when
  // it does not (the same rule as fifo_anchor). Scheduling on the grid,
  // not on the read time, keeps a deferred read from delaying every poll
  // after it (which would let the phase drift until a sample is lost).
  Nanos made = read_time;
  if (st.grid_valid) {
    made = st.grid + st.period;
    if (made > read_time) made = read_time;
    if (made < st.last_empty_poll) made = st.last_empty_poll;
  }
  st.grid = made;
  st.grid_valid = true;
  return made;
}

void Acquisition::schedule_after_sample(SensorId s, Nanos made) {
  State& st = state_[devices::sensor_index(s)];
  // Start polling half a base period before the next sample is due: the
  // first poll is usually empty and gives a lower bound for the grid, the
  // next one finds the sample within a base period of its making.
  st.next_due = made + st.period - config_.base_period / 2;
}

Nanos Acquisition::fifo_anchor(Nanos status_time, size_t n, uint64_t overflows) {
  const Nanos period = state_[devices::sensor_index(SensorId::Accel)].period;
  // The newest entry was made in (status_time - period, status_time]: not
  // after FIFO_STATUS was read, and not a full period before it (or the
  // next one would have been in the FIFO too). The chip makes entries on a
  // grid of its output period, so the newest is also the last one stamped
  // plus n periods. The grid is kept while it stays inside those bounds and
  // moved to the nearest bound when it does not: it settles on the tightest
  // bound seen (a drain soon after an entry appeared), and late drains no
  // longer shift the stamps by their lateness. A FIFO overrun (entries
  // lost) or a first drain starts the grid again from the driver's stamp.
  Nanos newest = status_time;
  if (fifo_grid_valid_ && overflows == fifo_overflows_) {
    newest = fifo_last_ + period * static_cast<int64_t>(n);
    if (newest > status_time) newest = status_time;
    if (newest <= status_time - period) newest = status_time - period + Nanos(1);
  }
  fifo_grid_valid_ = config_.accel_fifo_grid;
  fifo_overflows_ = overflows;
  fifo_last_ = newest;
  return newest;
}

bool Acquisition::service_accel() {
  adxl345::Adxl345& a = *dev_.accel;
  SensorCounters& k = c(SensorId::Accel);
  ++k.polls;
  if (a.config().fifo_mode != adxl345::FifoMode::Bypass) {
    auto entries = a.drain_fifo();
    if (!entries) {
      note_error(SensorId::Accel, entries.error());
      return false;
    }
    if (entries->empty()) {
      empty_poll(SensorId::Accel);
      return false;
    }
    // The driver stamps the newest entry "now" (when FIFO_STATUS was read)
    // and the others one output period apart. "Now" is only an upper bound
    // of when the chip made it; refine it on the chip's own time grid.
    const Nanos newest = fifo_anchor(entries->back().t, entries->size(), entries->back().counters.overflows);
    const Nanos shift = newest - entries->back().t;
    for (VectorSample v : *entries) {
      v.t += shift;
      push(SensorId::Accel, v);
    }
    schedule_after_sample(SensorId::Accel, newest);
    return true;
  }
  auto ready = a.data_ready();
  if (!ready) {
    note_error(SensorId::Accel, ready.error());
    return false;
  }
  if (!*ready) {
    empty_poll(SensorId::Accel);
    return false;
  }
  auto v = a.read();
  if (!v) {
    if (v.error().kind == ErrorKind::NotReady) {
      empty_poll(SensorId::Accel);
    } else {
      note_error(SensorId::Accel, v.error());
    }
    return false;
  }
  push(SensorId::Accel, *v);
  schedule_after_sample(SensorId::Accel, v->t);
  return true;
}

bool Acquisition::service_gyro() {
  itg3200::Itg3200& g = *dev_.gyro;
  SensorCounters& k = c(SensorId::Gyro);
  ++k.polls;
  auto ready = g.data_ready();
  if (!ready) {
    note_error(SensorId::Gyro, ready.error());
    return false;
  }
  if (!*ready) {
    empty_poll(SensorId::Gyro);
    return false;
  }
  auto v = g.read();
  if (!v) {
    if (v.error().kind == ErrorKind::NotReady) {
      empty_poll(SensorId::Gyro);
    } else {
      note_error(SensorId::Gyro, v.error());
    }
    return false;
  }
  push(SensorId::Gyro, v->gyro, v->temperature_c);
  schedule_after_sample(SensorId::Gyro, made_at(SensorId::Gyro, v->gyro.t));
  return true;
}

bool Acquisition::service_mag() {
  SensorCounters& k = c(SensorId::Mag);
  ++k.polls;
  // Ready bit first, then the data: read() alone would also find "not
  // ready", but as an Error with a message (an allocation) on most polls.
  const auto poll = [&](auto& m) -> bool {
    auto ready = m.data_ready();
    if (!ready) {
      note_error(SensorId::Mag, ready.error());
      return false;
    }
    if (!*ready) {
      empty_poll(SensorId::Mag);
      return false;
    }
    // The magnetometer's re-check goes here, between RDY and the data read:
    // on the HMC5883L reading the mode register locks the data registers
    // until all six are read (DS p.16 Table 17), so a re-check anywhere else
    // would make the chip drop its next measurement. The read that follows
    // releases the lock; the next measurement is a full period away.
    if (config_.recheck_config) recheck(SensorId::Mag);
    auto v = m.read();
    if (!v) {
      // HMC5883L: the first set after a gain change is dropped as NotReady.
      if (v.error().kind == ErrorKind::NotReady) {
        empty_poll(SensorId::Mag);
      } else {
        note_error(SensorId::Mag, v.error());
      }
      return false;
    }
    push(SensorId::Mag, *v);
    schedule_after_sample(SensorId::Mag, made_at(SensorId::Mag, v->t));
    return true;
  };
  return dev_.hmc5883l != nullptr ? poll(*dev_.hmc5883l) : poll(*dev_.qmc5883l);
}

bool Acquisition::service(SensorId s) {
  State& st = state_[devices::sensor_index(s)];
  if (st.retry_pending) {
    st.retry_pending = false;
    ++c(s).retries;
  }
  switch (s) {
    case SensorId::Accel: return service_accel();
    case SensorId::Gyro: return service_gyro();
    case SensorId::Mag: return service_mag();
  }
  return false;
}

void Acquisition::recheck(SensorId s) {
  Status st;
  switch (s) {
    case SensorId::Accel: st = dev_.accel->check_next_config_register(); break;
    case SensorId::Gyro: st = dev_.gyro->check_next_config_register(); break;
    case SensorId::Mag:
      st = dev_.hmc5883l != nullptr ? dev_.hmc5883l->check_next_config_register()
                                    : dev_.qmc5883l->check_next_config_register();
      break;
  }
  ++c(s).config_checks;
  if (!st) note_error(s, st.error());
}

void Acquisition::cycle() {
  ++counters_.cycles;
  if (config_.schedule == Schedule::EveryCycle) {
    for (SensorId s : kSensors) {
      if (!state_[devices::sensor_index(s)].present) continue;
      poll_start_ = clock_.now();
      service(s);
      // (The magnetometer's re-check is part of its read: see service_mag.)
      if (config_.recheck_config && s != SensorId::Mag) recheck(s);
    }
    return;
  }

  const Nanos start = clock_.now();
  const Nanos budget = std::chrono::duration_cast<Nanos>(config_.base_period * config_.budget_fraction);
  // First come, first served: in the order the sensors fell due. A read
  // fills most of a cycle, and the reads needed per second (225 at 100 and
  // 125 Hz, plus the magnetometer's) are far fewer than the cycles (400),
  // so a due sensor waits at most a cycle or two, well inside the 8 ms a
  // gyroscope sample lasts.
  std::array<SensorId, kSensorCount> order = kSensors;
  std::sort(order.begin(), order.end(), [this](SensorId a, SensorId b) {
    return state_[devices::sensor_index(a)].next_due < state_[devices::sensor_index(b)].next_due;
  });
  bool attempted = false;  // a sensor was polled in this cycle
  bool got_data = false;
  for (SensorId s : order) {
    State& st = state_[devices::sensor_index(s)];
    if (!st.present) continue;
    const Nanos now = clock_.now();
    if (now < st.next_due) continue;
    // The first due sensor always runs; another only if what its last read
    // cost still fits in the budget. Nothing starves: a deferred sensor
    // keeps its due time and heads the next cycle (an empty poll moves a
    // sensor's due time to the next cycle, so a chip that is not ready yet
    // never holds the head).
    if (attempted && (now - start) + st.last_cost > budget) {
      ++counters_.deferred;
      continue;
    }
    attempted = true;
    poll_start_ = now;
    if (service(s)) {
      st.last_cost = clock_.now() - now;
      got_data = true;
    }
  }
  if (!config_.recheck_config) return;
  // One configuration register of the accelerometer or the gyroscope (the
  // magnetometer's is re-checked with its reads, see service_mag) in a
  // cycle that read nothing, or read little enough to leave room.
  if (got_data && clock_.now() - start >= budget / 2) return;
  for (size_t i = 0; i < 2; ++i) {
    const SensorId s = next_recheck_ == 0 ? SensorId::Accel : SensorId::Gyro;
    next_recheck_ = 1 - next_recheck_;
    if (state_[devices::sensor_index(s)].present) {
      recheck(s);
      break;
    }
  }
}

void Acquisition::finalise() {
  if (dev_.accel != nullptr && dev_.accel->config().fifo_mode != adxl345::FifoMode::Bypass) service_accel();
}

}  // namespace imulab::runtime
