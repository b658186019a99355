#include "serve/stream.hpp"

#include <algorithm>
#include <thread>

namespace imulab::serve {

FrameBuilder::FrameBuilder(processing::Processor processor, std::string filter, std::size_t max_per_sensor)
    : processor_(std::move(processor)), filter_(std::move(filter)), max_per_sensor_(max_per_sensor) {}

namespace {
template <class V, class A>
void append_bounded(V& v, const A& a, std::size_t max) {
  if (v.size() >= max) v.erase(v.begin());
  v.push_back(a);
}
}  // namespace

void FrameBuilder::feed(const devices::SensorSample& s) {
  const std::size_t i = devices::sensor_index(s.sensor);
  SensorHealth& h = health_[i];
  ++h.samples;
  if (last_sequence_[i] && s.sequence > *last_sequence_[i] + 1) h.gaps += s.sequence - *last_sequence_[i] - 1;
  last_sequence_[i] = s.sequence;
  if (s.sample.saturated()) ++h.saturated;
  h.device = s.sample.counters;
  const Status st = processor_.feed(s);
  if (!st) ++h.processing_errors;
  const processing::Estimate& e = processor_.estimate();
  batch_.estimate = e;
  if (!st) return;
  const double t = to_seconds(s.sample.t);
  switch (s.sensor) {
    case devices::SensorId::Accel:
      if (e.accel_mps2)
        append_bounded(batch_.accel, std::array<double, 4>{t, e.accel_mps2->x(), e.accel_mps2->y(), e.accel_mps2->z()},
                       max_per_sensor_);
      break;
    case devices::SensorId::Gyro:
      if (e.gyro_rad_s)
        append_bounded(batch_.gyro, std::array<double, 4>{t, e.gyro_rad_s->x(), e.gyro_rad_s->y(), e.gyro_rad_s->z()},
                       max_per_sensor_);
      break;
    case devices::SensorId::Mag:
      if (e.mag_uT)
        append_bounded(batch_.mag,
                       std::array<double, 7>{t, e.mag_uT->x(), e.mag_uT->y(), e.mag_uT->z(), s.sample.value.x(),
                                             s.sample.value.y(), s.sample.value.z()},
                       max_per_sensor_);
      break;
  }
}

std::string FrameBuilder::take_frame() {
  std::string f = frame_json(++seq_, batch_, processor_.options().method, filter_);
  clear_batch();
  return f;
}

void FrameBuilder::clear_batch() {
  batch_.accel.clear();
  batch_.gyro.clear();
  batch_.mag.clear();
}

void FrameBuilder::restart(processing::Processor processor) {
  processor_ = std::move(processor);
  clear_batch();
  batch_.estimate.reset();
  last_sequence_ = {};
}

LoopHealth::LoopHealth(Nanos period) : period_(period), bin_width_(std::max<Nanos>(period / 50, Nanos(1'000))) {}

void LoopHealth::record(const runtime::CycleInfo& c, Nanos cycle_end) {
  const Nanos late = std::max(c.lateness(), Nanos(0));
  const auto bin = std::min<std::size_t>(static_cast<std::size_t>(late / bin_width_), kBins);
  bins_[bin].fetch_add(1, std::memory_order_relaxed);
  cycles_.fetch_add(1, std::memory_order_relaxed);
  if (cycle_end > c.deadline + period_) overruns_.fetch_add(1, std::memory_order_relaxed);
  if (last_index_ != 0 && c.index > last_index_ + 1)
    skipped_.fetch_add(c.index - last_index_ - 1, std::memory_order_relaxed);
  last_index_ = c.index;
  if (late.count() > max_lateness_ns_.load(std::memory_order_relaxed))
    max_lateness_ns_.store(late.count(), std::memory_order_relaxed);
}

LoopHealthSnapshot LoopHealth::snapshot() const {
  LoopHealthSnapshot s;
  s.period = period_;
  s.bin_width = bin_width_;
  s.lateness_bins.reserve(kBins + 1);
  for (const auto& b : bins_) s.lateness_bins.push_back(b.load(std::memory_order_relaxed));
  s.cycles = cycles_.load(std::memory_order_relaxed);
  s.overruns = overruns_.load(std::memory_order_relaxed);
  s.skipped_periods = skipped_.load(std::memory_order_relaxed);
  s.max_lateness = Nanos(max_lateness_ns_.load(std::memory_order_relaxed));
  return s;
}

Result<LiveResult> run_live(Clock& clock, runtime::AcquisitionDevices devices, processing::Processor processor,
                            const std::string& filter, const LiveOptions& o,
                            const std::function<void(std::string)>& publish,
                            const std::function<ServerCounts()>& server_counts) {
  runtime::SampleRing ring(o.ring_capacity);
  runtime::Acquisition acquisition(devices, clock, ring, o.acquisition);
  LoopHealth loop_health(o.acquisition.base_period);
  runtime::ExecutorConfig ec;
  ec.period = o.acquisition.base_period;
  ec.duration = o.duration;
  ec.realtime = o.realtime;
  runtime::FunctionTask task([&] { return acquisition.initialise(); },
                             [&](const runtime::CycleInfo& c) {
                               acquisition.cycle();
                               loop_health.record(c, clock.now());
                               return runtime::CycleAction::Continue;
                             },
                             [&] { acquisition.finalise(); });

  // The consumer: processes every sample, publishes on the clock's time.
  // Frames go out on a wall-clock schedule even when no sample came (the
  // page then sees the stream is alive but still).
  FrameBuilder builder(std::move(processor), filter);
  std::atomic<bool> stop{false};
  uint64_t frames = 0;
  std::thread consumer([&] {
    Nanos next_frame = clock.now() + o.frame_period;
    Nanos next_health = clock.now() + o.health_period;
    devices::SensorSample s;
    for (;;) {
      const bool stopping = stop.load(std::memory_order_acquire);
      while (ring.try_pop(s)) builder.feed(s);
      const Nanos now = clock.now();
      if (now >= next_frame || stopping) {
        if (!builder.empty()) {
          publish(builder.take_frame());
          ++frames;
        }
        next_frame = std::max(next_frame + o.frame_period, now);
      }
      if (now >= next_health || stopping) {
        publish(health_json(builder.health(), loop_health.snapshot(), server_counts ? server_counts() : ServerCounts{}));
        next_health = std::max(next_health + o.health_period, now);
      }
      if (stopping) break;
      std::this_thread::sleep_for(std::chrono::microseconds(500));
    }
  });
  runtime::PeriodicExecutor executor(clock, ec);
  auto summary = executor.run(task);
  stop.store(true, std::memory_order_release);
  consumer.join();
  if (!summary) return summary.error();
  LiveResult r;
  r.loop = *summary;
  r.counters = acquisition.counters();
  r.health = builder.health();
  r.frames = frames;
  return r;
}

}  // namespace imulab::serve
