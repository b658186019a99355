// The overlapping Allan deviation of 10⁷ samples × 3 axes (issue 6): src/stats's
// cumulative-sum code (O(N) per τ) against the definition computed directly
// (overlapping_avar_direct: both block sums recomputed at every start, O(N·m)
// per τ), in the same run, on the same seeded white noise. Prints times and
// ratios; not a test.
//
// Why part of it is extrapolated: the direct sum at m costs ≈ 2m(N − 2m + 1)
// additions, so at N = 10⁷ the τ up to N/4 would take weeks. The direct code
// is timed at full N, one τ at a time from m = 1 upward, until its time
// budget is spent; each of those τ gets a measured ratio against the
// per-τ cost of the cumulative-sum code. The direct time for every τ of the
// full curve × 3 axes is then extrapolated from the measured cost per
// addition — printed as an extrapolation, never as a measurement.
//
// Times are CPU time of this process (CLOCK_PROCESS_CPUTIME_ID): the
// machines these run on are shared, and CPU time is what other load disturbs
// least. Both codes run single-threaded.
//
// Usage: bench_allan [SAMPLES [POINTS_PER_DECADE [DIRECT_BUDGET_S]]]
//        (defaults 10000000, 10, 30)
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

#include "stats/allan.hpp"

namespace {

double cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Additions the direct code makes at m: 2m per start, N − 2m + 1 starts.
double direct_work(size_t n, size_t m) { return 2.0 * static_cast<double>(m) * static_cast<double>(n - 2 * m + 1); }

}  // namespace

int main(int argc, char** argv) {
  const size_t n = argc > 1 ? std::strtoull(argv[1], nullptr, 10) : 10'000'000;
  const int per_decade = argc > 2 ? std::atoi(argv[2]) : 10;
  const double budget_s = argc > 3 ? std::atof(argv[3]) : 30.0;
  if (n < 8 || per_decade < 1 || !(budget_s > 0.0)) {
    std::fprintf(stderr, "usage: bench_allan [SAMPLES>=8 [POINTS_PER_DECADE>=1 [DIRECT_BUDGET_S>0]]]\n");
    return 2;
  }
  constexpr double kTau0 = 0.01;  // 100 Hz; τ0 does not change either cost
  std::mt19937_64 rng(1);
  std::normal_distribution<double> normal;
  std::vector<std::vector<double>> axes(3, std::vector<double>(n));
  for (auto& a : axes)
    for (auto& v : a) v = normal(rng);

  // 1. The cumulative-sum code, the whole curve (τ up to N/4), three axes.
  std::vector<imulab::stats::AllanCurve> curves;
  const double t0 = cpu_s();
  for (const auto& a : axes) {
    auto c = imulab::stats::overlapping_allan(a, kTau0, {.points_per_decade = per_decade});
    if (!c.ok()) {
      std::fprintf(stderr, "bench_allan: %s\n", c.error().to_string().c_str());
      return 1;
    }
    curves.push_back(std::move(*c));
  }
  const double fast_all_s = cpu_s() - t0;
  const size_t tau_count = curves[0].points.size();
  // Its cost per τ: the whole curve less a curve of one τ (m = 1), which is
  // the fixed part (mean, cumulative sum, allocation) plus one τ.
  const double t1 = cpu_s();
  for (const auto& a : axes) {
    auto c = imulab::stats::overlapping_allan(a, kTau0, {.points_per_decade = per_decade, .max_m = 1});
    if (!c.ok()) return 1;
  }
  const double fast_one_s = (cpu_s() - t1) / 3.0;
  const double fast_axis_s = fast_all_s / 3.0;
  const double fast_per_tau_s = tau_count > 1 ? (fast_axis_s - fast_one_s) / static_cast<double>(tau_count - 1) : fast_axis_s;
  const double fast_fixed_s = std::max(0.0, fast_one_s - fast_per_tau_s);

  std::printf("bench_allan: %zu samples x 3 axes of seeded white noise, %d tau per decade, CPU time\n", n, per_decade);
  std::printf("cumulative sums (src/stats overlapping_allan), all %zu tau up to N/4, 3 axes: %.3f s\n", tau_count,
              fast_all_s);
  std::printf("  per axis %.3f s = fixed %.3f s + %.4f s per tau (identification and intervals included)\n",
              fast_axis_s, fast_fixed_s, fast_per_tau_s);

  // 2. The direct sum at full N, axis 0, τ by τ from m = 1 until the budget
  //    is spent (the next τ would pass it by the measured cost per addition).
  std::printf("\ndirect O(N m) (overlapping_avar_direct), measured at full N on axis 0, budget %.0f s:\n", budget_s);
  std::printf("  %9s %10s %12s %12s %10s %14s\n", "m", "tau [s]", "direct [s]", "cum/tau [s]", "ratio", "rel. diff adev");
  double spent_s = 0.0, measured_work = 0.0, measured_s = 0.0, max_rel = 0.0;
  size_t measured = 0;
  for (const auto& p : curves[0].points) {
    const double ns_per_add = measured_work > 0.0 ? measured_s / measured_work : 0.0;
    if (measured > 0 && spent_s + ns_per_add * direct_work(n, p.m) > budget_s) break;
    const double t = cpu_s();
    const double avar = imulab::stats::overlapping_avar_direct(axes[0], p.m);
    const double dt = cpu_s() - t;
    spent_s += dt;
    measured_s += dt;
    measured_work += direct_work(n, p.m);
    ++measured;
    const double rel = std::abs(std::sqrt(avar) - p.adev) / p.adev;
    max_rel = std::max(max_rel, rel);
    std::printf("  %9zu %10.3g %12.4f %12.4f %10.1f %14.2e\n", p.m, p.tau_s, dt, fast_per_tau_s, dt / fast_per_tau_s,
                rel);
  }
  const double s_per_add = measured_s / measured_work;
  std::printf("  %zu of %zu tau measured (m <= %zu); direct cost %.3f ns per addition; deviations agree to %.1e\n",
              measured, tau_count, curves[0].points[measured - 1].m, 1e9 * s_per_add, max_rel);

  // 3. The rest, extrapolated from that cost per addition.
  double all_work = 0.0;
  for (const auto& p : curves[0].points) all_work += direct_work(n, p.m);
  const double direct_all_s = 3.0 * all_work * s_per_add;
  std::printf("\nEXTRAPOLATED (not measured): the direct sum for all %zu tau x 3 axes = %.3g s (%.3g days)\n",
              tau_count, direct_all_s, direct_all_s / 86400.0);
  std::printf("  ratio direct/cumulative, whole curve x 3 axes: %.3g (extrapolated / measured %.3f s)\n",
              direct_all_s / fast_all_s, fast_all_s);
  std::printf("  ratio on the measured tau only (axis 0): %.1f (direct %.3f s / cumulative %.3f s for those %zu tau)\n",
              measured_s / (fast_per_tau_s * static_cast<double>(measured)), measured_s,
              fast_per_tau_s * static_cast<double>(measured), measured);
  return 0;
}
