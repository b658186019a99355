// imulab study, guided (on the emulator with the emulated operator): Enter
// lines through a pipe run every step; the results agree with the scripted
// virtual-rig study and with the rig's truth; a study stopped at a prompt
// (SIGINT) or killed (SIGKILL) resumes without asking the recorded steps
// again and ends with the complete report; a DIR of another study is refused.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <thread>

#include "run_command.hpp"

using imulab::testing::imulab_binary;
using imulab::testing::run_command;
using imulab::testing::split_lines;
using imulab::testing::StdinInput;
namespace fs = std::filesystem;
using nlohmann::json;

extern char** environ;

namespace {

fs::path temp_dir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("imulab-test-study-guided-" + std::to_string(::getpid()) + "-" + name);
  fs::remove_all(p);
  return p;
}

json read_json(const fs::path& p) {
  std::ifstream f(p);
  return json::parse(f);
}

std::string read_text(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// The prompts of experiment `name` in stderr: "name step K/N: ...; press Enter".
std::vector<int> prompted_steps(const std::string& err, const std::string& name, int* total = nullptr) {
  std::vector<int> out;
  const std::regex re("imulab study: " + name + " step ([0-9]+)/([0-9]+): .*press Enter to start");
  for (const auto& line : split_lines(err)) {
    std::smatch m;
    if (std::regex_match(line, m, re)) {
      out.push_back(std::stoi(m[1]));
      if (total) *total = std::stoi(m[2]);
    }
  }
  return out;
}

std::string enters(int n) { return std::string(static_cast<size_t>(n), '\n'); }

// Starts imulab with `enter_lines` Enter lines on a stdin kept open, stderr
// into a file; once stderr shows `wait_for`, sends `sig`. Returns the exit
// status (128 + signal when killed) and stderr. `delay_ms` after it shows.
std::pair<int, std::string> run_and_signal(const std::vector<std::string>& argv, int enter_lines,
                                           const std::string& wait_for, int sig, const fs::path& err_file,
                                           int delay_ms = 0) {
  int in_pipe[2];
  if (pipe2(in_pipe, O_CLOEXEC) != 0) return {-1, ""};
  const int err_fd = ::open(err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, in_pipe[0], 0);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, err_fd, 2);
  std::vector<std::string> copy = argv;
  std::vector<char*> args;
  for (auto& a : copy) args.push_back(a.data());
  args.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(in_pipe[0]);
  ::close(err_fd);
  if (rc != 0) return {-1, ""};
  std::signal(SIGPIPE, SIG_IGN);
  const std::string text = enters(enter_lines);
  [[maybe_unused]] const ssize_t n = ::write(in_pipe[1], text.data(), text.size());
  // Bounded: a loaded machine is slow, but not this slow.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(240);
  int status = 0;
  bool exited = false;
  while (std::chrono::steady_clock::now() < deadline) {
    if (waitpid(pid, &status, WNOHANG) == pid) {
      exited = true;
      break;
    }
    if (read_text(err_file).find(wait_for) != std::string::npos) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (!exited) {
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
    kill(pid, sig);
    waitpid(pid, &status, 0);
  }
  ::close(in_pipe[1]);
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return {code, read_text(err_file)};
}

const double kNan = std::nan("");
double num(const json& j, const char* k) { return j.contains(k) && j[k].is_number() ? j[k].get<double>() : kNan; }

}  // namespace

TEST(StudyGuided, PipedEnterRunsEveryStepAndAgreesWithTheScriptedStudyAndTheTruth) {
  const fs::path g = temp_dir("guided"), s = temp_dir("scripted");
  // The calibration first, as in the whole study: the magnetometer's
  // headings by the thesis's method need its min/max iron correction.
  const std::vector<std::string> common{"--quick", "--only", "calibration", "--only", "accel_accuracy",
                                        "--only",  "mag",    "--seed",      "3"};
  std::vector<std::string> ga{imulab_binary(), "study", "--guided", "--sim-shake", "2", "--out", g.string()};
  ga.insert(ga.end(), common.begin(), common.end());
  const auto r = run_command(ga, {}, 0, StdinInput{enters(600)});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // Every step prompted once, in order; step 2 (never still on its first
  // attempt, --sim-shake) asked again with the reason.
  for (const char* name : {"calibration", "accel_accuracy", "mag"}) {
    int total = 0;
    const auto p = prompted_steps(r.err, name, &total);
    ASSERT_GT(total, 20) << name;
    std::vector<int> expected;
    for (int k = 1; k <= total; ++k) {
      expected.push_back(k);
      if (k == 2) expected.push_back(2);
    }
    EXPECT_EQ(p, expected) << name << "\n" << r.err;
    EXPECT_NE(r.err.find(std::string(name) + " step 2/" + std::to_string(total) + ": not still within"), std::string::npos)
        << r.err;
  }
  // Each step recorded crash-safely, then joined into the file --from reads.
  EXPECT_TRUE(fs::exists(g / "recordings/mag.steps/001.imrec"));
  EXPECT_TRUE(fs::exists(g / "recordings/mag.imrec"));
  EXPECT_TRUE(fs::exists(g / "report.html"));

  std::vector<std::string> sa{imulab_binary(), "study", "--out", s.string()};
  sa.insert(sa.end(), common.begin(), common.end());
  const auto rs = run_command(sa);
  ASSERT_EQ(rs.exit_code, 0) << rs.err;
  const json gj = read_json(g / "results.json")["experiments"], sj = read_json(s / "results.json")["experiments"];
  EXPECT_EQ(read_json(g / "results.json")["source"], "guided, emulated operator");

  // Accelerometer, each of the 17 angles per axis: the guided bias within
  // 0.25° (the operator settles within the protractor's ±0.25°, the rig's
  // truth) + 4 combined type-A u of the two runs of the scripted one, which
  // holds the board exactly on the mark.
  for (const char* axis : {"x", "y"}) {
    const auto& ga_ = gj["accel_accuracy"][axis]["angles"];
    const auto& sa_ = sj["accel_accuracy"][axis]["angles"];
    ASSERT_EQ(ga_.size(), 17u);
    ASSERT_EQ(sa_.size(), 17u);
    for (size_t k = 0; k < 17; ++k) {
      EXPECT_EQ(num(ga_[k], "reference"), num(sa_[k], "reference"));
      const double u = std::hypot(num(ga_[k], "type_a_u"), num(sa_[k], "type_a_u"));
      EXPECT_NEAR(num(ga_[k], "bias"), num(sa_[k], "bias"), 0.25 + 4 * u + 0.02)
          << axis << " " << num(ga_[k], "reference");
      EXPECT_NEAR(num(ga_[k], "std_dev"), num(sa_[k], "std_dev"), 0.5 * num(sa_[k], "std_dev") + 0.01);
    }
  }
  // Calibration: the ellipsoid's hard iron and the 12-parameter fit's bias
  // against the emulator's injected truth, within 4σ of the fit (+ 0.05).
  const auto& cal = gj["calibration"];
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(cal["mag"]["ellipsoid_hard_iron_uT"][k].get<double>(), cal["mag"]["true_hard_iron_uT"][k].get<double>(),
                4 * cal["mag"]["ellipsoid_hard_iron_sigma_uT"][k].get<double>() + 0.05) << k;
    EXPECT_NEAR(cal["accel_fit12"]["bias_mps2"][k].get<double>(), cal["accel_fit12"]["true_bias_mps2"][k].get<double>(),
                4 * cal["accel_fit12"]["bias_sigma_mps2"][k].get<double>() + 0.05) << k;
  }
  // Magnetometer: every 10° step found automatically in the data (the
  // operator's overshoot and shake removed), each heading's bias within
  // 0.6° + 4 u of the scripted one's: the settle's ≤ 0.25° is a tilt too,
  // which the thesis's level formula turns into up to tan(I) ≈ 1.4 times
  // as much heading (I ≈ 55°, the emulated site's inclination).
  EXPECT_EQ(gj["mag"]["steps_found"], gj["mag"]["steps_planned"]);
  EXPECT_EQ(gj["mag"]["steps_found"], sj["mag"]["steps_found"]);
  const auto& gm = gj["mag"]["steps"];
  const auto& sm = sj["mag"]["steps"];
  ASSERT_EQ(gm.size(), sm.size());
  for (size_t k = 0; k < gm.size(); ++k) {
    const double u = std::hypot(num(gm[k], "type_a_u"), num(sm[k], "type_a_u"));
    EXPECT_NEAR(num(gm[k], "bias"), num(sm[k], "bias"), 0.6 + 4 * u) << "step " << k + 1;
  }
  fs::remove_all(g);
  fs::remove_all(s);
}

TEST(StudyGuided, StoppedAtAPromptResumesWithoutAskingTheRecordedStepsAgain) {
  const fs::path d = temp_dir("sigint");
  const std::vector<std::string> argv{imulab_binary(), "study", "--guided", "--quick", "--only", "mag",
                                      "--seed",        "4",     "--out",    d.string()};
  // Ten Enters, then Ctrl-C while step 11 is asked.
  const auto [code, err] = run_and_signal(argv, 10, "mag step 11/", SIGINT, d.string() + ".err");
  ASSERT_EQ(code, 1) << err;
  EXPECT_NE(err.find("Ctrl-C: 10 of 37 steps of mag recorded"), std::string::npos) << err;
  EXPECT_NE(err.find("run the same command again to resume"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(d / "results.json"));

  const auto r = run_command(argv, {}, 0, StdinInput{enters(100)});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("mag: 10 of 37 steps recorded before: kept; resuming at step 11"), std::string::npos) << r.err;
  std::vector<int> expected;
  for (int k = 11; k <= 37; ++k) expected.push_back(k);
  EXPECT_EQ(prompted_steps(r.err, "mag"), expected) << r.err;
  const json ex = read_json(d / "results.json")["experiments"];
  // Every step's window in the joined recording. Without the calibration
  // experiment the thesis's heading goes through uncorrected hard iron, which
  // squeezes some 10° steps into a few degrees: the step finder may merge one
  // or two (the scripted study too, on other seeds); with it, all are found
  // (first test).
  EXPECT_EQ(ex["mag"]["steps_planned"], 36);
  EXPECT_GE(ex["mag"]["steps_found"].get<int>(), 34);
  EXPECT_TRUE(ex["mag"]["recording_complete"].get<bool>());

  // Again: the experiment is complete, nothing is asked.
  const auto again = run_command(argv, {}, 0, StdinInput{""});
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_TRUE(prompted_steps(again.err, "mag").empty()) << again.err;
  EXPECT_NE(again.err.find("mag: its recording is complete: kept"), std::string::npos) << again.err;

  // Another seed, or the scripted study, into this DIR: refused, one line.
  for (const auto& other : std::vector<std::vector<std::string>>{
           {imulab_binary(), "study", "--guided", "--quick", "--only", "mag", "--seed", "5", "--out", d.string()},
           {imulab_binary(), "study", "--quick", "--only", "mag", "--seed", "4", "--out", d.string()},
           {imulab_binary(), "study", "--guided", "--only", "mag", "--seed", "4", "--out", d.string()}}) {
    const auto x = run_command(other, {}, 0, StdinInput{enters(5)});
    EXPECT_EQ(x.exit_code, 2) << x.err;
    EXPECT_EQ(split_lines(x.err).size(), 1u) << x.err;
    EXPECT_NE(x.err.find("holds the recordings of another study"), std::string::npos) << x.err;
  }
  fs::remove_all(d);
  fs::remove(d.string() + ".err");
}

TEST(StudyGuided, KilledMidStudyResumesToTheCompleteReport) {
  const fs::path d = temp_dir("sigkill");
  const std::vector<std::string> argv{imulab_binary(), "study", "--guided", "--quick", "--only", "accel_accuracy",
                                      "--seed",        "6",     "--out",    d.string()};
  // Eight Enters; killed as soon as step 8 is asked (it may be running or
  // recorded: SIGKILL gives no warning).
  const auto [code, err] = run_and_signal(argv, 8, "accel_accuracy step 8/", SIGKILL, d.string() + ".err");
  ASSERT_EQ(code, 128 + SIGKILL) << err;
  const auto r = run_command(argv, {}, 0, StdinInput{enters(100)});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::smatch m;
  const std::regex re("accel_accuracy: ([0-9]+) of ([0-9]+) steps recorded before: kept; resuming at step ([0-9]+)");
  ASSERT_TRUE(std::regex_search(r.err, m, re)) << r.err;
  const int kept = std::stoi(m[1]), total = std::stoi(m[2]), at = std::stoi(m[3]);
  EXPECT_GE(kept, 7);  // the seven before the kill were complete
  EXPECT_EQ(at, kept + 1);
  std::vector<int> expected;
  for (int k = at; k <= total; ++k) expected.push_back(k);
  EXPECT_EQ(prompted_steps(r.err, "accel_accuracy"), expected) << r.err;
  const json ex = read_json(d / "results.json")["experiments"]["accel_accuracy"];
  for (const char* axis : {"x", "y"}) {
    ASSERT_EQ(ex[axis]["angles"].size(), 17u);
    // Truth: the emulated accelerometer's bias through the thesis's formula
    // is tested in test_study; here, every angle analysed and within the
    // thesis's ±3° (SPEC §3) of its reference.
    for (const auto& a : ex[axis]["angles"]) EXPECT_LT(std::abs(num(a, "bias")), 3.0);
  }
  fs::remove_all(d);
  fs::remove(d.string() + ".err");
}

TEST(StudyGuided, EndOfInputStopsCleanlyAndHelpExplainsTheGuidedMode) {
  const fs::path d = temp_dir("eof");
  const auto r = run_command({imulab_binary(), "study", "--guided", "--quick", "--only", "mag", "--out", d.string()}, {},
                             0, StdinInput{enters(3)});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("end of input: 3 of 37 steps of mag recorded"), std::string::npos) << r.err;
  EXPECT_EQ(prompted_steps(r.err, "mag").size(), 4u) << r.err;
  fs::remove_all(d);

  const auto h = run_command({imulab_binary(), "study", "--help"});
  EXPECT_EQ(h.exit_code, 0);
  for (const char* s : {"--guided", "Guided mode", "/dev/i2c-N", "Enter", "rest detection", "resume", "another study",
                        "emulated operator", "--sim-shake"})
    EXPECT_NE(h.out.find(s), std::string::npos) << s;
}

TEST(StudyGuided, CtrlCDuringAStepKeepsWhatWasTakenAndTheResumeRedoesThatStep) {
  const fs::path d = temp_dir("midstep");
  // The default Allan run: one step of 4 h 50 min of virtual time, seconds
  // here (the quick one's 55 min can be over before the signal lands).
  const std::vector<std::string> argv{imulab_binary(), "study", "--guided", "--only", "allan",
                                      "--seed",        "8",     "--out",    d.string()};
  // One Enter: the step runs; Ctrl-C 0.7 s after it has been asked.
  const auto [code, err] = run_and_signal(argv, 1, "allan step 1/1", SIGINT, d.string() + ".err", 700);
  ASSERT_EQ(code, 1) << err;
  // Stopped inside the step: said so; the samples taken until then are on
  // disk (a cut recording, no completion mark).
  EXPECT_EQ(err.find("allan step 1/1: recorded"), std::string::npos) << err;
  EXPECT_NE(err.find("Ctrl-C during step 1: 0 of 1 steps of allan recorded"), std::string::npos) << err;
  EXPECT_GT(fs::file_size(d / "recordings/allan.steps/001.imrec"), 100000u);
  EXPECT_FALSE(fs::exists(d / "recordings/allan.steps/001.json"));
  const auto r = run_command(argv, {}, 0, StdinInput{enters(3)});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(prompted_steps(r.err, "allan"), std::vector<int>{1}) << r.err;  // the cut step, asked again
  const json ex = read_json(d / "results.json")["experiments"];
  ASSERT_TRUE(ex.contains("allan"));
  EXPECT_TRUE(ex["allan"]["recording_complete"].get<bool>());
  EXPECT_GT(ex["allan"]["gyroscope"][1]["white_N"]["value"].get<double>(), 0.0);
  fs::remove_all(d);
  fs::remove(d.string() + ".err");
}

TEST(StudyGuided, SameSeedSameNumbers) {
  // The emulated operator's imperfection is seeded: two uninterrupted guided
  // runs give a byte-identical results.json; another seed does not.
  std::vector<std::string> texts;
  for (const char* seed : {"9", "9", "10"}) {
    const fs::path d = temp_dir(std::string("same-") + std::to_string(texts.size()));
    const auto r = run_command({imulab_binary(), "study", "--guided", "--quick", "--only", "accel_range", "--seed", seed,
                                "--out", d.string()},
                               {}, 0, StdinInput{enters(5)});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    texts.push_back(read_text(d / "results.json"));
    fs::remove_all(d);
  }
  EXPECT_EQ(texts[0], texts[1]);
  EXPECT_NE(texts[0], texts[2]);
}
