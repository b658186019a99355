// From samples to frames: every sample goes through the one Processor
// (src/processing: calibration, angles, the fused orientation), exactly as
// `imulab run` processes it; a FrameBuilder collects the calibrated values
// and the estimate until the next frame is taken, and keeps each sensor's
// health.
#pragma once

#include <array>
#include <atomic>
#include <functional>
#include <optional>
#include <string>

#include "core/result.hpp"
#include "core/time.hpp"
#include "processing/processor.hpp"
#include "runtime/acquisition.hpp"
#include "runtime/periodic_executor.hpp"
#include "serve/protocol.hpp"

namespace imulab::serve {

class FrameBuilder {
 public:
  // `max_per_sensor` bounds a frame (a replay at high speed): older samples
  // of a batch beyond it are left out of the frame (they are processed all
  // the same).
  FrameBuilder(processing::Processor processor, std::string filter, std::size_t max_per_sensor = 4096);
  void feed(const devices::SensorSample& s);
  bool empty() const { return !batch_.estimate; }
  // The frame of everything fed since the last one (an empty batch gives
  // the estimate alone), then a new batch.
  std::string take_frame();
  // Back to the start (a replay seeking backwards): a new processor, health kept.
  void restart(processing::Processor processor);
  // Leaves the batch empty (samples fed while seeking are not sent).
  void clear_batch();
  const std::array<SensorHealth, devices::kSensorCount>& health() const { return health_; }
  const processing::Processor& processor() const { return processor_; }

 private:
  processing::Processor processor_;
  std::string filter_;
  std::size_t max_per_sensor_;
  FrameBatch batch_;
  uint64_t seq_ = 0;
  std::array<SensorHealth, devices::kSensorCount> health_{};
  std::array<std::optional<uint64_t>, devices::kSensorCount> last_sequence_{};
};

// The loop's timing, recorded by the periodic task as it runs and read by
// any thread (atomics, fixed size: the cycle allocates nothing).
class LoopHealth {
 public:
  static constexpr std::size_t kBins = 50;
  explicit LoopHealth(Nanos period);
  // After each cycle: its wake-up lateness, and whether it ended after the
  // next deadline (an overrun, as runtime::PeriodicExecutor counts it).
  void record(const runtime::CycleInfo& c, Nanos cycle_end);
  LoopHealthSnapshot snapshot() const;

 private:
  Nanos period_;
  Nanos bin_width_;
  std::array<std::atomic<uint64_t>, kBins + 1> bins_{};
  std::atomic<uint64_t> cycles_{0}, overruns_{0}, skipped_{0};
  std::atomic<int64_t> max_lateness_ns_{0};
  uint64_t last_index_ = 0;  // periodic thread only
};

struct LiveOptions {
  runtime::AcquisitionConfig acquisition;
  Nanos frame_period{20'000'000};   // 50 frames a second: below the 50 ms latency goal with room
  Nanos health_period{500'000'000};
  std::optional<Nanos> duration;    // none: until Ctrl-C (runtime::stop_requested)
  runtime::RealtimeRequest realtime;
  std::size_t ring_capacity = 1 << 14;
};

struct LiveResult {
  runtime::LoopSummary loop;
  runtime::AcquisitionCounters counters;
  std::array<SensorHealth, devices::kSensorCount> health{};
  uint64_t frames = 0;
};

// The acquisition loop of `imulab run` (runtime::Acquisition under
// runtime::PeriodicExecutor on `clock`, into an SPSC ring) with a consumer
// thread that processes every sample and calls `publish` with a frame every
// frame_period and a health message every health_period (clock time). The
// periodic task only reads the chips and pushes into the ring: a slow
// publisher or client never delays it. `server_counts` is asked for the
// health message.
Result<LiveResult> run_live(Clock& clock, runtime::AcquisitionDevices devices, processing::Processor processor,
                            const std::string& filter, const LiveOptions& options,
                            const std::function<void(std::string)>& publish,
                            const std::function<ServerCounts()>& server_counts);

}  // namespace imulab::serve
