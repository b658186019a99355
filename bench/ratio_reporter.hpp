// A Google Benchmark reporter that prints as usual and then every
// benchmark's CPU time per iteration as a ratio to a baseline measured in
// the same run (these machines are noisy: absolute times mean little).
#pragma once

#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace imulab::bench {

class RatioReporter : public benchmark::ConsoleReporter {
 public:
  explicit RatioReporter(std::string baseline) : baseline_(std::move(baseline)) {}
  void ReportRuns(const std::vector<Run>& runs) override {
    // Adjusted times are in each benchmark's own display unit: back to ns.
    for (const auto& r : runs)
      cpu_ns_[r.benchmark_name()] = r.GetAdjustedCPUTime() / benchmark::GetTimeUnitMultiplier(r.time_unit) * 1e9;
    ConsoleReporter::ReportRuns(runs);
  }
  void print_ratios() const {
    auto base = cpu_ns_.find(baseline_);
    if (base == cpu_ns_.end() || base->second <= 0) return;
    std::printf("\nratio to %s (same run, CPU time per iteration):\n", baseline_.c_str());
    for (const auto& [name, ns] : cpu_ns_) std::printf("  %-32s %8.2f x\n", name.c_str(), ns / base->second);
  }

 private:
  std::string baseline_;
  std::map<std::string, double> cpu_ns_;
};

}  // namespace imulab::bench
