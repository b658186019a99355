// imulab eval broad: orientation filters on the BROAD benchmark's trials
// (HDF5 + trials.json, ../shared/data/README.md), scored with the
// benchmark's own metric (src/eval/broad.hpp), per trial and per group.
// Every filter runs causally from sample 0 with one parameter set for all
// trials; --sweep ranks parameter sets by the mean over ALL trials.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include <fmt/format.h>

#include "commands.hpp"
#include "eval/broad.hpp"
#include "eval/evaluate.hpp"
#include "fusion/registry.hpp"
#include "fusion/vqf.hpp"

namespace imulab::app {
namespace {

// The non-causal VQF (a whole trial at once) is not a registry filter; it
// takes the [vqf] parameters.
constexpr const char* kOfflineVqf = "vqf-offline";

struct EvalOptions {
  std::string dir;
  std::vector<std::string> filters;
  std::string params_file;
  std::vector<std::string> sweeps;
  unsigned threads = 2;
  bool json = false;
};

struct FilterRun {
  std::string filter;
  fusion::ParamMap params;  // what differs from the defaults
  std::vector<eval::TrialScore> trials;
  std::vector<eval::GroupScore> groups;
  eval::Rmse mean;  // over all evaluated trials
};

// The --params table a filter takes (vqf-offline: [vqf]).
fusion::ParamMap params_for(const fusion::FilterParams& base, const std::string& filter) {
  const auto it = base.find(filter == kOfflineVqf ? "vqf" : filter);
  return it == base.end() ? fusion::ParamMap{} : it->second;
}

// A sweep point over the --params table.
fusion::ParamMap params_for(const fusion::FilterParams& base, const std::string& filter,
                            const std::map<std::string, double>& point) {
  fusion::ParamMap params = params_for(base, filter);
  for (const auto& [k, v] : point) params[k] = v;
  return params;
}

eval::Estimator estimator_for(const std::string& filter, const fusion::ParamMap& params) {
  return [filter, params](const eval::BroadTrial& trial) -> Result<eval::Rmse> {
    const double ts = 1.0 / trial.sampling_rate_hz;
    if (filter == kOfflineVqf) {
      // The one filter that holds the trial's samples and estimates (80 + 2 × 64 bytes a sample).
      IMULAB_TRY_ASSIGN(const fusion::VqfParams p, fusion::vqf_params(params));
      IMULAB_TRY_ASSIGN(const auto estimates, fusion::vqf_offline(eval::imu_samples(trial), ts, p));
      eval::RmseAccumulator acc;
      for (size_t i = 0; i < estimates.size(); ++i)
        IMULAB_TRY(acc.add(i, estimates[i].earth_from_sensor, trial.opt_quat[i], trial.movement[i]));
      return acc.result();
    }
    IMULAB_TRY_ASSIGN(auto f, fusion::make_filter(filter, ts, params));
    return eval::score_causal(*f, trial);
  };
}

// Checks a filter name and its parameters once, before any trial runs.
Status check_filter(const std::string& filter, const fusion::ParamMap& params) {
  if (filter == kOfflineVqf) {
    IMULAB_TRY_ASSIGN(const fusion::VqfParams p, fusion::vqf_params(params));
    IMULAB_TRY(fusion::VqfFilter::create(p, 0.01));
    return {};
  }
  IMULAB_TRY(fusion::make_filter(filter, 0.01, params));
  return {};
}

// The filter runs (one per filter, or one per sweep point) over every trial
// file, one trial in memory at a time (eval::evaluate_files).
Result<std::vector<FilterRun>> run_filters(std::vector<FilterRun> runs, const std::vector<std::string>& files,
                                           const eval::BroadGroups& groups, unsigned threads) {
  std::vector<eval::Estimator> estimators;
  for (const auto& r : runs) estimators.push_back(estimator_for(r.filter, r.params));
  IMULAB_TRY_ASSIGN(auto scores, eval::evaluate_files(files, estimators, threads));
  for (size_t i = 0; i < runs.size(); ++i) {
    runs[i].trials = std::move(scores[i]);
    runs[i].groups = eval::group_means(runs[i].trials, groups);
    runs[i].mean = eval::mean_rmse(runs[i].trials);
  }
  return runs;
}

std::string params_text(const fusion::ParamMap& p) {
  if (p.empty()) return "defaults";
  std::string s;
  for (const auto& [k, v] : p) s += fmt::format("{}{}={:g}", s.empty() ? "" : " ", k, v);
  return s;
}

nlohmann::json rmse_json(const eval::Rmse& r) {
  return {{"total_deg", r.total_deg}, {"heading_deg", r.heading_deg}, {"inclination_deg", r.inclination_deg},
          {"samples", r.samples}, {"reference_lost", r.reference_lost}};
}

nlohmann::json run_json(const FilterRun& r) {
  nlohmann::json trials = nlohmann::json::array(), groups = nlohmann::json::array();
  for (const auto& t : r.trials) {
    auto j = rmse_json(t.rmse);
    j["trial"] = t.trial;
    trials.push_back(j);
  }
  for (const auto& g : r.groups) {
    auto j = rmse_json(g.mean);
    j["group"] = g.name;
    j["trials"] = g.trials;
    groups.push_back(j);
  }
  return {{"filter", r.filter}, {"params", r.params}, {"trials", trials}, {"groups", groups},
          {"mean", rmse_json(r.mean)}};
}

void print_run(const FilterRun& r) {
  std::printf("filter %s (%s)\n", r.filter.c_str(), params_text(r.params).c_str());
  std::printf("  %-48s %8s %8s %8s %8s %8s\n", "TRIAL", "TOTAL°", "HEAD°", "INCL°", "SAMPLES", "NO-REF");
  for (const auto& t : r.trials)
    std::printf("  %-48s %8.3f %8.3f %8.3f %8zu %8zu\n", t.trial.c_str(), t.rmse.total_deg, t.rmse.heading_deg,
                t.rmse.inclination_deg, t.rmse.samples, t.rmse.reference_lost);
  std::printf("  %-48s %8s %8s %8s %8s\n", "GROUP (mean of trial RMSEs)", "TOTAL°", "HEAD°", "INCL°", "TRIALS");
  for (const auto& g : r.groups)
    std::printf("  %-48s %8.3f %8.3f %8.3f %8zu\n", g.name.c_str(), g.mean.total_deg, g.mean.heading_deg,
                g.mean.inclination_deg, g.trials);
  std::printf("\n");
}

// trials.json beside the trials, else one group of everything. Trial
// names are the files' stems (eval::load_broad_trial).
Result<eval::BroadGroups> groups_for(const std::string& dir, const std::vector<std::string>& files) {
  const std::string path = (std::filesystem::path(dir) / "trials.json").string();
  eval::BroadGroups groups;
  if (std::filesystem::exists(path)) {
    IMULAB_TRY_ASSIGN(groups, eval::load_broad_groups(path));
  } else {
    std::fprintf(stderr, "imulab eval: no %s: one group, all_trials\n", path.c_str());
    groups.names = {"all_trials"};
  }
  for (const auto& file : files) {
    const std::string name = std::filesystem::path(file).stem().string();
    if (groups.groups_of_trial.count(name)) continue;
    if (!groups.groups_of_trial.empty())
      std::fprintf(stderr, "imulab eval: %s is not in trials.json: counted in all_trials only\n", name.c_str());
    groups.groups_of_trial[name] = {"all_trials"};
  }
  return groups;
}

// The sweep's axes, all of one filter (and --filter, if given, that one).
Result<std::vector<eval::SweepAxis>> sweep_axes(const EvalOptions& o) {
  std::vector<eval::SweepAxis> axes;
  for (const auto& spec : o.sweeps) {
    IMULAB_TRY_ASSIGN(auto axis, eval::parse_sweep(spec));
    if (!axes.empty() && axis.filter != axes.front().filter)
      return make_error(ErrorKind::InvalidArgument,
                        "--sweep: every axis must name one filter (" + axes.front().filter + ", " + axis.filter + ")");
    axes.push_back(std::move(axis));
  }
  const std::string& filter = axes.front().filter;
  if (!o.filters.empty() && (o.filters.size() != 1 || o.filters.front() != filter))
    return make_error(ErrorKind::InvalidArgument, "--sweep " + filter + ": --filter names another filter");
  return axes;
}

int run_sweep(const EvalOptions& o, const std::vector<eval::SweepAxis>& axes, const fusion::FilterParams& base,
              const std::vector<std::string>& files, const eval::BroadGroups& groups) {
  const std::string filter = axes.front().filter;
  const auto grid = eval::sweep_grid(axes);
  std::vector<FilterRun> points;
  for (const auto& point : grid) {
    const fusion::ParamMap params = params_for(base, filter, point);
    if (auto st = check_filter(filter, params); !st) return report_failure("eval", st.error());
    points.push_back({filter, params, {}, {}, {}});
  }
  auto evaluated = run_filters(std::move(points), files, groups, o.threads);
  if (!evaluated) return report_failure("eval", evaluated.error());
  const std::vector<FilterRun>& runs = *evaluated;
  // One parameter set for all trials, ranked by the mean total RMSE over all of them.
  const auto best = std::min_element(runs.begin(), runs.end(), [](const FilterRun& a, const FilterRun& b) {
    return a.mean.total_deg < b.mean.total_deg;
  });
  if (o.json) {
    nlohmann::json points = nlohmann::json::array();
    for (const auto& r : runs) {
      auto j = rmse_json(r.mean);
      j["params"] = r.params;
      points.push_back(j);
    }
    std::cout << nlohmann::json{{"dataset", o.dir}, {"filter", filter}, {"points", points}, {"best", run_json(*best)}}.dump()
              << "\n";
    return kExitOk;
  }
  std::vector<const FilterRun*> order;
  for (const auto& r : runs) order.push_back(&r);
  std::stable_sort(order.begin(), order.end(),
                   [](const FilterRun* a, const FilterRun* b) { return a->mean.total_deg < b->mean.total_deg; });
  std::printf("sweep %s over %zu trials, %zu parameter sets, best first (mean of trial RMSEs)\n", filter.c_str(),
              files.size(), runs.size());
  std::printf("  %8s %8s %8s  %s\n", "TOTAL°", "HEAD°", "INCL°", "PARAMETERS");
  for (const FilterRun* r : order)
    std::printf("  %8.3f %8.3f %8.3f  %s\n", r->mean.total_deg, r->mean.heading_deg, r->mean.inclination_deg,
                params_text(r->params).c_str());
  std::printf("\nbest, one set for all trials:\n");
  print_run(*best);
  return kExitOk;
}

int run_eval(const EvalOptions& o) {
  fusion::FilterParams base;
  if (!o.params_file.empty()) {
    auto loaded = fusion::load_filter_params(o.params_file);
    if (!loaded) return report_failure("eval", loaded.error());
    base = std::move(*loaded);
  }
  // Bad names, parameters and sweep specs fail before anything is loaded.
  const std::vector<std::string> filters = o.filters.empty() ? fusion::filter_names() : o.filters;
  std::vector<eval::SweepAxis> axes;
  if (!o.sweeps.empty()) {
    auto parsed = sweep_axes(o);
    if (!parsed) return report_failure("eval", parsed.error());
    axes = std::move(*parsed);
    const std::string& f = axes.front().filter;
    if (auto st = check_filter(f, params_for(base, f, eval::sweep_grid(axes).front())); !st)
      return report_failure("eval", st.error());
  } else {
    for (const auto& f : filters)
      if (auto st = check_filter(f, params_for(base, f)); !st) return report_failure("eval", st.error());
  }

  auto files = eval::list_broad_trials(o.dir);
  if (!files) return report_failure("eval", files.error());
  auto groups = groups_for(o.dir, *files);
  if (!groups) return report_failure("eval", groups.error());
  if (!axes.empty()) return run_sweep(o, axes, base, *files, *groups);

  std::vector<FilterRun> runs;
  for (const auto& f : filters) runs.push_back({f, params_for(base, f), {}, {}, {}});
  auto evaluated = run_filters(std::move(runs), *files, *groups, o.threads);
  if (!evaluated) return report_failure("eval", evaluated.error());
  if (!o.json) {
    for (const auto& r : *evaluated) print_run(r);
    return kExitOk;
  }
  nlohmann::json out = {{"dataset", o.dir}, {"filters", nlohmann::json::array()}};
  for (const auto& r : *evaluated) out["filters"].push_back(run_json(r));
  std::cout << out.dump() << "\n";
  return kExitOk;
}

}  // namespace

void add_eval_command(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("eval", "Evaluate orientation filters on recorded benchmarks");
  cmd->require_subcommand(1);
  auto* broad = cmd->add_subcommand("broad", "Orientation filters on BROAD trials (HDF5), the benchmark's metric");
  std::string names;
  for (const auto& n : fusion::filter_names()) names += n + ", ";
  broad->footer(
      "DIR holds BROAD trial files (*.hdf5: imu_gyr, imu_acc, imu_mag, opt_quat, movement, sampling_rate)\n"
      "and trials.json (the groups). Each filter runs causally from sample 0 over each whole trial with\n"
      "one parameter set; its estimate q is scored against the optical reference r as the benchmark does:\n"
      "d = normalise(q ⊗ conj(r)), total = 2·acos|d_w|, heading = 2·atan|d_z/d_w|, inclination =\n"
      "2·acos√(d_w² + d_z²); RMSE in degrees over the samples with movement = 1 and a reference (NaN\n"
      "rows left out); a group's score is the plain mean of its trials' RMSEs.\n"
      "Filters: " + names + kOfflineVqf + " (the whole trial at once, forwards and backwards;\n"
      "not causal). Default: every causal filter. --params FILE: TOML, one table per filter\n"
      "([madgwick] beta_rad_s = 0.12; vqf-offline takes [vqf]).\n"
      "--sweep FILTER.PARAM=START:STEP:STOP (or =V1,V2,...), repeatable for a grid: every set over ALL\n"
      "trials, ranked by the mean total RMSE, the best reported with its tables: never a per-trial tuning.\n"
      "--json: {filters: [{filter, params, trials: [{trial, total_deg, heading_deg, inclination_deg,\n"
      "samples, reference_lost}], groups: [{group, trials, total_deg, ...}], mean}]}; with --sweep: {filter,\n"
      "points: [{params, total_deg, heading_deg, inclination_deg, ...}], best: {the best set's filter entry}}.\n"
      "samples: rows scored; reference_lost (NO-REF): rows with movement = 1 whose opt_quat is NaN (tracking\n"
      "lost), left out of the metric and counted.\n"
      "Memory: one trial is in memory at a time (loaded, run through every filter or sweep point, --threads\n"
      "of them at once, released); peak at most 32 MiB + 128 bytes a row of the largest trial, plus 224 bytes\n"
      "a row for each vqf-offline run going at once. A trial of more than 20000000 rows is refused.\n"
      "Refused, in one line naming the file, dataset and row (src/eval/README.md): NaN/Inf IMU values, a\n"
      "dead axis, clipped gyro/accelerometer runs, gyro in °/s, accelerometer in g, field in gauss or nT,\n"
      "a sampling_rate outside 1-100000 Hz, an opt_quat row partly NaN or not of unit norm, under 1 s\n"
      "of scored rows or of rows before the first moving one, datasets of different lengths.\n"
      "Example: imulab eval broad ../shared/data/broad --filter vqf --filter madgwick");
  auto o = std::make_shared<EvalOptions>();
  broad->add_option("dir", o->dir, "Directory of BROAD *.hdf5 trials (and trials.json)")->required();
  broad->add_option("--filter", o->filters, "Filter to evaluate (repeatable)")->type_name("NAME");
  broad->add_option("--params", o->params_file, "Filter parameters, TOML")->check(CLI::ExistingFile)->type_name("FILE");
  broad->add_option("--sweep", o->sweeps, "FILTER.PARAM=START:STEP:STOP grid axis (repeatable)")->type_name("SPEC");
  broad->add_option("--threads", o->threads, "Filter runs at once on the trial in memory")->check(CLI::Range(1, 2))->capture_default_str();
  broad->add_flag("--json", o->json, "One-line JSON");
  broad->callback([o, &exit_code] { exit_code = run_eval(*o); });
}

}  // namespace imulab::app
