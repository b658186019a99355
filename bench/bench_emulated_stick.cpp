// How fast the emulated stick runs, as ratios against a baseline measured
// in the same run (these machines are noisy: absolute times mean little).
// Baseline: one 1-byte register read through EmulatedBus (pointer write +
// read, the smallest transfer a driver makes).
#include <benchmark/benchmark.h>

#include <string>

#include "bus/register_io.hpp"
#include "devices/adxl345/adxl345.hpp"
#include "devices/probe/probe.hpp"
#include "devices/stick/sensor_stick.hpp"
#include "processing/processor.hpp"
#include "ratio_reporter.hpp"
#include "runtime/acquisition.hpp"
#include "sim/stick.hpp"

using namespace imulab;

namespace {

constexpr const char* kBaseline = "BM_RegisterReadBaseline";

struct Fixture {
  VirtualClock clock;
  sim::EmulatedStick stick{sim::StickConfig{}, clock};
};

void BM_RegisterReadBaseline(benchmark::State& state) {
  Fixture f;
  bus::RegisterIo io(f.stick.bus(), 0x53, "ADXL345@0x53");
  for (auto _ : state) benchmark::DoNotOptimize(io.read_u8(0x00));
}
BENCHMARK(BM_RegisterReadBaseline);

void BM_Adxl345ReadWhenReady(benchmark::State& state) {
  Fixture f;
  devices::adxl345::Adxl345 accel(f.stick.bus(), 0x53, f.clock);
  if (!accel.initialise()) state.SkipWithError("initialise failed");
  for (auto _ : state) benchmark::DoNotOptimize(accel.read_when_ready(Nanos(100'000'000)));
}
BENCHMARK(BM_Adxl345ReadWhenReady);

void BM_Itg3200ReadWhenReady(benchmark::State& state) {
  Fixture f;
  devices::itg3200::Itg3200 gyro(f.stick.bus(), 0x68, f.clock);
  if (!gyro.initialise()) state.SkipWithError("initialise failed");
  for (auto _ : state) benchmark::DoNotOptimize(gyro.read_when_ready(Nanos(100'000'000)));
}
BENCHMARK(BM_Itg3200ReadWhenReady);

// The thesis's loop: every 0.1 s read what each of the three chips has.
void BM_StickPollThesisPeriod(benchmark::State& state) {
  Fixture f;
  auto probe = devices::probe_sensor_stick(f.stick.bus());
  std::vector<std::string> notes;
  auto stick = devices::SensorStick::open(f.stick.bus(), f.clock, probe, {}, notes);
  if (!stick) {
    state.SkipWithError("stick failed to open");
    return;
  }
  std::vector<Error> errors;
  for (auto _ : state) {
    f.clock.sleep_for(Nanos(100'000'000));
    benchmark::DoNotOptimize((*stick)->poll(errors));
  }
}
BENCHMARK(BM_StickPollThesisPeriod);

// One period of the real-time loop as `imulab run --angles` does it: the
// multi-rate acquisition cycle (each chip read when due, the FIFO drained),
// every sample pushed into the ring, popped and fed through the Processor
// (calibration + angles; with a fusion filter when named). Per base period
// of 2.5 ms: the CPU cost the loop adds to each wake-up.
void cycle_read_process_enqueue(benchmark::State& state, const char* fusion_filter) {
  Fixture f;
  std::vector<std::string> notes;
  auto stick = devices::SensorStick::open(f.stick.bus(), f.clock, devices::probe_sensor_stick(f.stick.bus()), {}, notes);
  if (!stick) {
    state.SkipWithError("stick failed to open");
    return;
  }
  runtime::SampleRing ring(1 << 12);
  runtime::AcquisitionConfig config;
  runtime::Acquisition acquisition({(*stick)->accel(), (*stick)->gyro(), (*stick)->hmc5883l(), (*stick)->qmc5883l()},
                                   f.clock, ring, config);
  processing::Options options;
  options.gyro_period_s = 1.0 / (*stick)->gyro()->config().output_rate_hz();
  options.fusion_filter = fusion_filter;
  auto processor = processing::Processor::create(options);
  if (!acquisition.initialise() || !processor) {
    state.SkipWithError("initialise failed");
    return;
  }
  Nanos t = f.clock.now();
  uint64_t samples = 0;
  for (auto _ : state) {
    t += config.base_period;
    f.clock.sleep_until(t);
    acquisition.cycle();
    for (devices::SensorSample s; ring.try_pop(s); ++samples) benchmark::DoNotOptimize(processor->feed(s));
  }
  state.counters["samples_per_cycle"] = benchmark::Counter(static_cast<double>(samples) / state.iterations());
}
void BM_LoopCycleReadProcessEnqueue(benchmark::State& state) { cycle_read_process_enqueue(state, ""); }
BENCHMARK(BM_LoopCycleReadProcessEnqueue)->Unit(benchmark::kMicrosecond);
void BM_LoopCycleReadProcessEnqueueVqf(benchmark::State& state) { cycle_read_process_enqueue(state, "vqf"); }
BENCHMARK(BM_LoopCycleReadProcessEnqueueVqf)->Unit(benchmark::kMicrosecond);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  bench::RatioReporter reporter(kBaseline);
  benchmark::RunSpecifiedBenchmarks(&reporter);
  reporter.print_ratios();
  benchmark::Shutdown();
  return 0;
}
