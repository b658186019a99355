// The periodic path allocates nothing (issue 3). This binary replaces the
// global operator new/delete with counting versions; counting is switched
// on, on the periodic thread only, after a warm-up, and off again before
// the run ends. Each allocation while counting records its call stack so a
// failure names the allocating functions.
#include <cxxabi.h>
#include <dlfcn.h>
#include <execinfo.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <map>
#include <memory>
#include <new>
#include <string>
#include <thread>

#include "runtime/acquisition.hpp"
#include "runtime/duration_stats.hpp"
#include "runtime/periodic_executor.hpp"
#include "runtime/ring_writer.hpp"
#include "runtime/stop_signal.hpp"
#include "sim/stick.hpp"

namespace {

thread_local bool t_counting = false;
std::atomic<uint64_t> g_allocations{0};
constexpr int kMaxStacks = 64, kDepth = 24;
void* g_stacks[kMaxStacks][kDepth];
int g_stack_depth[kMaxStacks];
std::atomic<int> g_stack_count{0};

void* counted(std::size_t n, std::size_t align) {
  if (t_counting) {
    t_counting = false;  // backtrace() may allocate on its first call: not ours
    g_allocations.fetch_add(1, std::memory_order_relaxed);
    const int i = g_stack_count.fetch_add(1);
    if (i < kMaxStacks) g_stack_depth[i] = backtrace(g_stacks[i], kDepth);
    t_counting = true;
  }
  if (n == 0) n = 1;
  void* p = align > alignof(std::max_align_t) ? std::aligned_alloc(align, (n + align - 1) / align * align)
                                              : std::malloc(n);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}

}  // namespace

void* operator new(std::size_t n) { return counted(n, 0); }
void* operator new[](std::size_t n) { return counted(n, 0); }
void* operator new(std::size_t n, std::align_val_t a) { return counted(n, static_cast<std::size_t>(a)); }
void* operator new[](std::size_t n, std::align_val_t a) { return counted(n, static_cast<std::size_t>(a)); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return counted(n, 0);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return counted(n, 0);
  } catch (...) {
    return nullptr;
  }
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

using namespace imulab;
using namespace imulab::runtime;

namespace {

struct Counting {
  Counting() {
    g_allocations = 0;
    g_stack_count = 0;
  }
};

std::string demangled(void* address) {
  Dl_info info{};
  if (dladdr(address, &info) == 0 || info.dli_sname == nullptr) return "?";
  int status = 0;
  std::unique_ptr<char, void (*)(void*)> d(abi::__cxa_demangle(info.dli_sname, nullptr, nullptr, &status), std::free);
  std::string name = status == 0 && d ? d.get() : info.dli_sname;
  // Function name only: drop the argument list.
  int depth = 0;
  for (size_t i = 0; i < name.size(); ++i) {
    if (name[i] == '<') ++depth;
    if (name[i] == '>') --depth;
    if (name[i] == '(' && depth == 0 && i > 0) return name.substr(0, i);
  }
  return name;
}

// "imulab::bus::EmulatedBus::transfer <- std::set insert" style lines: for
// each recorded allocation, the innermost imulab:: function on the stack
// (who allocated) and the frame right below operator new (what allocated).
std::string allocating_sites() {
  std::map<std::string, int> sites;
  const int n = std::min(g_stack_count.load(), kMaxStacks);
  for (int i = 0; i < n; ++i) {
    std::string what, who;
    for (int f = 0; f < g_stack_depth[i]; ++f) {
      const std::string fn = demangled(g_stacks[i][f]);
      // Frame 0 is counted() (internal, unnamed), or under ThreadSanitizer
      // its interceptor of backtrace() first; then operator new.
      if (fn == "?" || fn == "backtrace" || fn.find("operator new") != std::string::npos) continue;
      if (what.empty()) what = fn;
      if (fn.rfind("imulab::", 0) == 0) {
        who = fn;
        break;
      }
    }
    ++sites[(who.empty() ? what : who) + "  (via " + what + ")"];
  }
  std::string out;
  for (const auto& [site, count] : sites) out += "  " + site + " x" + std::to_string(count) + "\n";
  return out;
}

constexpr Nanos kPeriod{1'000'000};

}  // namespace

// A fake periodic task with the real executor, ring and statistics: builds
// a sample record, pushes it, updates its own statistics, spends virtual
// time, and overruns now and then so the skip path runs too.
TEST(NoAllocation, ExecutorRingAndStatisticsWithAFakeTask) {
  clear_stop_request();
  auto handlers = ScopedStopSignals::install();
  ASSERT_TRUE(handlers.ok());
  VirtualClock clock;
  SampleRing ring(1024);
  uint64_t consumed = 0;
  RingWriter<devices::SensorSample> writer(ring, [&](const devices::SensorSample&) { ++consumed; }, {}, Nanos(50'000));
  writer.start();
  DurationStats own({Nanos(1000), 100});
  ExecutorConfig cfg;
  cfg.period = kPeriod;
  cfg.max_cycles = 20'000;
  PeriodicExecutor ex(clock, cfg);
  Counting counting;
  uint64_t seq = 0;
  FunctionTask task({},
                    [&](const CycleInfo& c) {
                      // (Ranges, not equalities: an overrun skips cycle indices.)
                      t_counting = c.index >= 1000 && c.index < 19'000;  // after a warm-up
                      devices::SensorSample r;
                      r.sensor = devices::kAllSensors[c.index % 3];
                      r.sequence = seq++;
                      r.sample.t = clock.now();
                      r.sample.raw = {1, 2, static_cast<int16_t>(c.index)};
                      r.sample.value = Vec3(0.1, 0.2, 9.8);
                      (void)ring.try_push(r);
                      own.add(c.lateness());
                      clock.spend(c.index % 997 == 0 ? kPeriod * 3 : Nanos(200'000));
                      return CycleAction::Continue;
                    },
                    {});
  auto r = ex.run(task);
  t_counting = false;
  writer.stop();
  ASSERT_TRUE(r.ok());
  EXPECT_GT(r->overruns, 10u);  // the skip path was exercised
  EXPECT_EQ(g_allocations.load(), 0u) << "allocations in the periodic path:\n" << allocating_sites();
}

TEST(NoAllocation, ExecutorOnTheRealMonotonicClock) {
  clear_stop_request();
  MonotonicClock clock = MonotonicClock::since_now();
  SampleRing ring(64);
  ExecutorConfig cfg;
  cfg.period = Nanos(200'000);
  cfg.max_cycles = 300;
  PeriodicExecutor ex(clock, cfg);
  Counting counting;
  devices::SensorSample rec;
  FunctionTask task({},
                    [&](const CycleInfo& c) {
                      t_counting = c.index >= 50 && c.index < 290;
                      (void)ring.try_push(rec);
                      devices::SensorSample out;
                      (void)ring.try_pop(out);
                      return CycleAction::Continue;
                    },
                    {});
  auto r = ex.run(task);
  t_counting = false;
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(g_allocations.load(), 0u) << "allocations in the periodic path:\n" << allocating_sites();
}

TEST(NoAllocation, TheCounterSeesAnAllocation) {
  // The test above could not fail if the counter were broken.
  Counting counting;
  t_counting = true;
  auto* p = new std::string(100, 'x');
  t_counting = false;
  EXPECT_EQ(g_allocations.load(), 2u);  // the string object and its buffer
  EXPECT_NE(allocating_sites().find("TheCounterSeesAnAllocation"), std::string::npos) << allocating_sites();
  delete p;
}

// The real acquisition on the emulated stick: drivers, bus, emulator.
TEST(NoAllocation, RealAcquisitionPathOnTheEmulatedBus) {
  clear_stop_request();
  VirtualClock clock;
  sim::StickConfig sc;
  sim::EmulatedStick stick(sc, clock);
  devices::adxl345::Adxl345 accel(stick.bus(), 0x53, clock);
  devices::itg3200::Itg3200 gyro(stick.bus(), 0x68, clock);
  devices::hmc5883l::Hmc5883l mag(stick.bus(), 0x1E, clock);
  ASSERT_TRUE(accel.initialise().ok());
  ASSERT_TRUE(gyro.initialise().ok());
  ASSERT_TRUE(mag.initialise().ok());
  SampleRing ring(4096);
  Acquisition acq({&accel, &gyro, &mag, nullptr}, clock, ring, {});
  RingWriter<devices::SensorSample> writer(ring, [](const devices::SensorSample&) {}, {}, Nanos(50'000));
  writer.start();
  ExecutorConfig cfg;
  cfg.period = AcquisitionConfig{}.base_period;
  cfg.max_cycles = 1200;  // 3 s
  PeriodicExecutor ex(clock, cfg);
  Counting counting;
  FunctionTask task([&] { return acq.initialise(); },
                    [&](const CycleInfo& c) {
                      t_counting = c.index >= 400 && c.index < 1200;  // after 1 s: every chip is producing
                      acq.cycle();
                      return CycleAction::Continue;
                    },
                    [&] { acq.finalise(); });
  auto r = ex.run(task);
  t_counting = false;
  writer.stop();
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  ASSERT_GT(acq.counters()[SensorId::Gyro].samples, 300u);
  // src/bus (RegisterIo, EmulatedBus) and the ADXL345's FIFO drain were
  // made allocation-free by the lead engineer (commit 5e2fa9b) while this
  // layer was written: what was a GTEST_SKIP naming the allocating call
  // sites is now a failure that names them.
  EXPECT_EQ(g_allocations.load(), 0u) << "allocations in 2 s of acquisition cycles:\n" << allocating_sites();
}
