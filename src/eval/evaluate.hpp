// Running orientation estimators over BROAD trials and scoring them, on
// up to two threads, and the parameter grid of a sweep.
#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "core/result.hpp"
#include "eval/broad.hpp"
#include "fusion/filter.hpp"

namespace imulab::eval {

// The trial as filter input: every sample 9D (BROAD has a magnetometer
// reading in every row). For the non-causal filters that want them all at
// once; a causal one takes them one by one (score_causal).
std::vector<fusion::ImuSample> imu_samples(const BroadTrial& trial);

// A causal filter from sample 0 to the end, each estimate scored as it
// comes: nothing per sample is stored.
Result<Rmse> score_causal(fusion::OrientationFilter& filter, const BroadTrial& trial);

// One trial in, its score out (the estimator builds its own filter, runs it
// over the trial and scores it, with RmseAccumulator or score_causal).
// Called concurrently on the same trial: it must not modify shared state.
using Estimator = std::function<Result<Rmse>(const BroadTrial&)>;

// Every trial through the estimator, two trials at a time, trial order
// kept; the first error (naming the trial) is returned. For trials already
// in memory (tests); `imulab eval` uses evaluate_files.
Result<std::vector<TrialScore>> evaluate(const std::vector<BroadTrial>& trials, const Estimator& estimator,
                                         unsigned threads = 2);

// The trial files one at a time: each is loaded, scored by every estimator
// (`threads` of them at once, 1 or 2, on the one trial) and released before
// the next is read, so memory is bounded by the largest trial, not their
// sum. `on_trial`, if given, sees each trial once it is loaded. Result:
// scores[estimator][trial], file order kept; the first error is returned
// (naming the trial file).
Result<std::vector<std::vector<TrialScore>>> evaluate_files(
    const std::vector<std::string>& files, const std::vector<Estimator>& estimators, unsigned threads = 2,
    const std::function<void(const BroadTrial&)>& on_trial = {});

// --sweep FILTER.PARAM=START:STEP:STOP or FILTER.PARAM=V1,V2,...
struct SweepAxis {
  std::string filter;
  std::string param;
  std::vector<double> values;
};
Result<SweepAxis> parse_sweep(const std::string& spec);

// The grid of several axes (all of one filter): every combination, each a
// parameter → value map, the first axis varying slowest.
std::vector<std::map<std::string, double>> sweep_grid(const std::vector<SweepAxis>& axes);

}  // namespace imulab::eval
