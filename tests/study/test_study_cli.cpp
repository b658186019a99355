// imulab study end to end: --quick writes the report, results and tables;
// --help teaches; bad input is one line and exit status 2.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "run_command.hpp"

using imulab::testing::imulab_binary;
using imulab::testing::run_command;
using imulab::testing::split_lines;
namespace fs = std::filesystem;

namespace {
fs::path temp_dir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("imulab-test-study-cli-" + std::to_string(::getpid()) + "-" + name);
  fs::remove_all(p);
  return p;
}
}  // namespace

TEST(StudyCli, QuickStudyWritesEverythingWithPlainProgressLines) {
  const fs::path out = temp_dir("quick");
  const auto r = run_command({imulab_binary(), "study", "--quick", "--out", out.string(), "--seed", "2"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* f : {"report.html", "results.json", "kalibr_imu.yaml", "tables/table9.csv", "recordings/gyro.imrec"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  std::ifstream j(out / "results.json");
  const auto results = nlohmann::json::parse(j);
  EXPECT_EQ(results["seed"], 2);
  EXPECT_TRUE(results["quick"].get<bool>());
  // stderr is not a terminal here: plain lines, one per stage, naming the experiment and a percentage.
  EXPECT_NE(r.err.find("imulab study: 3/7 accel_accuracy: recording"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("imulab study: 7/7 fusion: done 100%"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find('\r'), std::string::npos);
  // The conclusions on stdout, one per sensor.
  EXPECT_EQ(split_lines(r.out).size(), 4u) << r.out;
  std::ifstream h(out / "report.html");
  std::stringstream html;
  html << h.rdbuf();
  EXPECT_NE(html.str().find("Table 9"), std::string::npos);
  EXPECT_NE(html.str().find("data-figure-id=\"allan_gyro\""), std::string::npos);

  // Run again: every recording is complete, nothing is recorded again.
  const auto again = run_command({imulab_binary(), "study", "--quick", "--out", out.string(), "--seed", "2"});
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_NE(again.err.find("accel_accuracy: its recording was complete"), std::string::npos) << again.err;
  EXPECT_EQ(again.err.find(": recording"), std::string::npos) << again.err;
  fs::remove_all(out);
}

TEST(StudyCli, ACalibrationFileReplacesTheStudysOwnInTheLaterExperiments) {
  const fs::path out = temp_dir("calfile");
  fs::create_directories(out);
  const auto study = [&](const std::string& name, std::vector<std::string> more) {
    std::vector<std::string> argv{imulab_binary(), "study", "--quick", "--seed", "2", "--only", "calibration",
                                  "--only", "accel_accuracy", "--out", (out / name).string()};
    argv.insert(argv.end(), more.begin(), more.end());
    const auto r = run_command(argv);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    std::ifstream j(out / name / "results.json");
    return std::make_pair(r, nlohmann::json::parse(j, nullptr, false));
  };
  // A file like `imulab calibrate accel --out` writes, with its x bias 0.17 m/s² too large:
  // about 1° of tilt (atan(0.17 / 9.8)) wherever x carries gravity.
  const auto cal = run_command({imulab_binary(), "calibrate", "accel", "--bus", "sim", "--seed", "2", "--out",
                                (out / "good.toml").string()});
  ASSERT_EQ(cal.exit_code, 0) << cal.err;
  std::ifstream in(out / "good.toml");
  std::stringstream text;
  text << in.rdbuf();
  std::string toml = text.str();
  const size_t at = toml.find("bias_mps2 = [");
  ASSERT_NE(at, std::string::npos) << toml;
  const size_t first = at + std::string("bias_mps2 = [").size(), comma = toml.find(',', first);
  toml.replace(first, comma - first, std::to_string(std::stod(toml.substr(first, comma - first)) + 0.17));
  std::ofstream(out / "bad.toml") << toml;

  const auto [own_run, own] = study("own", {});
  const auto [given_run, given] = study("given", {"--calibration", (out / "bad.toml").string()});
  ASSERT_FALSE(own.is_discarded());
  ASSERT_FALSE(given.is_discarded());
  EXPECT_EQ(own["calibration"]["source"], "experiment 1");
  EXPECT_EQ(given["calibration"]["source"], "file");
  EXPECT_NE(given["calibration"]["id"].get<std::string>().find("bad.toml created "), std::string::npos);
  EXPECT_NE(given_run.err.find("apply bad.toml created "), std::string::npos) << given_run.err;
  // The same recordings (same seed): the uncalibrated figures agree exactly; the calibrated
  // ones carry the file's extra degree.
  double own_cal = 0.0, given_cal = 0.0;
  for (const char* axis : {"x", "y"}) {
    const auto& a = own["experiments"]["accel_accuracy"][axis];
    const auto& b = given["experiments"]["accel_accuracy"][axis];
    EXPECT_EQ(a["max_abs_bias_deg"], b["max_abs_bias_deg"]) << axis;
    own_cal = std::max(own_cal, a["calibrated_max_abs_bias_deg"].get<double>());
    given_cal = std::max(given_cal, b["calibrated_max_abs_bias_deg"].get<double>());
  }
  EXPECT_GT(given_cal, own_cal + 0.5) << "own " << own_cal << "°, with the shifted file " << given_cal << "°";
  EXPECT_LT(own_cal, 0.5);
  // A file that is not a calibration: one line naming it, exit status 2.
  std::ofstream(out / "junk.toml") << "not = [toml";
  const auto junk = run_command({imulab_binary(), "study", "--quick", "--only", "accel_range", "--calibration",
                                 (out / "junk.toml").string(), "--out", (out / "junk").string()});
  EXPECT_EQ(junk.exit_code, 2) << junk.err;
  EXPECT_EQ(split_lines(junk.err).size(), 1u) << junk.err;
  EXPECT_NE(junk.err.find("junk.toml"), std::string::npos) << junk.err;
  fs::remove_all(out);
}

TEST(StudyCli, HelpTeaches) {
  const auto r = run_command({imulab_binary(), "study", "--help"});
  EXPECT_EQ(r.exit_code, 0);
  for (const char* s : {"--quick", "--from", "--seed", "results.json", "report.html", "accel_accuracy", "resume", "Examples"})
    EXPECT_NE(r.out.find(s), std::string::npos) << s;
}

TEST(StudyCli, BadInputIsOneLine) {
  const fs::path out = temp_dir("bad");
  // Usage errors exit 2; an --out that cannot be written is an I/O error, 3.
  for (const auto& [args, code] : std::vector<std::pair<std::vector<std::string>, int>>{
           {{"--only", "nope", "--out", out.string()}, 2},
           {{"--from", "/nonexistent-imulab-dir", "--out", out.string()}, 2},
           {{"--quick", "--only", "accel_range", "--out", "/proc/imulab-no"}, 3}}) {
    std::vector<std::string> argv{imulab_binary(), "study"};
    argv.insert(argv.end(), args.begin(), args.end());
    const auto r = run_command(argv);
    EXPECT_EQ(r.exit_code, code) << r.err;
    EXPECT_EQ(split_lines(r.err).size(), 1u) << r.err;
    EXPECT_EQ(r.err.rfind("imulab study: ", 0), 0u) << r.err;
  }
  fs::remove_all(out);
}
