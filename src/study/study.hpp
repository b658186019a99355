// `imulab study`: the thesis's reliability study (SPEC §3) with the
// corrected statistics (SPEC §4), on the emulated stick in virtual time or
// re-analysed from recordings. Writes DIR/report.html, DIR/results.json
// (schema in README.md), a CSV per table, DIR/kalibr_imu.yaml and every
// experiment's recording under DIR/recordings/.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "calib/calibration_file.hpp"
#include "core/result.hpp"
#include "report/document.hpp"
#include "sim/stick.hpp"

namespace imulab::study {

struct StudyOptions {
  std::filesystem::path out = "study";
  uint64_t seed = 1;
  bool quick = false;
  sim::StickConfig config;        // the emulator (its seed is replaced per experiment, from `seed`)
  std::optional<std::filesystem::path> from;  // re-analyse DIR's recordings instead of acquiring
  std::vector<std::string> only;  // experiment names; empty: all
  // false: analyse DIR/recordings only, every selected one must be complete
  // (the guided study has recorded them, guided.hpp).
  bool acquire = true;
  // What every recording in DIR must carry (guided.hpp check_identity);
  // empty: the emulator's rig script with these options.
  std::string identity;
  std::string source;  // results.json "source" ("" : emulator / recordings)
  // --calibration FILE: the calibration the later experiments apply, in
  // place of experiment 1's (which still runs and is reported); its id
  // ("NAME created DATE crc32 X") goes into results.json and the report.
  std::optional<calib::CalibrationFile> calibration;
  std::string calibration_id;
};

enum class Stage { Recording, Reusing, Analysing, Done };
// Progress: experiment index (0-based) of `count`, its name, the stage and
// the fraction of the stage done (0..1).
using StudyProgress = std::function<void(size_t index, size_t count, const std::string& name, Stage stage, double fraction)>;

struct StudyResult {
  nlohmann::json results;        // what results.json holds
  report::Document document;
  std::vector<std::string> recorded;  // experiments acquired in this run
  std::vector<std::string> reused;    // complete recordings found and kept (resume)
  // One line each: what was left out or is missing and was not an error
  // (README "Bad recordings"); also results.json "warnings".
  std::vector<std::string> warnings;
};

// The seed of experiment `index`'s emulated stick: every experiment its own
// power-on, all from the study's seed.
uint64_t experiment_seed(uint64_t study_seed, size_t index);

// Runs (or resumes) the study and writes its outputs. Errors, one line
// each: an unknown experiment name, an --out that cannot be created or
// written, a --from directory without study recordings.
Result<StudyResult> run_study(const StudyOptions& options, const StudyProgress& progress = {});

// The per-sensor conclusions (which sensor for which application, with
// which error and range), computed from results.json's experiments.
nlohmann::json conclusions(const nlohmann::json& experiments);

}  // namespace imulab::study
