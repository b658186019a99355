// imulab study: the thesis's reliability study (SPEC §3) with corrected
// statistics (SPEC §4), on the emulated stick's virtual rig or from
// recordings (src/study).
#include <unistd.h>

#include <cstdio>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "commands.hpp"
#include "console.hpp"
#include "runtime/stop_signal.hpp"
#include "session.hpp"
#include "sim/stick.hpp"
#include "study/experiment.hpp"
#include "study/guided.hpp"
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
  std::string calibration;  // --calibration FILE
  std::string bus;
  bool guided = false;
  int sim_shake = 0;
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

// The guided study (study/guided.hpp): on hardware, or on the emulator with
// the emulated operator (--guided). Prompts and Enter through the console;
// Ctrl-C or the end of stdin stops cleanly, keeping every recorded step.
int run_guided_command(const StudyCliOptions& c, study::StudyOptions o) {
  const bool hardware = !c.bus.empty() && c.bus != "sim";
  if (!c.from.empty()) return report_failure("study", make_error(ErrorKind::InvalidArgument, "--from re-analyses recordings: it takes no --guided or --bus"));
  if (c.sim_shake > 0 && hardware)
    return report_failure("study", make_error(ErrorKind::InvalidArgument, "--sim-shake is for the emulated operator (--guided on the emulator)"));
  std::unique_ptr<Session> session;
  study::GuidedOptions g;
  g.study = std::move(o);
  g.sim_shake_step = c.sim_shake;
  if (hardware) {
    BusOptions bo;
    bo.bus = c.bus;
    auto s = Session::open(bo);
    if (!s) return report_failure("study", s.error());
    session = std::move(*s);
    g.hardware_bus = &session->bus();
    g.hardware_clock = &session->clock();
  }
  auto signals = runtime::ScopedStopSignals::install();
  if (!signals) return report_failure("study", signals.error());
  runtime::clear_stop_request();
  Console console("imulab study");
  study::GuidedIo io;
  io.say = [&console](const std::string& line) { console.say(line); };
  io.wait_enter = [&console](const std::string& prompt) {
    switch (console.wait_enter(prompt)) {
      case Console::Answer::Enter: return study::Answer::Enter;
      case Console::Answer::Stop: return study::Answer::Stop;
      default: return study::Answer::EndOfInput;
    }
  };
  io.stop_requested = [] { return runtime::stop_requested(); };
  study::GuidedSummary summary;
  auto r = study::run_guided_study(g, io, summary, {});
  if (!r) {
    if (study::is_guided_stop(r.error())) {
      console.say("stopped: " + r.error().message + " (recorded in " + g.study.out.string() + "/recordings)");
      return kExitCheckFailed;  // as calibrate: a stop by the operator is 1
    }
    return report_failure("study", r.error());
  }
  for (const auto& w : r->warnings) console.say("warning: " + w);
  console.say(fmt::format("wrote {}/report.html, results.json, tables/*.csv{} ({} prompts in this run)", g.study.out.string(),
                          r->results["experiments"].contains("allan") ? ", kalibr_imu.yaml" : "", summary.prompts));
  for (const auto& concl : r->results["conclusions"]) std::printf("%s\n", concl.value("text", "").c_str());
  return kExitOk;
}

int run_study_command(const StudyCliOptions& c) {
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
  if (!c.calibration.empty()) {
    auto loaded = load_calibration_option(c.calibration);
    if (!loaded) return report_failure("study", loaded.error());
    o.calibration = std::move(loaded->file);
    o.calibration_id = loaded->id;
    std::fprintf(stderr, "imulab study: the experiments after the first apply %s, not the study's own calibration\n",
                 loaded->id.c_str());
  }
  if (c.guided || (!c.bus.empty() && c.bus != "sim")) return run_guided_command(c, std::move(o));
  if (c.sim_shake > 0)
    return report_failure("study", make_error(ErrorKind::InvalidArgument, "--sim-shake needs --guided"));
  if (!c.from.empty()) o.from = c.from;
  ProgressBar bar;
  auto r = study::run_study(o, [&bar](size_t i, size_t n, const std::string& name, study::Stage s, double f) {
    bar(i, n, name, s, f);
  });
  bar.finish();
  if (!r) return report_failure("study", r.error());
  for (const auto& name : r->reused)
    std::fprintf(stderr, "imulab study: %s: its recording was complete: kept, not recorded again\n", name.c_str());
  for (const auto& w : r->warnings) std::fprintf(stderr, "imulab study: warning: %s\n", w.c_str());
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
      "Memory: at most 24 MiB + 1.5 x the size of the largest recording analysed (the default study: ~60 MB).\n"
      "Bad recordings are refused in one line naming the file and sample (stamps out of order or repeated, a\n"
      "constant axis, a missing sensor, a window without samples, a gap in the Allan run, another study's\n"
      "recording); saturated or overflowed samples, damaged blocks and short gaps are left out and counted\n"
      "(\"imulab study: warning: ...\", results.json \"warnings\").\n"
      "Guided mode: on hardware (--bus /dev/i2c-N), and on the emulator with --guided, each experiment is cut into\n"
      "steps a person does: a prompt on stderr says what (the pose: roll, pitch, heading; which axis to turn, which\n"
      "way, how fast, how long to hold), Enter on stdin starts the step, and its hold is timed from when the rig\n"
      "is still (rest detection on the accelerometer), not by the clock; a step that does not come to rest, or\n"
      "moves during its hold, is asked again with the reason. Each step is recorded as it is taken (crash-safe,\n"
      "recordings/EXPERIMENT.steps/NNN.imrec); when an experiment's steps are in they are joined into\n"
      "recordings/EXPERIMENT.imrec, which --from reads. Ctrl-C or the end of stdin stops cleanly and says what is\n"
      "recorded: run the same command again to resume, complete experiments and steps are kept and not asked again,\n"
      "the interrupted one restarts at its first incomplete step. A --out of another study (seed, configuration,\n"
      "--quick, board, guided or not) is refused. On the emulator the emulated operator moves the rig when Enter is\n"
      "read, with a seeded human's imperfection (~2° off and a little shake before settling within the protractor's\n"
      "0.25°). On hardware the turns' timing is the person's: only their range is meaningful without a turntable.\n"
      "Exit status: 0 done; 1 stopped by the operator (Ctrl-C, end of stdin: resume later); 2 bad usage, or an\n"
      "--out of another study; 3 a bus, device or disk error.\n"
      "Examples:\n"
      "  imulab study --quick --out /tmp/q && xdg-open /tmp/q/report.html\n"
      "  imulab study --seed 7 --config stick.toml --out s7\n"
      "  imulab study --from s7 --out s7-again   (cmp s7/results.json s7-again/results.json)\n"
      "  yes '' | imulab study --guided --quick --only mag --out g   (the guided path, Enter for every step)\n"
      "  imulab study --bus /dev/i2c-1 --out board1                   (on the board; again to resume)",
      names));
  auto o = std::make_shared<StudyCliOptions>();
  cmd->add_option("--out", o->out, "Folder to write the report, results and recordings into")->capture_default_str();
  cmd->add_option("--seed", o->seed, "Seed of the emulated stick (each experiment its own power-on from it)");
  cmd->add_flag("--quick", o->quick, "A shorter study (fewer poses, a 30 min noise run): seconds");
  cmd->add_option("--config", o->config, "Emulator configuration (TOML, README \"Emulator configuration\")")
      ->check(CLI::ExistingFile);
  cmd->add_option("--from", o->from, "Re-analyse the study recordings in this folder instead of acquiring");
  cmd->add_option("--only", o->only, "Run only these experiments (repeatable)");
  cmd->add_option("--calibration", o->calibration,
                  "Apply this calibration file (imulab calibrate --out) in the experiments after the first, instead "
                  "of the one experiment 1 makes (which is still made and reported, to compare)")
      ->type_name("FILE")
      ->check(CLI::ExistingFile);
  cmd->add_option("--bus", o->bus, "sim (default: the virtual rig); /dev/i2c-N: the guided study on the board");
  cmd->add_flag("--guided", o->guided, "The guided study on the emulator: prompts, Enter, rest detection, resume "
                "(the emulated operator moves the rig); the default on hardware");
  cmd->add_option("--sim-shake", o->sim_shake,
                  "Emulated operator: on this step (1-based) of each experiment the first attempt never comes to rest "
                  "(to see a step asked again)");
  cmd->callback([o, &exit_code] { exit_code = run_study_command(*o); });
}

}  // namespace imulab::app
