// imulab study end to end: --quick writes the report, results and tables;
// --help teaches; bad input is one line and exit status 2.
#include <gtest/gtest.h>

#include <unistd.h>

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
