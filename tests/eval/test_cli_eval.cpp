// End-to-end: `imulab eval broad` on trials the test writes (exact sensor
// signals for a known orientation), its tables, JSON, sweep and errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "broad_file.hpp"
#include "core/units.hpp"
#include "run_command.hpp"
#include "scratch_dir.hpp"

namespace imulab::eval {
namespace {

using imulab::testing::imulab_binary;
using imulab::testing::run_command;
using nlohmann::json;

// Two synthetic trials; the second's reference is turned 2° in heading, so
// a filter that is right everywhere has exactly 2° heading error there.
std::string trial_dir() {
  static const std::string dir = [] {
    const auto d = std::filesystem::temp_directory_path() / ("imulab_test_cli_eval_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    test::write_broad_file((d / "01_exact.hdf5").string(), test::synthetic_trial("01_exact"));
    test::write_broad_file((d / "02_turned.hdf5").string(),
                           test::synthetic_trial("02_turned", 100.0, units::deg_to_rad(2.0)));
    std::ofstream(d / "trials.json") << R"({"groups": [{"name": "all_trials"}, {"name": "first"}],
      "trials": {"01_exact": {"groups": ["all_trials", "first"]}, "02_turned": {"groups": ["all_trials"]}}})";
    return d.string();
  }();
  return dir;
}

json eval_json(std::vector<std::string> extra) {
  std::vector<std::string> argv{imulab_binary(), "eval", "broad", trial_dir(), "--json"};
  argv.insert(argv.end(), extra.begin(), extra.end());
  auto r = run_command(argv);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return json::parse(r.out);
}

TEST(EvalBroadCli, JsonCarriesTrialsAndGroupMeansWithTheirKeys) {
  const json j = eval_json({"--filter", "vqf"});
  ASSERT_EQ(j["filters"].size(), 1u);
  const json& f = j["filters"][0];
  EXPECT_EQ(f["filter"], "vqf");
  ASSERT_EQ(f["trials"].size(), 2u);
  const json& exact = f["trials"][0];
  const json& turned = f["trials"][1];
  EXPECT_EQ(exact["trial"], "01_exact");
  // Ideal signals: the filter is right to well under a degree, and the
  // turned reference adds its 2° of heading and nothing else.
  EXPECT_LT(exact["total_deg"].get<double>(), 0.5);
  EXPECT_LT(exact["inclination_deg"].get<double>(), 0.2);
  EXPECT_NEAR(turned["heading_deg"].get<double>(), 2.0, 0.5);
  EXPECT_NEAR(turned["inclination_deg"].get<double>(), exact["inclination_deg"].get<double>(), 1e-6);
  EXPECT_EQ(exact["samples"], 2001 - 10);  // 5..25 s at 100 Hz, 10 rows without a reference
  ASSERT_EQ(f["groups"].size(), 2u);
  EXPECT_EQ(f["groups"][0]["group"], "all_trials");
  EXPECT_EQ(f["groups"][0]["trials"], 2);
  EXPECT_DOUBLE_EQ(f["groups"][0]["total_deg"].get<double>(),
                   (exact["total_deg"].get<double>() + turned["total_deg"].get<double>()) / 2.0);
  EXPECT_EQ(f["groups"][1]["group"], "first");
  EXPECT_DOUBLE_EQ(f["groups"][1]["heading_deg"].get<double>(), exact["heading_deg"].get<double>());
}

TEST(EvalBroadCli, EveryRegisteredFilterAndTheOfflineVqfRun) {
  const json all = eval_json({});
  EXPECT_GE(all["filters"].size(), 5u);  // complementary, madgwick, mahony, ekf, vqf
  const json off = eval_json({"--filter", "vqf-offline"});
  EXPECT_LT(off["filters"][0]["trials"][0]["total_deg"].get<double>(), 0.5);
}

TEST(EvalBroadCli, TextTablesNameTrialsAndGroups) {
  auto r = run_command({imulab_binary(), "eval", "broad", trial_dir(), "--filter", "vqf"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("filter vqf (defaults)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("02_turned"), std::string::npos);
  EXPECT_NE(r.out.find("all_trials"), std::string::npos);
}

TEST(EvalBroadCli, SweepReportsOneBestSetForAllTrials) {
  const json j = eval_json({"--sweep", "vqf.tau_mag_s=3,9", "--sweep", "vqf.tau_acc_s=2:1:3"});
  ASSERT_EQ(j["points"].size(), 4u);
  double best = 1e9;
  for (const auto& p : j["points"]) best = std::min(best, p["total_deg"].get<double>());
  EXPECT_DOUBLE_EQ(j["best"]["mean"]["total_deg"].get<double>(), best);
  EXPECT_EQ(j["best"]["trials"].size(), 2u);
  EXPECT_TRUE(j["best"]["params"].contains("tau_mag_s"));
}

TEST(EvalBroadCli, ParamsFileAppliesToItsFilter) {
  const std::string path = trial_dir() + "/params.toml";
  std::ofstream(path) << "[vqf]\ntau_acc_s = 5.0\n";
  const json j = eval_json({"--filter", "vqf", "--params", path});
  EXPECT_EQ(j["filters"][0]["params"]["tau_acc_s"], 5.0);
}

void expect_usage_error(std::vector<std::string> args, const std::string& text) {
  std::vector<std::string> argv{imulab_binary(), "eval", "broad"};
  argv.insert(argv.end(), args.begin(), args.end());
  auto r = run_command(argv);
  EXPECT_EQ(r.exit_code, 2) << text;
  EXPECT_NE(r.err.find(text), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;  // one line
}

TEST(EvalBroadCli, BadInputIsAOneLineErrorWithExitStatus2) {
  expect_usage_error({"/nonexistent/broad"}, "/nonexistent/broad: invalid argument: not a directory");
  expect_usage_error({trial_dir(), "--filter", "kalman"}, "unknown filter 'kalman'");
  expect_usage_error({trial_dir(), "--sweep", "vqf.tau_acc_s"}, "--sweep vqf.tau_acc_s");
  expect_usage_error({trial_dir(), "--sweep", "vqf.no_such=1,2"}, "unknown parameter 'no_such'");
  expect_usage_error({trial_dir(), "--filter", "vqf", "--sweep", "madgwick.beta_rad_s=0.1"}, "--filter names another");
}

// The stated bound (src/eval/README.md "Memory", --help): peak resident
// memory at most 32 MiB + 128 bytes a row of the largest trial (one trial in
// memory at a time, its estimates scored as they come), and with vqf-offline
// another 224 bytes a row for each of its runs going at once (--threads).
// Two trials of 600 000 rows (30 s at 20 kHz), gzip-compressed as BROAD's
// are: each one held is 60 MiB (105 bytes a row), so holding both, or one
// twice over, is beyond the bound (105 MiB; measured 81 MiB, and 310 MiB
// before, when every trial and its estimates were held). ru_maxrss is in KiB.
double bound_kb(double rows, double offline_runs) {
  return 32.0 * 1024.0 + (128.0 + 224.0 * offline_runs) * rows / 1024.0;
}

// Written by this process, which peaks at 100 MB doing it: run_command's
// max_rss_kb is the program's own peak, not this process's
// (tests/app/measure_child.cpp).
const std::string& large_trial_dir() {
  static const imulab::testing::ScratchDir scratch("imulab_test_cli_eval_large");  // 50 MB, removed at exit
  static const std::string dir = [] {
    const std::filesystem::path d = scratch.path();
    for (const char* name : {"01_large", "02_large"})
      test::write_broad_file((d / (std::string(name) + ".hdf5")).string(), test::synthetic_trial(name, 20000.0),
                             {.gzip = true});
    return d.string();
  }();
  return dir;
}

TEST(EvalBroadCli, MemoryIsBoundedByTheLargestTrialNotByAllOfThem) {
  constexpr double kRows = 600000.0;
  for (const auto& [filters, offline] : std::vector<std::pair<std::vector<std::string>, double>>{
           {{"--filter", "vqf", "--filter", "madgwick"}, 0.0}, {{"--filter", "vqf-offline"}, 1.0}}) {
    std::vector<std::string> argv{imulab_binary(), "eval", "broad", large_trial_dir(), "--json"};
    argv.insert(argv.end(), filters.begin(), filters.end());
    auto r = run_command(argv);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const json j = json::parse(r.out);
    ASSERT_EQ(j["filters"][0]["trials"].size(), 2u);
    EXPECT_EQ(j["filters"][0]["trials"][1]["samples"], 400001 - 10);  // 5..25 s at 20 kHz, 10 rows lost
    EXPECT_LT(j["filters"][0]["trials"][1]["inclination_deg"].get<double>(), 0.5);  // the filter really ran
    const double bound = bound_kb(kRows, offline);
    EXPECT_GT(r.max_rss_kb, 0);
    if (IMULAB_MEMORY_IS_MEASURABLE) {
      EXPECT_LE(static_cast<double>(r.max_rss_kb), bound) << filters.back() << ": peak " << r.max_rss_kb << " kB";
    }
    std::printf("eval broad %s, 2 x 600000 rows: peak %ld kB, bound %.0f kB\n", filters.back().c_str(), r.max_rss_kb,
                bound);
  }
}

// Bad trials (issue 9): each case is the good synthetic trial (100 Hz,
// 3000 rows, moving over rows 500-2500, tracking lost in rows 1500-1509)
// with one thing wrong, alone in a directory. `imulab eval broad` must
// exit 2 with ONE line on stderr naming the file, the dataset or attribute
// and the row, and print nothing on stdout (no NaN score).
struct BadTrial {
  std::string name;
  std::function<void(BroadTrial&)> edit;
  test::WriteOptions write;
  std::vector<std::string> must_name;
};

std::string write_alone(const std::string& case_name, const BroadTrial& t, const test::WriteOptions& o) {
  static const imulab::testing::ScratchDir scratch("imulab_test_cli_eval_bad");
  std::string dir_name = case_name;
  std::replace_if(dir_name.begin(), dir_name.end(), [](char c) { return !std::isalnum(static_cast<unsigned char>(c)); }, '_');
  const auto d = std::filesystem::path(scratch.path()) / dir_name;
  std::filesystem::create_directories(d);
  const std::string path = (d / "01_trial.hdf5").string();
  test::write_broad_file(path, t, o);
  std::ofstream(d / "trials.json") << R"({"groups": [{"name": "all_trials"}], "trials": {"01_trial": {"groups": ["all_trials"]}}})";
  return path;
}

TEST(EvalBroadCli, TheGoodTrialIsScoredAndItsLostTrackingCounted) {
  const std::string path = write_alone("good", test::synthetic_trial("01_trial"), {});
  auto r = run_command({imulab_binary(), "eval", "broad", std::filesystem::path(path).parent_path().string(), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.find("null"), std::string::npos) << r.out;  // nlohmann writes a NaN as null
  // Named: a range-for over json::parse(...)["filters"] would iterate a
  // temporary already destroyed (found by ThreadSanitizer as use-after-free).
  const json report = json::parse(r.out);
  for (const auto& f : report["filters"]) {
    EXPECT_EQ(f["trials"][0]["samples"], 2001 - 10) << f["filter"];
    EXPECT_EQ(f["trials"][0]["reference_lost"], 10) << f["filter"];  // left out of the mean, counted
  }
}

TEST(EvalBroadCli, EveryBadTrialIsAOneLineErrorNamingFileDatasetAndRow) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<BadTrial> cases{
      {"NaN in the gyroscope", [&](BroadTrial& t) { t.gyr_rad_s[700].y() = nan; }, {},
       {"dataset imu_gyr: row 700 column 1 (y) is NaN"}},
      {"Inf in the accelerometer", [&](BroadTrial& t) { t.acc_mps2[800].z() = -inf; }, {},
       {"dataset imu_acc: row 800 column 2 (z) is infinite"}},
      {"NaN in the magnetometer", [&](BroadTrial& t) { t.mag_uT[0].x() = nan; }, {},
       {"dataset imu_mag: row 0 column 0 (x) is NaN"}},
      {"a dead magnetometer axis", [](BroadTrial& t) { for (auto& m : t.mag_uT) m.z() = -12.5; }, {},
       {"dataset imu_mag: column 2 (z) holds -12.5 in all 3000 rows", "dead axis"}},
      {"a dead gyroscope axis", [](BroadTrial& t) { for (auto& w : t.gyr_rad_s) w.x() = 0.0; }, {},
       {"dataset imu_gyr: column 0 (x) holds 0 in all 3000 rows"}},
      // Turning at 6.2 rad/s (355 °/s), written in °/s.
      {"gyroscope in °/s", [](BroadTrial& t) { for (auto& w : t.gyr_rad_s) w *= 10.0 * 180.0 / std::numbers::pi; }, {},
       {"dataset imu_gyr: row 501 turns at 353", "look like °/s"}},
      {"accelerometer in g", [](BroadTrial& t) { for (auto& a : t.acc_mps2) a /= 9.80665; }, {},
       {"dataset imu_acc: the median |acceleration| is 1 m/s²", "look like g"}},
      {"magnetometer in gauss", [](BroadTrial& t) { for (auto& m : t.mag_uT) m /= 100.0; }, {},
       {"dataset imu_mag: the median |field| is 0.4472", "look like gauss"}},
      {"magnetometer in nT", [](BroadTrial& t) { for (auto& m : t.mag_uT) m *= 1000.0; }, {},
       {"dataset imu_mag", "look like nT"}},
      // A clipped gyroscope: 500 °/s flat for 20 rows.
      {"saturated gyroscope", [](BroadTrial& t) { for (int i = 1000; i < 1020; ++i) t.gyr_rad_s[i].x() = 8.7266; }, {},
       {"dataset imu_gyr: rows 1000-1019 of column 0 (x) sit at its extreme 8.727", "clipped (saturated)"}},
      {"saturated accelerometer", [](BroadTrial& t) { for (int i = 2000; i < 2010; ++i) t.acc_mps2[i].z() = -156.9; }, {},
       {"dataset imu_acc: rows 2000-2009 of column 2 (z) sit at its extreme -156.9"}},
      {"opt_quat NaN in one component", [&](BroadTrial& t) { t.opt_quat[900].x() = nan; }, {},
       {"dataset opt_quat: row 900 is NaN in only some components"}},
      {"opt_quat not a unit quaternion", [](BroadTrial& t) { t.opt_quat[950].coeffs() *= 2.0; }, {},
       {"dataset opt_quat: row 950 has norm 2"}},
      {"opt_quat infinite", [&](BroadTrial& t) { t.opt_quat[960].w() = inf; }, {}, {"dataset opt_quat: row 960 is infinite"}},
      {"sampling rate missing", [](BroadTrial&) {}, {.leave_out = {"sampling_rate"}}, {"no root attribute sampling_rate"}},
      {"sampling rate zero", [](BroadTrial& t) { t.sampling_rate_hz = 0.0; }, {}, {"attribute sampling_rate: 0"}},
      {"sampling rate a period", [](BroadTrial& t) { t.sampling_rate_hz = 0.01; }, {},
       {"attribute sampling_rate: 0.01 Hz, outside 1-1e+05 Hz"}},
      {"sampling rate absurd", [](BroadTrial& t) { t.sampling_rate_hz = 1e7; }, {}, {"attribute sampling_rate: 1e+07 Hz"}},
      {"too short for the metric", [](BroadTrial& t) {
         std::fill(t.movement.begin(), t.movement.end(), 0);
         std::fill(t.movement.begin() + 600, t.movement.begin() + 650, 1);
       }, {}, {"dataset movement: 50 rows with movement TRUE and a reference (0.5 s), fewer than the 1 s"}},
      {"no movement at all", [](BroadTrial& t) { std::fill(t.movement.begin(), t.movement.end(), 0); }, {},
       {"dataset movement: 0 rows with movement TRUE"}},
      {"too short a start", [](BroadTrial& t) { std::fill(t.movement.begin() + 40, t.movement.begin() + 500, 1); }, {},
       {"dataset movement: the first row with movement TRUE is row 40 (0.4 s), less than the 1 s"}},
      {"one row", [](BroadTrial& t) {
         t.gyr_rad_s.resize(1), t.acc_mps2.resize(1), t.mag_uT.resize(1), t.opt_quat.resize(1), t.movement.resize(1);
       }, {}, {"dataset imu_gyr: 1 row(s): too short for any filter"}},
      {"rows mismatched", [](BroadTrial&) {}, {.short_dataset = "imu_mag"}, {"dataset imu_mag: 2999 rows, imu_gyr has 3000"}},
      {"opt_quat rows mismatched", [](BroadTrial&) {}, {.short_dataset = "opt_quat"},
       {"dataset opt_quat: 2999 rows, imu_gyr has 3000"}},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    BroadTrial t = test::synthetic_trial("01_trial");
    c.edit(t);
    const std::string path = write_alone(c.name, t, c.write);
    auto r = run_command({imulab_binary(), "eval", "broad", std::filesystem::path(path).parent_path().string(),
                          "--filter", "vqf", "--json"});
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;  // one line
    EXPECT_NE(r.err.find(path), std::string::npos) << r.err;
    for (const auto& s : c.must_name) EXPECT_NE(r.err.find(s), std::string::npos) << "'" << s << "' not in: " << r.err;
    EXPECT_EQ(r.out, "");
  }
}

TEST(EvalBroadCli, HelpTeachesTheMetric) {
  auto r = run_command({imulab_binary(), "eval", "broad", "--help"});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("movement = 1"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("--sweep"), std::string::npos);
}

}  // namespace
}  // namespace imulab::eval
