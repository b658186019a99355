// imulab study's cost (issue 6: "a benchmark times the full default
// study"): the whole default study (4 h of virtual time in the Allan run),
// the quick one, and a re-analysis of the default study's recordings
// (--from: analysis only), each as a ratio to one experiment (accel_range,
// recorded and analysed) measured in the same run. Recordings go to a
// temporary folder (each block fdatasync'ed, as in a real study: the disk's
// speed is part of the cost). Not a test.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "bench/ratio_reporter.hpp"
#include "study/study.hpp"

namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  return fs::temp_directory_path() / ("imulab-bench-study-" + std::to_string(::getpid()) + "-" + name);
}

void run(benchmark::State& state, imulab::study::StudyOptions o) {
  for (auto _ : state) {
    state.PauseTiming();
    if (!o.from) fs::remove_all(o.out);  // record afresh every iteration
    state.ResumeTiming();
    auto r = imulab::study::run_study(o);
    if (!r) {
      state.SkipWithError(r.error().to_string().c_str());
      break;
    }
    benchmark::DoNotOptimize(r->results);
  }
  fs::remove_all(o.out);
}

void BM_OneExperiment(benchmark::State& state) {
  imulab::study::StudyOptions o;
  o.out = scratch("one");
  o.only = {"accel_range"};
  run(state, o);
}
void BM_QuickStudy(benchmark::State& state) {
  imulab::study::StudyOptions o;
  o.out = scratch("quick");
  o.quick = true;
  run(state, o);
}
void BM_DefaultStudy(benchmark::State& state) {
  imulab::study::StudyOptions o;
  o.out = scratch("default");
  run(state, o);
}
void BM_ReanalyseDefault(benchmark::State& state) {
  static const fs::path recorded = scratch("recorded");
  imulab::study::StudyOptions live;
  live.out = recorded;
  if (!imulab::study::run_study(live)) {
    state.SkipWithError("could not record the default study");
    return;
  }
  imulab::study::StudyOptions o;
  o.out = scratch("again");
  o.from = recorded;
  run(state, o);
  fs::remove_all(recorded);
}

BENCHMARK(BM_OneExperiment)->Unit(benchmark::kMillisecond)->Iterations(50);
BENCHMARK(BM_QuickStudy)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_DefaultStudy)->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK(BM_ReanalyseDefault)->Unit(benchmark::kMillisecond)->Iterations(2);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  imulab::bench::RatioReporter reporter("BM_OneExperiment/iterations:50");  // the name Google Benchmark gives it
  benchmark::RunSpecifiedBenchmarks(&reporter);
  reporter.print_ratios();
  benchmark::Shutdown();
  return 0;
}
