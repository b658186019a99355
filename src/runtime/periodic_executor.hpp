// The thesis's real-time task structure (SPEC §1): initialise once, then
// the periodic function every period, then finalise once when the run
// stops — at the end of the duration, after a number of cycles, when the
// task or another thread asks, or on SIGINT/SIGTERM.
//
// Deadlines are absolute, as in cyclictest: cycle k (k = 1, 2, ...) is due
// at start + k·period on the injected clock (MonotonicClock sleeps with
// clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME); VirtualClock jumps), so
// wake-up latency never accumulates into drift. A cycle that ends after the
// next deadline is an overrun; every deadline already in the past is a
// skipped period, counted, and the loop resumes at the first deadline not
// yet passed — never a burst of catch-up cycles, never silently absorbed.
//
// Per cycle the executor measures the wake-up lateness (time at wake-up −
// deadline) and the cost of the periodic function (its duration on the
// clock). The loop itself allocates nothing: the statistics are
// preallocated histograms.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/result.hpp"
#include "core/time.hpp"
#include "runtime/duration_stats.hpp"
#include "runtime/realtime.hpp"

namespace imulab::runtime {

struct CycleInfo {
  uint64_t index = 0;  // 1 for the first cycle; deadline = start + index · period
  Nanos deadline{0};
  Nanos wake{0};       // clock time at wake-up
  Nanos lateness() const { return wake - deadline; }
};

enum class CycleAction { Continue, Stop };

class PeriodicTask {
 public:
  virtual ~PeriodicTask() = default;
  // Once, before the first period. On an error the run ends there and
  // finalise() is not called (initialise cleans up after itself).
  virtual Status initialise() = 0;
  // Every period; must not allocate, block or do I/O other than the bus.
  virtual CycleAction periodic(const CycleInfo& cycle) = 0;
  // Once, after the last cycle, whatever ended the run.
  virtual void finalise() = 0;
};

// A task from three callables (any may be empty).
class FunctionTask final : public PeriodicTask {
 public:
  FunctionTask(std::function<Status()> initialise, std::function<CycleAction(const CycleInfo&)> periodic,
               std::function<void()> finalise)
      : init_(std::move(initialise)), periodic_(std::move(periodic)), fini_(std::move(finalise)) {}
  Status initialise() override { return init_ ? init_() : Status{}; }
  CycleAction periodic(const CycleInfo& c) override { return periodic_ ? periodic_(c) : CycleAction::Continue; }
  void finalise() override {
    if (fini_) fini_();
  }

 private:
  std::function<Status()> init_;
  std::function<CycleAction(const CycleInfo&)> periodic_;
  std::function<void()> fini_;
};

enum class StopReason {
  Duration,   // the configured duration elapsed
  MaxCycles,  // the configured number of cycles ran
  Signal,     // SIGINT/SIGTERM (or runtime::request_stop()) set the process-wide flag
  Requested,  // PeriodicExecutor::request_stop()
  Task,       // the periodic function returned CycleAction::Stop
};
const char* to_string(StopReason r);

// Counters of a run in progress, readable from any thread while it runs
// (relaxed atomics, stored after every cycle; no allocation): what a health
// stream reports live. At the end they equal the LoopSummary's.
struct LiveLoopCounts {
  std::atomic<uint64_t> cycles{0};
  std::atomic<uint64_t> overruns{0};
  std::atomic<uint64_t> skipped_periods{0};
};

struct ExecutorConfig {
  Nanos period{100'000'000};          // the thesis's 0.1 s
  std::optional<Nanos> duration;      // run the cycles due within this time after the start
  std::optional<uint64_t> max_cycles;
  bool stop_on_signal = true;         // honour runtime::stop_requested()
  RealtimeRequest realtime;           // applied after initialise, restored before finalise
  // Wake-up lateness at cyclictest's 1 µs resolution up to 10 ms (a desktop
  // kernel under load reaches milliseconds); cycle cost at 10 µs up to 100 ms
  // (one I2C register read at 100 kHz is ~0.4 ms, a cycle of the multi-rate
  // loop up to ~2.5 ms). Beyond the range a percentile is only bounded by max.
  HistogramConfig lateness_histogram{Nanos(1'000), 10'000};
  HistogramConfig cost_histogram{Nanos(10'000), 10'000};
  LiveLoopCounts* live = nullptr;     // optional, updated after every cycle
  // Called once, on the loop's thread, right after `realtime` was applied
  // and before the first cycle, with what was granted: a program that runs
  // until stopped (a service) can say so at the start rather than in the
  // end summary. Not called when nothing was requested.
  std::function<void(const RealtimeOutcome&)> on_realtime;
};

// Everything a run reports, plain data (text: to_text; JSON: to_json in
// summary_json.hpp).
struct LoopSummary {
  Nanos period{0};
  uint64_t cycles = 0;
  uint64_t overruns = 0;         // cycles that ended after the next deadline
  uint64_t skipped_periods = 0;  // deadlines that passed without a cycle
  uint64_t max_skipped_in_a_row = 0;
  Nanos elapsed{0};              // first deadline's start .. end of the last cycle
  StopReason stop_reason = StopReason::Duration;
  int stop_signal = 0;           // the signal number when stop_reason == Signal and a signal asked
  DurationSummary lateness;      // wake-up − deadline
  DurationSummary cost;          // periodic function's duration
  Nanos histogram_bin_width{0};
  std::vector<uint64_t> lateness_histogram;  // bin i: [i w, (i + 1) w)
  uint64_t lateness_overflow = 0;
  RealtimeOutcome realtime;      // what was granted, and the warnings (one line each)
};

// A cyclictest-like block of text, one fact per line.
std::string to_text(const LoopSummary& s);

class PeriodicExecutor {
 public:
  // `os` serves the real-time requests (default: the Linux calls).
  PeriodicExecutor(Clock& clock, ExecutorConfig config, RealtimeOs* os = nullptr);

  // initialise, the loop, finalise. An error when the configuration is
  // invalid (period <= 0, bad real-time request) or initialise failed.
  Result<LoopSummary> run(PeriodicTask& task);

  // Thread-safe: the loop ends at the next check (before or after a sleep).
  void request_stop() { stop_.store(true, std::memory_order_release); }

  const ExecutorConfig& config() const { return config_; }
  // Live only from the thread that runs the loop (the periodic function);
  // complete after run() returns.
  const DurationStats& lateness() const { return lateness_; }
  const DurationStats& cost() const { return cost_; }

 private:
  // Why to stop now, if anything asks.
  std::optional<StopReason> external_stop() const;

  Clock& clock_;
  ExecutorConfig config_;
  RealtimeOs* os_;
  DurationStats lateness_;
  DurationStats cost_;
  std::atomic<bool> stop_{false};
};

}  // namespace imulab::runtime
