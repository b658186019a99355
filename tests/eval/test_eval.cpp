// The BROAD evaluator: the metric on constructed quaternion pairs with
// known errors, the loader on files the test writes, trials.json groups,
// sweep specs, and the two-thread evaluation.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <unistd.h>

#include "broad_file.hpp"
#include "core/units.hpp"
#include "eval/broad.hpp"
#include "eval/evaluate.hpp"

namespace imulab::eval {
namespace {

using units::deg_to_rad;

Quat about(const Vec3& axis, double deg) { return Quat(Eigen::AngleAxisd(deg_to_rad(deg), axis.normalized())); }

// Some orientation far from identity: the metric must not depend on it.
const Quat kRef = about(Vec3(0.3, -1.0, 0.6), 73.0);

std::string temp_path(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("imulab_test_eval_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

TEST(BroadMetric, PureHeadingErrorIsAllHeading) {
  // An error about the earth's vertical, left-multiplied: q_est = R_z(θ)·q_ref.
  const ErrorAngles e = orientation_error(about(Vec3::UnitZ(), 7.0) * kRef, kRef);
  EXPECT_NEAR(e.heading_deg, 7.0, 1e-9);
  EXPECT_NEAR(e.total_deg, 7.0, 1e-9);
  EXPECT_NEAR(e.inclination_deg, 0.0, 1e-5);  // acos near 1: ~1e-6° of rounding
}

TEST(BroadMetric, PureInclinationErrorIsAllInclination) {
  for (const Vec3& axis : {Vec3(1.0, 0.0, 0.0), Vec3(0.0, 1.0, 0.0), Vec3(1.0, -2.0, 0.0)}) {
    const ErrorAngles e = orientation_error(about(axis, 3.0) * kRef, kRef);
    EXPECT_NEAR(e.inclination_deg, 3.0, 1e-9);
    EXPECT_NEAR(e.total_deg, 3.0, 1e-9);
    EXPECT_NEAR(e.heading_deg, 0.0, 1e-9);
  }
}

TEST(BroadMetric, CombinedErrorSplitsIntoItsParts) {
  // d = R_z(θ)·R_x(φ): d_w = cos(θ/2)cos(φ/2), d_z = sin(θ/2)cos(φ/2), so
  // heading = θ, inclination = φ, total = 2·acos(cos(θ/2)cos(φ/2)).
  const double theta = 20.0, phi = 5.0;
  const ErrorAngles e = orientation_error(about(Vec3::UnitZ(), theta) * about(Vec3::UnitX(), phi) * kRef, kRef);
  EXPECT_NEAR(e.heading_deg, theta, 1e-9);
  EXPECT_NEAR(e.inclination_deg, phi, 1e-9);
  const double total = 2.0 * std::acos(std::cos(deg_to_rad(theta) / 2) * std::cos(deg_to_rad(phi) / 2));
  EXPECT_NEAR(e.total_deg, units::rad_to_deg(total), 1e-9);
}

TEST(BroadMetric, SignOfTheQuaternionAndItsNormDoNotMatter) {
  const Quat est = about(Vec3(1, 1, 1), 4.0) * kRef;
  const ErrorAngles a = orientation_error(est, kRef);
  const ErrorAngles b = orientation_error(Quat(-2.0 * est.coeffs()), kRef);
  EXPECT_NEAR(a.total_deg, b.total_deg, 1e-9);
  EXPECT_NEAR(a.heading_deg, b.heading_deg, 1e-9);
  EXPECT_NEAR(a.inclination_deg, b.inclination_deg, 1e-9);
  EXPECT_NEAR(a.total_deg, 4.0, 1e-9);
}

TEST(BroadMetric, HalfTurnOfHeadingIs180Degrees) {
  const ErrorAngles e = orientation_error(about(Vec3::UnitZ(), 180.0) * kRef, kRef);  // d_w = 0
  EXPECT_NEAR(e.heading_deg, 180.0, 1e-6);
  EXPECT_NEAR(e.total_deg, 180.0, 1e-6);
}

TEST(BroadMetric, RmseLeavesOutNanReferencesAndSamplesWithoutMovement) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // Heading errors 1, 2, 3, 4, 5°: sample 1 has movement 0, sample 3 a lost reference.
  std::vector<Quat> est, ref;
  for (int i = 0; i < 5; ++i) {
    ref.push_back(kRef);
    est.push_back(about(Vec3::UnitZ(), i + 1.0) * kRef);
  }
  ref[3] = Quat(nan, nan, nan, nan);
  const std::vector<uint8_t> movement = {1, 0, 1, 1, 1};
  auto r = broad_rmse(est, ref, movement);
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_EQ(r->samples, 3u);
  EXPECT_EQ(r->reference_lost, 1u);  // sample 3: moving, tracking lost
  EXPECT_NEAR(r->heading_deg, std::sqrt((1.0 + 9.0 + 25.0) / 3.0), 1e-9);
  EXPECT_NEAR(r->total_deg, r->heading_deg, 1e-9);
  EXPECT_NEAR(r->inclination_deg, 0.0, 1e-5);
}

TEST(BroadMetric, RmseRefusesMismatchedSizesNoSamplesAndNanEstimates) {
  const std::vector<Quat> one = {kRef};
  EXPECT_FALSE(broad_rmse(one, {kRef, kRef}, {1, 1}).ok());
  auto none = broad_rmse(one, one, {0});
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.error().message.find("no sample"), std::string::npos);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto bad = broad_rmse({Quat(nan, 0, 0, 0)}, one, {1});
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("sample 0"), std::string::npos);
}

TEST(BroadLoader, ReadsWhatWasWrittenWithTheEnumMovement) {
  const BroadTrial t = test::synthetic_trial("07_written", 50.0);
  const std::string path = temp_path("07_written.hdf5");
  test::write_broad_file(path, t);
  auto r = load_broad_trial(path);
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_EQ(r->name, "07_written");
  EXPECT_EQ(r->sampling_rate_hz, 50.0);
  ASSERT_EQ(r->size(), t.size());
  EXPECT_EQ(r->movement, t.movement);
  size_t nan_rows = 0;
  for (size_t i = 0; i < t.size(); ++i) {
    EXPECT_EQ(r->gyr_rad_s[i], t.gyr_rad_s[i]);
    EXPECT_EQ(r->acc_mps2[i], t.acc_mps2[i]);
    EXPECT_EQ(r->mag_uT[i], t.mag_uT[i]);
    if (std::isnan(t.opt_quat[i].w())) {
      ++nan_rows;
      EXPECT_TRUE(std::isnan(r->opt_quat[i].w()) && std::isnan(r->opt_quat[i].z()));
    } else {
      EXPECT_EQ(r->opt_quat[i].coeffs(), t.opt_quat[i].coeffs()) << i;  // w, x, y, z order kept
    }
  }
  EXPECT_EQ(nan_rows, 10u);
}

TEST(BroadLoader, AcceptsAPlainIntegerMovement) {
  const BroadTrial t = test::synthetic_trial("int_movement", 20.0);
  const std::string path = temp_path("int_movement.hdf5");
  test::WriteOptions o;
  o.movement_as_enum = false;
  test::write_broad_file(path, t, o);
  auto r = load_broad_trial(path);
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_EQ(r->movement, t.movement);
}

// The error names the file and what in it was wrong.
void expect_load_error(const test::WriteOptions& o, const std::string& what) {
  const std::string path = temp_path("bad.hdf5");
  test::write_broad_file(path, test::synthetic_trial("bad", 20.0), o);
  auto r = load_broad_trial(path);
  ASSERT_FALSE(r.ok()) << what;
  const std::string text = r.error().to_string();
  EXPECT_NE(text.find(path), std::string::npos) << text;
  EXPECT_NE(text.find(what), std::string::npos) << text;
}

TEST(BroadLoader, ErrorsNameTheFileAndTheDataset) {
  expect_load_error({.leave_out = {"opt_quat"}}, "no dataset opt_quat");
  expect_load_error({.leave_out = {"movement"}}, "no dataset movement");
  expect_load_error({.leave_out = {"sampling_rate"}}, "sampling_rate");
  expect_load_error({.two_column_dataset = "imu_mag"}, "dataset imu_mag: shape (600,2), expected (N,3)");
  expect_load_error({.movement_value_override = 2}, "dataset movement: row 100 holds 2");
  // Refused from its shape, before a byte is read or allocated (the memory bound).
  expect_load_error({.oversize_rows = kMaxTrialRows + 1}, "dataset imu_gyr: 20000001 rows, more than the 20000000");
}

TEST(BroadLoader, ANonHdf5FileIsAnIoError) {
  const std::string path = temp_path("not.hdf5");
  std::ofstream(path) << "not HDF5\n";
  auto r = load_broad_trial(path);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().kind, ErrorKind::Io);
  EXPECT_EQ(r.error().device, path);
}

TEST(BroadLoader, ListsTrialsSortedAndRefusesAnEmptyDirectory) {
  const auto dir = std::filesystem::path(temp_path("listing"));
  std::filesystem::create_directories(dir);
  for (const char* f : {"10_b.hdf5", "02_a.hdf5", "notes.txt"}) std::ofstream(dir / f) << "x";
  auto r = list_broad_trials(dir.string());
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  ASSERT_EQ(r->size(), 2u);
  EXPECT_EQ(std::filesystem::path((*r)[0]).filename(), "02_a.hdf5");
  const auto empty = dir / "empty";
  std::filesystem::create_directories(empty);
  EXPECT_FALSE(list_broad_trials(empty.string()).ok());
  EXPECT_FALSE(list_broad_trials((dir / "absent").string()).ok());
}

TEST(BroadGroups, ParsedFromTrialsJsonAndAveragedPlainly) {
  const std::string path = temp_path("trials.json");
  std::ofstream(path) << R"({"groups": [{"name": "all_trials"}, {"name": "fast"}, {"name": "unused"}],
    "trials": {"a": {"groups": ["all_trials", "fast"]}, "b": {"groups": ["all_trials"]}}})";
  auto g = load_broad_groups(path);
  ASSERT_TRUE(g.ok()) << g.error().to_string();
  EXPECT_EQ(g->names, (std::vector<std::string>{"all_trials", "fast", "unused"}));
  const std::vector<TrialScore> scores = {{"a", {1.0, 0.5, 0.25, 10}}, {"b", {3.0, 2.5, 0.75, 20}}};
  const auto means = group_means(scores, *g);
  ASSERT_EQ(means.size(), 2u);  // "unused" has no trial
  EXPECT_EQ(means[0].name, "all_trials");
  EXPECT_EQ(means[0].trials, 2u);
  EXPECT_DOUBLE_EQ(means[0].mean.total_deg, 2.0);
  EXPECT_DOUBLE_EQ(means[0].mean.heading_deg, 1.5);
  EXPECT_DOUBLE_EQ(means[0].mean.inclination_deg, 0.5);
  EXPECT_EQ(means[1].name, "fast");
  EXPECT_DOUBLE_EQ(means[1].mean.total_deg, 1.0);
}

TEST(BroadGroups, ErrorsNameTheFileAndTheKey) {
  const std::string path = temp_path("bad_trials.json");
  std::ofstream(path) << R"({"groups": [{"name": "all_trials"}], "trials": {"a": {"groups": ["fast"]}}})";
  auto g = load_broad_groups(path);
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.error().device, path);
  EXPECT_NE(g.error().message.find("trials.a.groups"), std::string::npos) << g.error().message;
  std::ofstream(path) << "{ not json";
  EXPECT_EQ(load_broad_groups(path).error().kind, ErrorKind::Parse);
}

TEST(Sweep, RangesListsAndErrors) {
  auto r = parse_sweep("madgwick.beta_rad_s=0.02:0.02:0.1");
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_EQ(r->filter, "madgwick");
  EXPECT_EQ(r->param, "beta_rad_s");
  ASSERT_EQ(r->values.size(), 5u);  // the stop value included despite rounding
  EXPECT_DOUBLE_EQ(r->values.back(), 0.1);
  auto l = parse_sweep("vqf.tau_acc_s=2,3.5,5");
  ASSERT_TRUE(l.ok());
  EXPECT_EQ(l->values, (std::vector<double>{2.0, 3.5, 5.0}));
  for (const char* bad : {"beta=1:1:2", "madgwick.beta", "madgwick.beta=1:0:2", "madgwick.beta=2:1:1",
                          "madgwick.beta=1:x:2", "madgwick.beta=1,,2", ".beta=1"})
    EXPECT_FALSE(parse_sweep(bad).ok()) << bad;
}

TEST(Sweep, GridIsEveryCombination) {
  const auto grid = sweep_grid({{"vqf", "a", {1, 2}}, {"vqf", "b", {10, 20, 30}}});
  ASSERT_EQ(grid.size(), 6u);
  EXPECT_EQ(grid[0], (std::map<std::string, double>{{"a", 1}, {"b", 10}}));
  EXPECT_EQ(grid[5], (std::map<std::string, double>{{"a", 2}, {"b", 30}}));
}

TEST(Evaluate, ScoresEveryTrialInOrderOnTwoThreads) {
  // Trial i's reference is the truth turned by i + 1 degrees of heading; an
  // estimator that returns the truth has exactly that heading RMSE.
  std::vector<BroadTrial> trials;
  for (int i = 0; i < 5; ++i)
    trials.push_back(test::synthetic_trial("t" + std::to_string(i), 20.0, deg_to_rad(i + 1.0)));
  const Estimator truth = [](const BroadTrial& t) -> Result<Rmse> {
    const BroadTrial clean = test::synthetic_trial(t.name, t.sampling_rate_hz);
    std::vector<Quat> q = clean.opt_quat;
    for (auto& x : q)
      if (std::isnan(x.w())) x = Quat::Identity();  // rows the metric leaves out
    return broad_rmse(q, t.opt_quat, t.movement);
  };
  for (unsigned threads : {1u, 2u}) {
    auto r = evaluate(trials, truth, threads);
    ASSERT_TRUE(r.ok()) << r.error().to_string();
    ASSERT_EQ(r->size(), 5u);
    for (int i = 0; i < 5; ++i) {
      EXPECT_EQ((*r)[i].trial, "t" + std::to_string(i));
      EXPECT_NEAR((*r)[i].rmse.heading_deg, i + 1.0, 1e-9);
      EXPECT_NEAR((*r)[i].rmse.inclination_deg, 0.0, 1e-5);  // acos near 1: ~1e-6° of rounding
    }
    EXPECT_NEAR(mean_rmse(*r).heading_deg, 3.0, 1e-9);
  }
}

TEST(Evaluate, AnEstimatorErrorNamesTheTrial) {
  std::vector<BroadTrial> trials = {test::synthetic_trial("good", 20.0), test::synthetic_trial("bad", 20.0)};
  const Estimator failing = [](const BroadTrial& t) -> Result<Rmse> {
    if (t.name == "bad") return make_error(ErrorKind::InvalidArgument, "refused");
    return broad_rmse(t.opt_quat, t.opt_quat, t.movement);
  };
  auto r = evaluate(trials, failing, 2);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().device, "bad");
}

}  // namespace
}  // namespace imulab::eval
