// The periodic executor on an injected clock: lifecycle order, absolute
// deadlines, overruns and the skip policy, statistics against scripted
// lateness, stops (duration, cycles, task, request, SIGINT/SIGTERM).
#include <gtest/gtest.h>

#include <csignal>
#include <numeric>
#include <string>
#include <thread>
#include <vector>
#include <unistd.h>

#include "runtime/periodic_executor.hpp"
#include "runtime/stop_signal.hpp"
#include "runtime/summary_json.hpp"

using namespace imulab;
using namespace imulab::runtime;
using namespace std::chrono_literals;

namespace {

constexpr Nanos ms(int64_t v) { return Nanos(v * 1'000'000); }
constexpr Nanos us(int64_t v) { return Nanos(v * 1'000); }

// What happened, in order: "init", "p<k>@<deadline ms>", "fini".
struct Journal {
  std::vector<std::string> events;
  std::vector<CycleInfo> cycles;
};

FunctionTask journal_task(Journal& j, std::function<CycleAction(const CycleInfo&)> body = {}) {
  return FunctionTask(
      [&j] {
        j.events.push_back("init");
        return Status{};
      },
      [&j, body](const CycleInfo& c) {
        j.events.push_back("p" + std::to_string(c.index));
        j.cycles.push_back(c);
        return body ? body(c) : CycleAction::Continue;
      },
      [&j] { j.events.push_back("fini"); });
}

// A clock that wakes `late(k)` after the k-th deadline (k from 1): scripted
// wake-up latency, the known truth for the statistics.
class LateClock final : public Clock {
 public:
  explicit LateClock(std::function<Nanos(int)> late) : late_(std::move(late)) {}
  Nanos now() const override { return now_; }
  void sleep_until(Nanos deadline) override {
    ++wakes_;
    now_ = std::max(now_, deadline + late_(wakes_));
  }
  void spend(Nanos d) override { now_ += d; }

 private:
  std::function<Nanos(int)> late_;
  Nanos now_{0};
  int wakes_ = 0;
};

class ExecutorTest : public ::testing::Test {
 protected:
  void SetUp() override { clear_stop_request(); }
  void TearDown() override { clear_stop_request(); }
};

}  // namespace

TEST_F(ExecutorTest, LifecycleInitialiseOnceThenEveryPeriodThenFinaliseOnce) {
  VirtualClock clock(ms(5000));  // a start that is not zero: deadlines are start + k·period
  ExecutorConfig cfg;
  cfg.period = ms(100);
  cfg.duration = from_seconds(1.0);
  PeriodicExecutor ex(clock, cfg);
  Journal j;
  auto task = journal_task(j);
  auto r = ex.run(task);
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  const std::vector<std::string> expected{"init", "p1", "p2", "p3", "p4", "p5", "p6",
                                          "p7",   "p8", "p9", "p10", "fini"};
  EXPECT_EQ(j.events, expected);
  for (size_t i = 0; i < j.cycles.size(); ++i) {
    EXPECT_EQ(j.cycles[i].deadline, ms(5000) + ms(100) * static_cast<int64_t>(i + 1));
    EXPECT_EQ(j.cycles[i].lateness(), Nanos(0));
  }
  EXPECT_EQ(r->cycles, 10u);
  EXPECT_EQ(r->stop_reason, StopReason::Duration);
  EXPECT_EQ(r->overruns, 0u);
  EXPECT_EQ(r->skipped_periods, 0u);
  EXPECT_EQ(r->elapsed, ms(1000));
  EXPECT_EQ(r->lateness.max, Nanos(0));
}

TEST_F(ExecutorTest, AbsoluteDeadlinesDoNotDriftWithTheCostOfTheWork) {
  VirtualClock clock;
  ExecutorConfig cfg;
  cfg.period = ms(10);
  cfg.max_cycles = 50;
  PeriodicExecutor ex(clock, cfg);
  Journal j;
  auto task = journal_task(j, [&](const CycleInfo&) {
    clock.spend(ms(7));  // 70 % of the period, every cycle
    return CycleAction::Continue;
  });
  auto r = ex.run(task);
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(j.cycles.size(), 50u);
  // A relative sleep would put cycle 50 at 50 × 17 ms; absolute deadlines keep it at 500 ms.
  EXPECT_EQ(j.cycles.back().deadline, ms(500));
  EXPECT_EQ(j.cycles.back().wake, ms(500));
  EXPECT_EQ(r->stop_reason, StopReason::MaxCycles);
  EXPECT_EQ(r->overruns, 0u);
  EXPECT_EQ(r->cost.min, ms(7));
  EXPECT_EQ(r->cost.max, ms(7));
  EXPECT_EQ(r->cost.mean, ms(7));
}

TEST_F(ExecutorTest, AnOverrunSkipsThePassedDeadlinesAndCountsThemNoCatchUpBurst) {
  VirtualClock clock;
  ExecutorConfig cfg;
  cfg.period = ms(10);
  cfg.max_cycles = 6;
  PeriodicExecutor ex(clock, cfg);
  Journal j;
  auto task = journal_task(j, [&](const CycleInfo& c) {
    if (c.index == 3) clock.spend(ms(25));  // woke at 30 ms, ends at 55: deadlines 40 and 50 have passed
    if (c.index == 7) clock.spend(ms(10));  // ends exactly at the next deadline (80): not an overrun
    return CycleAction::Continue;
  });
  auto r = ex.run(task);
  ASSERT_TRUE(r.ok());
  std::vector<uint64_t> indices;
  for (const auto& c : j.cycles) indices.push_back(c.index);
  EXPECT_EQ(indices, (std::vector<uint64_t>{1, 2, 3, 6, 7, 8}));
  EXPECT_EQ(j.cycles[3].deadline, ms(60));
  EXPECT_EQ(j.cycles[3].lateness(), Nanos(0));  // the next cycle waits for its own deadline
  EXPECT_EQ(j.cycles[5].deadline, ms(80));
  EXPECT_EQ(r->overruns, 1u);
  EXPECT_EQ(r->skipped_periods, 2u);
  EXPECT_EQ(r->max_skipped_in_a_row, 2u);
  EXPECT_EQ(r->cost.max, ms(25));
}

// ExecutorConfig::live: read while the loop runs (here from the task, the
// loop's thread; the MQTT health reads it from another), it counts the
// cycles done so far and the overrun as soon as the cycle that overran ends;
// at the end it equals the summary.
TEST_F(ExecutorTest, LiveCountsFollowTheRunAndEndEqualToTheSummary) {
  VirtualClock clock;
  LiveLoopCounts live;
  ExecutorConfig cfg;
  cfg.period = ms(10);
  cfg.max_cycles = 6;
  cfg.live = &live;
  PeriodicExecutor ex(clock, cfg);
  Journal j;
  std::vector<uint64_t> seen_cycles, seen_overruns;
  auto task = journal_task(j, [&](const CycleInfo& c) {
    seen_cycles.push_back(live.cycles.load());
    seen_overruns.push_back(live.overruns.load());
    if (c.index == 3) clock.spend(ms(25));  // deadlines 40 and 50 pass
    return CycleAction::Continue;
  });
  auto r = ex.run(task);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(seen_cycles, (std::vector<uint64_t>{0, 1, 2, 3, 4, 5}));
  EXPECT_EQ(seen_overruns, (std::vector<uint64_t>{0, 0, 0, 1, 1, 1}));
  EXPECT_EQ(live.cycles.load(), r->cycles);
  EXPECT_EQ(live.overruns.load(), r->overruns);
  EXPECT_EQ(live.skipped_periods.load(), r->skipped_periods);
  EXPECT_EQ(live.skipped_periods.load(), 2u);
}

TEST_F(ExecutorTest, ALateWakeUpPastTheNextDeadlineIsAnOverrunToo) {
  // Woken 15 ms late on cycle 2 (a preempted thread): deadline 3 passed before the work began.
  LateClock clock([](int k) { return k == 2 ? ms(15) : Nanos(0); });
  ExecutorConfig cfg;
  cfg.period = ms(10);
  cfg.max_cycles = 4;
  PeriodicExecutor ex(clock, cfg);
  Journal j;
  auto task = journal_task(j);
  auto r = ex.run(task);
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(j.cycles.size(), 4u);
  EXPECT_EQ(j.cycles[1].lateness(), ms(15));
  EXPECT_EQ(j.cycles[2].index, 4u);
  EXPECT_EQ(r->overruns, 1u);
  EXPECT_EQ(r->skipped_periods, 1u);
  EXPECT_EQ(r->lateness.max, ms(15));
}

TEST_F(ExecutorTest, SkippedPeriodsBeyondTheDurationAreNotCounted) {
  VirtualClock clock;
  ExecutorConfig cfg;
  cfg.period = ms(100);
  cfg.duration = ms(1000);
  PeriodicExecutor ex(clock, cfg);
  Journal j;
  auto task = journal_task(j, [&](const CycleInfo& c) {
    if (c.index == 9) clock.spend(ms(350));  // 0.9 s → 1.25 s: deadline 1.0 s is skipped, 1.1 and 1.2 were never due
    return CycleAction::Continue;
  });
  auto r = ex.run(task);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->cycles, 9u);
  EXPECT_EQ(r->overruns, 1u);
  EXPECT_EQ(r->skipped_periods, 1u);
  EXPECT_EQ(r->stop_reason, StopReason::Duration);
}

TEST_F(ExecutorTest, LatenessStatisticsAndHistogramFromScriptedWakeUps) {
  // Cycle k wakes (k - 1) µs + 0.5 µs late: 0.5, 1.5, ..., 99.5 µs.
  LateClock clock([](int k) { return us(k - 1) + Nanos(500); });
  ExecutorConfig cfg;
  cfg.period = ms(1);
  cfg.max_cycles = 100;
  cfg.lateness_histogram = {us(1), 1000};
  PeriodicExecutor ex(clock, cfg);
  FunctionTask task({}, {}, {});
  auto r = ex.run(task);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->lateness.count, 100u);
  EXPECT_EQ(r->lateness.min, Nanos(500));
  EXPECT_EQ(r->lateness.max, Nanos(99'500));
  EXPECT_EQ(r->lateness.mean, Nanos(50'000));
  // Percentiles at the histogram's 1 µs resolution: the upper edge of the bin.
  EXPECT_EQ(r->lateness.p50, us(50));  // rank 50: 49.5 µs, bin [49, 50)
  EXPECT_EQ(r->lateness.p99, us(99));  // rank 99: 98.5 µs, bin [98, 99)
  ASSERT_EQ(r->lateness_histogram.size(), 1000u);
  for (size_t i = 0; i < 100; ++i) EXPECT_EQ(r->lateness_histogram[i], 1u) << i;
  for (size_t i = 100; i < 1000; ++i) EXPECT_EQ(r->lateness_histogram[i], 0u) << i;
  EXPECT_EQ(r->lateness_overflow, 0u);
  EXPECT_EQ(r->histogram_bin_width, us(1));
}

TEST_F(ExecutorTest, DefaultHistogramsResolveMillisecondCostsAndLateness) {
  // Cycle k wakes k·0.1 ms late and costs 2 ms + k·10 µs: both beyond 1 ms, where
  // a 1 ms histogram would leave every percentile in its overflow bin.
  LateClock clock([](int k) { return us(100) * k; });
  ExecutorConfig cfg;
  cfg.period = ms(10);
  cfg.max_cycles = 50;
  PeriodicExecutor ex(clock, cfg);
  int k = 0;
  FunctionTask task({}, [&](const CycleInfo&) {
    ++k;
    clock.spend(ms(2) + us(10) * k);
    return CycleAction::Continue;
  }, {});
  auto r = ex.run(task);
  ASSERT_TRUE(r.ok());
  // Lateness 0.1 .. 5.0 ms in 0.1 ms steps: p50 is the 25th (2.5 ms), p99 the 50th (5.0 ms).
  EXPECT_EQ(r->lateness.p50, us(2'501));
  EXPECT_EQ(r->lateness.max, ms(5));
  EXPECT_EQ(r->lateness.p99, ms(5));
  EXPECT_EQ(std::accumulate(r->lateness_histogram.begin(), r->lateness_histogram.end(), uint64_t{0}), 50u);
  EXPECT_EQ(r->lateness_overflow, 0u);
  // Cost 2.01 .. 2.50 ms: the median (25th, 2.25 ms) at the 10 µs resolution.
  EXPECT_EQ(r->cost.p50, us(2'260));
  EXPECT_EQ(ex.cost().overflow(), 0u);
}

TEST(DurationStats, OverflowBinAndPercentileThere) {
  DurationStats s({us(1), 10});  // bins cover 0..10 µs
  for (int i = 0; i < 98; ++i) s.add(us(2) + Nanos(100));
  s.add(us(50));
  s.add(us(70));
  EXPECT_EQ(s.overflow(), 2u);
  EXPECT_EQ(s.bins()[2], 98u);
  EXPECT_EQ(s.percentile(0.5), us(3));
  // Rank 99 (50 µs) is in the overflow bin, which has no resolution: the
  // only bound left is the largest value seen, an upper bound, never less.
  EXPECT_EQ(s.percentile(0.99), us(70));
  EXPECT_EQ(s.max(), us(70));
  EXPECT_EQ(s.min(), us(2) + Nanos(100));
}

TEST(DurationStats, NegativeValuesKeepTheirSignInMinAndMeanAndCountInBinZero) {
  DurationStats s({us(1), 10});
  s.add(us(-3));
  s.add(us(5));
  EXPECT_EQ(s.min(), us(-3));
  EXPECT_EQ(s.mean(), us(1));
  EXPECT_EQ(s.bins()[0], 1u);
  EXPECT_EQ(s.bins()[5], 1u);
  EXPECT_EQ(s.percentile(0.5), us(1));  // rank 1 (-3 µs) is in bin 0, whose upper edge is 1 µs
  s.reset();
  EXPECT_EQ(s.count(), 0u);
  EXPECT_EQ(s.percentile(0.99), Nanos(0));
  EXPECT_EQ(s.bins()[0], 0u);
}

TEST_F(ExecutorTest, SigintDuringACycleStopsBeforeTheNextAndFinaliseRuns) {
  auto handlers = ScopedStopSignals::install();
  ASSERT_TRUE(handlers.ok());
  VirtualClock clock;
  ExecutorConfig cfg;
  cfg.period = ms(100);
  cfg.duration = from_seconds(10);
  PeriodicExecutor ex(clock, cfg);
  Journal j;
  auto task = journal_task(j, [](const CycleInfo& c) {
    if (c.index == 5) std::raise(SIGINT);  // Ctrl-C while the fifth cycle works
    return CycleAction::Continue;
  });
  auto r = ex.run(task);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->cycles, 5u);
  EXPECT_EQ(r->stop_reason, StopReason::Signal);
  EXPECT_EQ(r->stop_signal, SIGINT);
  ASSERT_FALSE(j.events.empty());
  EXPECT_EQ(j.events.back(), "fini");
  EXPECT_EQ(j.events.size(), 7u);  // init, p1..p5, fini
  EXPECT_NE(to_text(*r).find("(signal 2)"), std::string::npos);
}

TEST_F(ExecutorTest, SigtermDuringTheSleepIsSeenOnWakeUpAndNoFurtherCycleRuns) {
  // The signal arrives while the clock sleeps towards cycle 4's deadline.
  class SignallingClock final : public Clock {
   public:
    Nanos now() const override { return now_; }
    void sleep_until(Nanos d) override {
      if (d == ms(40)) std::raise(SIGTERM);
      now_ = std::max(now_, d);
    }
    void spend(Nanos d) override { now_ += d; }
    Nanos now_{0};
  } clock;
  auto handlers = ScopedStopSignals::install();
  ASSERT_TRUE(handlers.ok());
  ExecutorConfig cfg;
  cfg.period = ms(10);
  cfg.max_cycles = 100;
  PeriodicExecutor ex(clock, cfg);
  Journal j;
  auto task = journal_task(j);
  auto r = ex.run(task);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->cycles, 3u);
  EXPECT_EQ(r->stop_reason, StopReason::Signal);
  EXPECT_EQ(r->stop_signal, SIGTERM);
  EXPECT_EQ(j.events.back(), "fini");
}

TEST_F(ExecutorTest, SigtermFromAnotherThreadEndsARealTimeLoop) {
  auto handlers = ScopedStopSignals::install();
  ASSERT_TRUE(handlers.ok());
  MonotonicClock clock = MonotonicClock::since_now();
  ExecutorConfig cfg;
  cfg.period = ms(5);
  cfg.duration = from_seconds(5);  // the signal must end it long before
  PeriodicExecutor ex(clock, cfg);
  Journal j;
  auto task = journal_task(j);
  std::thread killer([] {
    std::this_thread::sleep_for(60ms);
    kill(getpid(), SIGTERM);
  });
  auto r = ex.run(task);
  killer.join();
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->stop_reason, StopReason::Signal);
  EXPECT_EQ(r->stop_signal, SIGTERM);
  EXPECT_GE(r->cycles, 3u);
  EXPECT_LT(r->elapsed, from_seconds(1));
  EXPECT_EQ(j.events.back(), "fini");
  // Real deadlines on CLOCK_MONOTONIC: never woken early.
  EXPECT_GE(r->lateness.min, Nanos(0));
}

TEST_F(ExecutorTest, StopFromTheTaskFromRequestStopAndFromTheProcessFlag) {
  VirtualClock clock;
  ExecutorConfig cfg;
  cfg.period = ms(10);
  {
    PeriodicExecutor ex(clock, cfg);
    Journal j;
    auto task = journal_task(j, [](const CycleInfo& c) { return c.index == 4 ? CycleAction::Stop : CycleAction::Continue; });
    auto r = ex.run(task);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r->cycles, 4u);
    EXPECT_EQ(r->stop_reason, StopReason::Task);
    EXPECT_EQ(j.events.back(), "fini");
  }
  {
    PeriodicExecutor ex(clock, cfg);
    Journal j;
    auto task = journal_task(j, [&ex](const CycleInfo& c) {
      if (c.index == 2) ex.request_stop();
      return CycleAction::Continue;
    });
    auto r = ex.run(task);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r->cycles, 2u);
    EXPECT_EQ(r->stop_reason, StopReason::Requested);
  }
  {
    // The flag already set (a Ctrl-C during initialise): no cycle, finalise still runs.
    PeriodicExecutor ex(clock, cfg);
    Journal j;
    request_stop();
    auto task = journal_task(j);
    auto r = ex.run(task);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r->cycles, 0u);
    EXPECT_EQ(r->stop_reason, StopReason::Signal);
    EXPECT_EQ(r->stop_signal, 0);  // asked by request_stop(), not by a signal
    EXPECT_EQ(j.events, (std::vector<std::string>{"init", "fini"}));
  }
  {
    // Unless the executor is told not to listen to it.
    ExecutorConfig deaf = cfg;
    deaf.stop_on_signal = false;
    deaf.max_cycles = 3;
    PeriodicExecutor ex(clock, deaf);
    ASSERT_TRUE(stop_requested());
    FunctionTask task({}, {}, {});
    auto r = ex.run(task);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r->cycles, 3u);
    EXPECT_EQ(r->stop_reason, StopReason::MaxCycles);
  }
}

TEST_F(ExecutorTest, AFailedInitialiseEndsTheRunWithItsErrorNoPeriodicNoFinalise) {
  VirtualClock clock;
  ExecutorConfig cfg;
  cfg.period = ms(10);
  cfg.max_cycles = 5;
  PeriodicExecutor ex(clock, cfg);
  int periodic = 0, finalise = 0;
  FunctionTask task([] { return Status(make_error(ErrorKind::Timeout, "chip did not answer")); },
                    [&](const CycleInfo&) {
                      ++periodic;
                      return CycleAction::Continue;
                    },
                    [&] { ++finalise; });
  auto r = ex.run(task);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().kind, ErrorKind::Timeout);
  EXPECT_EQ(periodic, 0);
  EXPECT_EQ(finalise, 0);
}

TEST_F(ExecutorTest, InvalidConfigurationIsAnErrorNamingIt) {
  VirtualClock clock;
  FunctionTask task({}, {}, {});
  ExecutorConfig cfg;
  cfg.period = Nanos(0);
  auto r = PeriodicExecutor(clock, cfg).run(task);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().kind, ErrorKind::InvalidArgument);
  EXPECT_NE(r.error().message.find("period"), std::string::npos);
  cfg.period = ms(10);
  cfg.realtime.fifo_priority = 0;
  auto r2 = PeriodicExecutor(clock, cfg).run(task);
  ASSERT_FALSE(r2.ok());
  EXPECT_NE(r2.error().message.find("SCHED_FIFO priority 0"), std::string::npos);
}

TEST_F(ExecutorTest, TextAndJsonSummariesCarryTheNumbers) {
  VirtualClock clock;
  ExecutorConfig cfg;
  cfg.period = ms(10);
  cfg.max_cycles = 5;
  PeriodicExecutor ex(clock, cfg);
  auto task = FunctionTask({}, [&](const CycleInfo& c) {
    if (c.index == 2) clock.spend(ms(15));
    return CycleAction::Continue;
  }, {});
  auto r = ex.run(task);
  ASSERT_TRUE(r.ok());
  const std::string text = to_text(*r);
  EXPECT_NE(text.find("period 10.000 ms, 5 cycles"), std::string::npos) << text;
  EXPECT_NE(text.find("overruns 1, skipped periods 1"), std::string::npos) << text;
  EXPECT_NE(text.find("wake-up lateness (us): min 0.0"), std::string::npos) << text;
  const auto j = to_json(*r);
  EXPECT_EQ(j["cycles"], 5);
  EXPECT_EQ(j["overruns"], 1);
  EXPECT_EQ(j["skipped_periods"], 1);
  EXPECT_DOUBLE_EQ(j["cost"]["max_us"].get<double>(), 15000.0);
  EXPECT_EQ(j["stop_reason"], "cycle count reached");
  EXPECT_DOUBLE_EQ(j["period_s"].get<double>(), 0.01);
  // Every cycle woke on time: one histogram bin, [0, 1 µs), holding all five.
  ASSERT_EQ(j["lateness_histogram"]["bins"].size(), 1u);
  EXPECT_EQ(j["lateness_histogram"]["bins"][0][1], 5);
}
