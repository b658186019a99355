#include "eval/evaluate.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <optional>
#include <thread>

namespace imulab::eval {

std::vector<fusion::ImuSample> imu_samples(const BroadTrial& trial) {
  std::vector<fusion::ImuSample> out(trial.size());
  for (size_t i = 0; i < out.size(); ++i) out[i] = {trial.gyr_rad_s[i], trial.acc_mps2[i], trial.mag_uT[i]};
  return out;
}

Result<Rmse> score_causal(fusion::OrientationFilter& filter, const BroadTrial& trial) {
  RmseAccumulator acc;
  for (size_t i = 0; i < trial.size(); ++i) {
    const Quat q = filter.update({trial.gyr_rad_s[i], trial.acc_mps2[i], trial.mag_uT[i]}).earth_from_sensor;
    IMULAB_TRY(acc.add(i, q, trial.opt_quat[i], trial.movement[i]));
  }
  return acc.result();
}

namespace {

// Runs work(i) for i in [0, n) on `threads` threads (1 or 2).
template <typename Work>
void parallel_for(size_t n, unsigned threads, const Work& work) {
  std::atomic<size_t> next{0};
  auto loop = [&] {
    for (size_t i = next++; i < n; i = next++) work(i);
  };
  std::vector<std::thread> pool;
  for (size_t t = 1; t < std::min<size_t>(std::clamp(threads, 1u, 2u), n); ++t) pool.emplace_back(loop);
  loop();
  for (auto& t : pool) t.join();
}

}  // namespace

Result<std::vector<TrialScore>> evaluate(const std::vector<BroadTrial>& trials, const Estimator& estimator,
                                         unsigned threads) {
  std::vector<std::optional<Result<Rmse>>> results(trials.size());
  parallel_for(trials.size(), threads, [&](size_t i) { results[i].emplace(estimator(trials[i])); });
  std::vector<TrialScore> out;
  for (size_t i = 0; i < trials.size(); ++i) {
    auto& r = *results[i];
    if (!r.ok()) return std::move(r.error()).with_device(trials[i].name);
    out.push_back({trials[i].name, *r});
  }
  return out;
}

Result<std::vector<std::vector<TrialScore>>> evaluate_files(const std::vector<std::string>& files,
                                                            const std::vector<Estimator>& estimators,
                                                            unsigned threads,
                                                            const std::function<void(const BroadTrial&)>& on_trial) {
  std::vector<std::vector<TrialScore>> out(estimators.size());
  for (const auto& file : files) {
    Result<BroadTrial> trial = load_broad_trial(file);
    if (!trial) return std::move(trial.error());
    if (on_trial) on_trial(*trial);
    std::vector<std::optional<Result<Rmse>>> results(estimators.size());
    parallel_for(estimators.size(), threads, [&](size_t e) { results[e].emplace(estimators[e](*trial)); });
    for (size_t e = 0; e < estimators.size(); ++e) {
      auto& r = *results[e];
      if (!r.ok()) return std::move(r.error()).with_device(file);
      out[e].push_back({trial->name, *r});
    }
  }  // each trial is released before the next is read
  return out;
}

namespace {

Result<double> number(const std::string& text, const std::string& spec) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v))
    return make_error(ErrorKind::Parse, "--sweep " + spec + ": '" + text + "' is not a number");
  return v;
}

}  // namespace

Result<SweepAxis> parse_sweep(const std::string& spec) {
  const auto eq = spec.find('=');
  const auto dot = spec.find('.');
  if (eq == std::string::npos || dot == std::string::npos || dot > eq || dot == 0 || dot + 1 == eq)
    return make_error(ErrorKind::Parse, "--sweep " + spec + ": expected FILTER.PARAM=START:STEP:STOP or FILTER.PARAM=V1,V2,...");
  SweepAxis axis{spec.substr(0, dot), spec.substr(dot + 1, eq - dot - 1), {}};
  const std::string values = spec.substr(eq + 1);
  if (values.find(':') != std::string::npos) {
    const auto c1 = values.find(':'), c2 = values.find(':', c1 + 1);
    if (c2 == std::string::npos || values.find(':', c2 + 1) != std::string::npos)
      return make_error(ErrorKind::Parse, "--sweep " + spec + ": a range is START:STEP:STOP");
    IMULAB_TRY_ASSIGN(const double start, number(values.substr(0, c1), spec));
    IMULAB_TRY_ASSIGN(const double step, number(values.substr(c1 + 1, c2 - c1 - 1), spec));
    IMULAB_TRY_ASSIGN(const double stop, number(values.substr(c2 + 1), spec));
    if (!(step > 0.0) || stop < start)
      return make_error(ErrorKind::Parse, "--sweep " + spec + ": needs STEP > 0 and STOP >= START");
    const double count = std::floor((stop - start) / step + 1e-9) + 1.0;
    if (count > 10000) return make_error(ErrorKind::Parse, "--sweep " + spec + ": more than 10000 values");
    for (int i = 0; i < static_cast<int>(count); ++i) axis.values.push_back(start + i * step);  // no accumulated error
  } else {
    size_t from = 0;
    while (true) {
      const auto comma = values.find(',', from);
      IMULAB_TRY_ASSIGN(const double v, number(values.substr(from, comma - from), spec));
      axis.values.push_back(v);
      if (comma == std::string::npos) break;
      from = comma + 1;
    }
  }
  return axis;
}

std::vector<std::map<std::string, double>> sweep_grid(const std::vector<SweepAxis>& axes) {
  std::vector<std::map<std::string, double>> grid{{}};
  for (const auto& axis : axes) {
    std::vector<std::map<std::string, double>> next;
    for (const auto& point : grid)
      for (double v : axis.values) {
        auto p = point;
        p[axis.param] = v;
        next.push_back(std::move(p));
      }
    grid = std::move(next);
  }
  return grid;
}

}  // namespace imulab::eval
