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
  for (const char* s : {"--quick", "--from", "--seed", "results.json", "report.html", "accel_accuracy", "resume", "Examples", "Memory: at most"})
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

TEST(StudyCli, MemoryIsBoundedByTheLargestRecording) {
  // The stated bound (src/study/README.md "Memory", --help): peak resident
  // memory at most 24 MiB + 1.5 × the size of the largest recording
  // analysed, acquiring or --from. The default study's Allan recording is
  // 4 h of samples (~23 MB, ~430 000 samples): a bound of ~60 MB. Holding it
  // as record::SampleRecord (144 bytes a sample) beside the file took 143 MB
  // acquiring and 107 MB for --from --only allan.
  const fs::path out = temp_dir("memory");
  const fs::path again = temp_dir("memory-from");
  const auto bound_kb = [&] {
    uintmax_t largest = 0;
    for (const auto& f : fs::directory_iterator(out / "recordings"))
      if (f.is_regular_file()) largest = std::max(largest, f.file_size());
    return std::make_pair(24.0 * 1024.0 + 1.5 * static_cast<double>(largest) / 1024.0, largest);
  };
  const auto study = run_command({imulab_binary(), "study", "--out", out.string(), "--seed", "3"});
  ASSERT_EQ(study.exit_code, 0) << study.err;
  const auto [bound, largest] = bound_kb();
  EXPECT_GT(largest, 20'000'000u);  // large enough that holding it whole (×3 and the file) exceeds the bound
  EXPECT_GT(study.max_rss_kb, 0);
  if (IMULAB_MEMORY_IS_MEASURABLE) {
    EXPECT_LE(static_cast<double>(study.max_rss_kb), bound) << "acquiring: peak " << study.max_rss_kb << " kB";
  }
  for (const std::vector<std::string>& only : {std::vector<std::string>{}, {"--only", "allan"}}) {
    std::vector<std::string> argv{imulab_binary(), "study", "--from", out.string(), "--out", again.string()};
    argv.insert(argv.end(), only.begin(), only.end());
    const auto from = run_command(argv);
    ASSERT_EQ(from.exit_code, 0) << from.err;
    if (IMULAB_MEMORY_IS_MEASURABLE) {
      EXPECT_LE(static_cast<double>(from.max_rss_kb), bound) << "--from: peak " << from.max_rss_kb << " kB";
    }
    std::printf("study --from%s: peak %ld kB, bound %.0f kB, largest recording %ju bytes\n",
                only.empty() ? "" : " --only allan", from.max_rss_kb, bound, static_cast<uintmax_t>(largest));
  }
  std::printf("study (default, acquiring): peak %ld kB, bound %.0f kB\n", study.max_rss_kb, bound);
  // Resumed: every recording is complete and checked (identity, blocks), none is recorded again.
  const auto resumed = run_command({imulab_binary(), "study", "--out", out.string(), "--seed", "3"});
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_EQ(resumed.err.find(": recording"), std::string::npos) << resumed.err;
  if (IMULAB_MEMORY_IS_MEASURABLE) {
    EXPECT_LE(static_cast<double>(resumed.max_rss_kb), bound) << "resumed: peak " << resumed.max_rss_kb << " kB";
  }
  fs::remove_all(out);
  fs::remove_all(again);

  // The guided study records each step and joins them: the quick Allan step
  // (25 min warm-up and 30 min still, ~5 MB). Joining by holding the samples
  // took 61 MB here.
  const auto guided = run_command({imulab_binary(), "study", "--guided", "--quick", "--only", "allan", "--out", out.string()},
                                  {}, 0, imulab::testing::StdinInput{"\n\n\n\n", false});
  ASSERT_EQ(guided.exit_code, 0) << guided.err;
  const auto [guided_bound, guided_largest] = bound_kb();
  EXPECT_GT(guided_largest, 4'000'000u);
  if (IMULAB_MEMORY_IS_MEASURABLE) {
    EXPECT_LE(static_cast<double>(guided.max_rss_kb), guided_bound) << "guided: peak " << guided.max_rss_kb << " kB";
  }
  std::printf("study --guided --quick --only allan: peak %ld kB, bound %.0f kB\n", guided.max_rss_kb, guided_bound);
  fs::remove_all(out);
}
