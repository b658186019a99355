#include "runtime/periodic_executor.hpp"

#include <algorithm>
#include <cstdio>
#include <limits>

#include "runtime/stop_signal.hpp"

namespace imulab::runtime {

const char* to_string(StopReason r) {
  switch (r) {
    case StopReason::Duration: return "duration elapsed";
    case StopReason::MaxCycles: return "cycle count reached";
    case StopReason::Signal: return "signal";
    case StopReason::Requested: return "stop requested";
    case StopReason::Task: return "the periodic task asked to stop";
  }
  return "?";
}

PeriodicExecutor::PeriodicExecutor(Clock& clock, ExecutorConfig config, RealtimeOs* os)
    : clock_(clock),
      config_(std::move(config)),
      os_(os != nullptr ? os : &linux_realtime_os()),
      lateness_(config_.lateness_histogram),
      cost_(config_.cost_histogram) {}

std::optional<StopReason> PeriodicExecutor::external_stop() const {
  if (stop_.load(std::memory_order_acquire)) return StopReason::Requested;
  if (config_.stop_on_signal && stop_requested()) return StopReason::Signal;
  return std::nullopt;
}

Result<LoopSummary> PeriodicExecutor::run(PeriodicTask& task) {
  const Nanos period = config_.period;
  if (period <= Nanos(0)) return make_error(ErrorKind::InvalidArgument, "the period must be > 0 s");
  if (config_.duration && *config_.duration < Nanos(0))
    return make_error(ErrorKind::InvalidArgument, "the duration must be >= 0 s");
  IMULAB_TRY(validate(config_.realtime));
  lateness_.reset();
  cost_.reset();

  IMULAB_TRY(task.initialise());

  LoopSummary s;
  s.period = period;
  std::optional<RealtimeSession> realtime;
  if (config_.realtime.any()) {
    auto applied = RealtimeSession::apply(config_.realtime, *os_);
    if (!applied) {  // validated above: cannot happen, but never run half-configured
      task.finalise();
      return std::move(applied.error());
    }
    realtime.emplace(std::move(applied).value());
    s.realtime = realtime->outcome();
    if (config_.on_realtime) config_.on_realtime(s.realtime);
  }

  // --- the loop: nothing below allocates until it ends ---
  const Nanos start = clock_.now();
  // The last cycle index due within the duration (deadline <= start + duration).
  // (No duration: no last index; UINT64_MAX stands for that.)
  const uint64_t last_index =
      config_.duration ? static_cast<uint64_t>(*config_.duration / period) : std::numeric_limits<uint64_t>::max();
  uint64_t k = 1;
  Nanos last_end = start;
  StopReason reason = StopReason::Duration;
  for (;;) {
    if (auto r = external_stop()) {
      reason = *r;
      break;
    }
    if (config_.max_cycles && s.cycles >= *config_.max_cycles) {
      reason = StopReason::MaxCycles;
      break;
    }
    if (k > last_index) {
      reason = StopReason::Duration;
      break;
    }
    const Nanos deadline = start + period * static_cast<int64_t>(k);
    clock_.sleep_until(deadline);
    const Nanos wake = clock_.now();
    // A signal during the sleep: stop before doing another period's work.
    if (auto r = external_stop()) {
      reason = *r;
      break;
    }
    lateness_.add(wake - deadline);
    const CycleAction action = task.periodic(CycleInfo{k, deadline, wake});
    const Nanos done = clock_.now();
    cost_.add(done - wake);
    ++s.cycles;
    last_end = done;
    if (action == CycleAction::Stop) {
      reason = StopReason::Task;
      break;
    }
    // The next deadline is k + 1 unless that one has already passed; then
    // the first one at or after `done`, and every one in between is skipped.
    uint64_t next = k + 1;
    const Nanos since_start = done - start;
    if (since_start > period * static_cast<int64_t>(next)) {
      const auto first_not_passed =
          static_cast<uint64_t>((since_start.count() + period.count() - 1) / period.count());
      // Deadlines after the end of the duration were never due: not skipped.
      const uint64_t counted_until = config_.duration ? std::min(first_not_passed, last_index + 1) : first_not_passed;
      const uint64_t skipped = counted_until > next ? counted_until - next : 0;
      ++s.overruns;
      s.skipped_periods += skipped;
      s.max_skipped_in_a_row = std::max(s.max_skipped_in_a_row, skipped);
      next = first_not_passed;
    }
    if (config_.live != nullptr) {
      config_.live->cycles.store(s.cycles, std::memory_order_relaxed);
      config_.live->overruns.store(s.overruns, std::memory_order_relaxed);
      config_.live->skipped_periods.store(s.skipped_periods, std::memory_order_relaxed);
    }
    k = next;
  }
  // --- end of the loop ---

  s.elapsed = last_end - start;
  s.stop_reason = reason;
  if (reason == StopReason::Signal) s.stop_signal = stop_signal();
  if (realtime) {
    for (auto& w : realtime->restore()) s.realtime.warnings.push_back(std::move(w));
  }
  task.finalise();
  stop_.store(false, std::memory_order_release);

  s.lateness = lateness_.summary();
  s.cost = cost_.summary();
  s.histogram_bin_width = lateness_.bin_width();
  s.lateness_histogram.assign(lateness_.bins().begin(), lateness_.bins().end());
  s.lateness_overflow = lateness_.overflow();
  return s;
}

namespace {

double us(Nanos d) { return static_cast<double>(d.count()) * 1e-3; }

std::string line(const char* what, const DurationSummary& d) {
  char buf[200];
  std::snprintf(buf, sizeof buf, "%s (us): min %.1f  mean %.1f  p50 %.1f  p99 %.1f  max %.1f  (%llu cycles)\n",
                what, us(d.min), us(d.mean), us(d.p50), us(d.p99), us(d.max),
                static_cast<unsigned long long>(d.count));
  return buf;
}

}  // namespace

std::string to_text(const LoopSummary& s) {
  std::string out;
  char buf[240];
  std::snprintf(buf, sizeof buf, "loop: period %.3f ms, %llu cycles in %.3f s, stopped: %s", us(s.period) * 1e-3,
                static_cast<unsigned long long>(s.cycles), to_seconds(s.elapsed), to_string(s.stop_reason));
  out += buf;
  if (s.stop_signal != 0) {
    std::snprintf(buf, sizeof buf, " (signal %d)", s.stop_signal);
    out += buf;
  }
  out += "\n";
  out += line("wake-up lateness", s.lateness);
  out += line("cycle cost", s.cost);
  std::snprintf(buf, sizeof buf, "overruns %llu, skipped periods %llu (at most %llu in a row)\n",
                static_cast<unsigned long long>(s.overruns), static_cast<unsigned long long>(s.skipped_periods),
                static_cast<unsigned long long>(s.max_skipped_in_a_row));
  out += buf;
  std::snprintf(buf, sizeof buf, "real-time: SCHED_FIFO %s, memory locked %s, CPU affinity %s\n",
                s.realtime.fifo ? "yes" : "no", s.realtime.memory_locked ? "yes" : "no",
                s.realtime.affinity ? "yes" : "no");
  out += buf;
  // The histogram as cyclictest prints it: one line per non-empty bin.
  std::snprintf(buf, sizeof buf, "lateness histogram (bin %.1f us: count):", us(s.histogram_bin_width));
  out += buf;
  for (size_t i = 0; i < s.lateness_histogram.size(); ++i) {
    if (s.lateness_histogram[i] == 0) continue;
    std::snprintf(buf, sizeof buf, " %.0f:%llu", us(s.histogram_bin_width) * static_cast<double>(i),
                  static_cast<unsigned long long>(s.lateness_histogram[i]));
    out += buf;
  }
  std::snprintf(buf, sizeof buf, " overflow:%llu\n", static_cast<unsigned long long>(s.lateness_overflow));
  out += buf;
  for (const auto& w : s.realtime.warnings) out += "warning: " + w + "\n";
  return out;
}

}  // namespace imulab::runtime
