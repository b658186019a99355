// imulab study: the thesis's reliability study (SPEC §3) with corrected
// statistics (SPEC §4), on the emulated stick's virtual rig or from
// recordings (src/study).
#include <unistd.h>

#include <cstdio>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "commands.hpp"
#include "sim/stick.hpp"
#include "study/experiment.hpp"
#include "study/study.hpp"

namespace imulab::app {
namespace {

struct StudyCliOptions {
  std::string out = "study";
  std::optional<uint64_t> seed;
  bool quick = false;
  std::string config;
  std::string from;
  std::vector<std::string> only;
  std::string bus;
};

// A progress bar on a terminal (one line redrawn), plain lines otherwise.
class ProgressBar {
 public:
  ProgressBar() : tty_(isatty(STDERR_FILENO) == 1) {}
  // Ends the redrawn line, so what follows starts on its own.
  void finish() {
    if (tty_ && drawn_) std::fputs("\n", stderr);
    drawn_ = false;
  }
  void operator()(size_t index, size_t count, const std::string& name, study::Stage stage, double fraction) {
    const char* what = stage == study::Stage::Recording   ? "recording"
                       : stage == study::Stage::Reusing   ? "complete recording found, kept"
                       : stage == study::Stage::Analysing ? "analysing"
                                                          : "done";
    const int percent = static_cast<int>(fraction * 100.0 + 0.5);
    if (tty_) {
      constexpr int kWidth = 30;
      const int filled = static_cast<int>(fraction * kWidth + 0.5);
      std::string bar(static_cast<size_t>(filled), '#');
      bar.resize(kWidth, '.');
      std::fprintf(stderr, "\r\033[Kimulab study: [%s] %3d%%  %zu/%zu %s: %s", bar.c_str(), percent, index + 1, count,
                   name.c_str(), what);
      std::fflush(stderr);
      drawn_ = true;
      return;
    }
    // Plain lines: each stage once, and recording progress every 25 %.
    const int quarter = percent / 25;
    if (name == last_name_ && stage == last_stage_ && (stage != study::Stage::Recording || quarter == last_quarter_)) return;
    last_name_ = name;
    last_stage_ = stage;
    last_quarter_ = quarter;
    std::fprintf(stderr, "imulab study: %zu/%zu %s: %s %d%%\n", index + 1, count, name.c_str(), what, percent);
  }

 private:
  bool tty_;
  bool drawn_ = false;
  std::string last_name_;
  study::Stage last_stage_ = study::Stage::Done;
  int last_quarter_ = -1;
};

int run_study_command(const StudyCliOptions& c) {
  if (!c.bus.empty() && c.bus != "sim")
    return report_failure("study", make_error(ErrorKind::Unsupported,
                                              "--bus " + c.bus + ": the guided study on hardware is not built yet; "
                                              "record each experiment's rig steps with imulab record and use --from, "
                                              "or run on the emulator (--bus sim)"));
  study::StudyOptions o;
  o.out = c.out;
  o.quick = c.quick;
  o.only = c.only;
  if (!c.config.empty()) {
    auto cfg = sim::load_stick_config(c.config);
    if (!cfg) return report_failure("study", cfg.error());
    o.config = *cfg;
    o.seed = cfg->seed;
  }
  if (c.seed) o.seed = *c.seed;
  if (!c.from.empty()) o.from = c.from;
  ProgressBar bar;
  auto r = study::run_study(o, [&bar](size_t i, size_t n, const std::string& name, study::Stage s, double f) {
    bar(i, n, name, s, f);
  });
  bar.finish();
  if (!r) return report_failure("study", r.error());
  for (const auto& name : r->reused)
    std::fprintf(stderr, "imulab study: %s: its recording was complete: kept, not recorded again\n", name.c_str());
  std::fprintf(stderr, "imulab study: wrote %s/report.html, results.json, tables/*.csv%s\n", c.out.c_str(),
               r->results["experiments"].contains("allan") ? ", kalibr_imu.yaml" : "");
  for (const auto& concl : r->results["conclusions"]) std::printf("%s\n", concl.value("text", "").c_str());
  return kExitOk;
}

}  // namespace

void add_study_command(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("study", "The thesis's reliability study, with corrected statistics, into a report");
  std::string names;
  for (const auto& e : study::experiments()) names += (names.empty() ? "" : ", ") + e.name;
  cmd->footer(fmt::format(
      "Runs the experiments of the thesis (SPEC §3) on the emulated sensor stick, on a virtual rig, in virtual\n"
      "time, and writes into --out DIR:\n"
      "  report.html        a self-contained report (opens offline): the thesis's tables beside its published\n"
      "                     values, figures, uncertainty budgets, Allan deviation, conclusions per sensor\n"
      "  results.json       every number, per experiment (schema: src/study/README.md)\n"
      "  tables/ID.csv      one CSV per table of the report\n"
      "  kalibr_imu.yaml    noise densities and random walks for estimators (Kalibr's imu.yaml keys)\n"
      "  recordings/*.imrec each experiment's samples, crash-safe (imulab replay / export / allan read them)\n"
      "Experiments, in order: {}.\n"
      "  calibration     six positions (Tables 3-4), 12-parameter fit, min/max and ellipsoid iron (5-6), gyro bias\n"
      "  accel_range     a 360° turn about X and about Y (Figures 18-19)\n"
      "  accel_accuracy  100 readings at each of 17 protractor angles per axis (Tables 7-9), a 90° turn (20-21)\n"
      "  mag             a 360° turn (22); a 10° step every 11 s, 100 readings each (Tables 10-11, 23-24)\n"
      "  gyro            spins to 2500 °/s, the dead zone as a detection threshold, drift after turns (Table 12)\n"
      "  allan           hours still, Allan deviation and IEEE 952 noise terms (--quick: 30 min)\n"
      "  fusion          every fusion filter's orientation error against the rig's truth\n"
      "Same --seed, same numbers (results.json is byte-identical). To resume an interrupted study, run it\n"
      "again with the same --out: every complete recording is kept, only the rest is recorded. --from DIR re-analyses the\n"
      "recordings in DIR/recordings (or DIR) without acquiring: the same numbers as the live run.\n"
      "--quick takes seconds; the default study about a minute (4 h of virtual time in the Allan run).\n"
      "Examples:\n"
      "  imulab study --quick --out /tmp/q && xdg-open /tmp/q/report.html\n"
      "  imulab study --seed 7 --config stick.toml --out s7\n"
      "  imulab study --from s7 --out s7-again   (cmp s7/results.json s7-again/results.json)",
      names));
  auto o = std::make_shared<StudyCliOptions>();
  cmd->add_option("--out", o->out, "Folder to write the report, results and recordings into")->capture_default_str();
  cmd->add_option("--seed", o->seed, "Seed of the emulated stick (each experiment its own power-on from it)");
  cmd->add_flag("--quick", o->quick, "A shorter study (fewer poses, a 30 min noise run): seconds");
  cmd->add_option("--config", o->config, "Emulator configuration (TOML, README \"Emulator configuration\")")
      ->check(CLI::ExistingFile);
  cmd->add_option("--from", o->from, "Re-analyse the study recordings in this folder instead of acquiring");
  cmd->add_option("--only", o->only, "Run only these experiments (repeatable)");
  cmd->add_option("--bus", o->bus, "sim (default); a /dev/i2c-N is refused for now (no guided study yet)");
  cmd->callback([o, &exit_code] { exit_code = run_study_command(*o); });
}

}  // namespace imulab::app
