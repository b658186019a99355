// The study's experiments (issue 6, "The experiments"): each one a rig plan
// acquired into a recording (acquire.hpp), then an analysis of that
// recording into machine-readable results and a report section. The
// analyses run in order and share a Context: experiment 1's calibrations are
// used by the later ones, as the thesis used its own (SPEC §2).
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "calib/calibration_file.hpp"
#include "core/result.hpp"
#include "processing/processor.hpp"
#include "report/document.hpp"
#include "study/acquire.hpp"
#include "stats/uncertainty.hpp"
#include "study/plan.hpp"

namespace imulab::study {

struct Context {
  calib::CalibrationFile ours;                  // the proper methods' calibration (experiment 1)
  std::optional<calib::MagSection> thesis_mag;  // the thesis's min/max iron correction (Tables 5-6)
  std::string kalibr_yaml;                      // experiment 6's noise file
  nlohmann::json results = nlohmann::json::object();  // every analysed experiment's results, by name
};

struct Analysis {
  nlohmann::json results = nlohmann::json::object();
  report::Section section;
};

struct Experiment {
  std::string name;   // file name of its recording, key in results.json
  std::string title;
  AcquireSpec spec;
  std::function<Plan(bool quick)> plan;
  std::function<Result<Analysis>(const Loaded&, Context&)> analyse;
};

// In the order they run (and are analysed).
const std::vector<Experiment>& experiments();
const Experiment* find_experiment(const std::string& name);

// ---- shared by the analyses ----

// Feeds every sample of the recording, in order, to a Processor built from
// `options` and calls `on` after each (with the estimate after it). A
// sample the processor refuses is skipped (counted in the processor).
using SampleFn = std::function<void(const StudySample&, const processing::Estimate&)>;
Status feed(const std::vector<StudySample>& samples, const processing::Options& options, const SampleFn& on);

// The options of the thesis's processing for this recording: its gyro
// period (the loop's 0.1 s, or the chip's period), WMM declination at the
// emulated site (the thesis's Teruel 2016 value on hardware).
processing::Options thesis_options(const Loaded& rec);
processing::Options product_options(const Loaded& rec);
double declination_deg(const Loaded& rec);

// Truth from the plan: heading of the board's x from true north (0..360),
// and the angle between two orientations (deg).
double truth_heading_deg(const Quat& board_to_enu);
double angle_between_deg(const Quat& a, const Quat& b);
// Wrapped difference a − b into [−180, 180).
double wrap180(double deg);

inline report::Cell num(double v, int decimals = 3) { return report::Cell::number(v, decimals); }
inline report::Cell txt(std::string s) { return report::Cell::text(std::move(s)); }

// The analyses, one file each (exp_*.cpp).
Plan calibration_plan(bool quick);
Result<Analysis> analyse_calibration(const Loaded& rec, Context& ctx);
Plan accel_range_plan(bool quick);
Result<Analysis> analyse_accel_range(const Loaded& rec, Context& ctx);
Plan accel_accuracy_plan(bool quick);
Result<Analysis> analyse_accel_accuracy(const Loaded& rec, Context& ctx);
Plan mag_plan(bool quick);
Result<Analysis> analyse_mag(const Loaded& rec, Context& ctx);
Plan gyro_plan(bool quick);
Result<Analysis> analyse_gyro(const Loaded& rec, Context& ctx);
Plan allan_plan(bool quick);
Result<Analysis> analyse_allan(const Loaded& rec, Context& ctx);
Plan fusion_plan(bool quick);
Result<Analysis> analyse_fusion(const Loaded& rec, Context& ctx);

// The accuracy statistics of one reference (SPEC §4.2) as JSON and as the
// cells of a budget table, shared by experiments 3 and 4.
nlohmann::json budget_json(const stats::UncertaintyBudget& b);

}  // namespace imulab::study
