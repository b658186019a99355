// The evaluator on the shared BROAD trials (../shared/data/broad), when
// they are there: the loader on the real files, and the metric against the
// numbers issue 5 measured with the reference implementations on the same
// 15 trials (VQF reference C++ with defaults 2.697° total / 0.608°
// inclination; Madgwick β = 0.12: 5.292° / 2.686°).
#include <gtest/gtest.h>

#include <filesystem>

#include "eval/broad.hpp"
#include "eval/evaluate.hpp"
#include "fusion/registry.hpp"

namespace imulab::eval {
namespace {

const std::string kDir = std::string(IMULAB_SHARED_DATA_DIR) + "/broad";

class SharedBroad : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!std::filesystem::is_directory(kDir)) return;
    auto files = list_broad_trials(kDir);
    ASSERT_TRUE(files.ok()) << files.error().to_string();
    for (const auto& f : *files) {
      auto t = load_broad_trial(f);
      ASSERT_TRUE(t.ok()) << t.error().to_string();
      trials_.push_back(std::move(*t));
    }
  }
  void SetUp() override {
    if (!std::filesystem::is_directory(kDir)) GTEST_SKIP() << "no shared BROAD data at " << kDir;
  }
  static Rmse mean_of(const std::string& filter, const fusion::ParamMap& params) {
    const Estimator est = [&](const BroadTrial& t) -> Result<Rmse> {
      IMULAB_TRY_ASSIGN(auto f, fusion::make_filter(filter, 1.0 / t.sampling_rate_hz, params));
      return score_causal(*f, t);
    };
    auto r = evaluate(trials_, est, 2);
    EXPECT_TRUE(r.ok()) << r.error().to_string();
    return r.ok() ? mean_rmse(*r) : Rmse{};
  }
  static inline std::vector<BroadTrial> trials_;
};

TEST_F(SharedBroad, LoadsTheFifteenTrialsAsTheReadmeDescribes) {
  ASSERT_EQ(trials_.size(), 15u);
  for (const auto& t : trials_) {
    EXPECT_NEAR(t.sampling_rate_hz, 2000.0 / 7.0, 1e-9) << t.name;
    EXPECT_GT(t.size(), 40000u) << t.name;
    size_t moving = 0, lost = 0;
    for (size_t i = 0; i < t.size(); ++i) {
      moving += t.movement[i];
      lost += std::isnan(t.opt_quat[i].w());
    }
    EXPECT_GT(moving, t.size() / 3) << t.name;  // movement in the middle, rest at both ends
    EXPECT_LT(moving, t.size()) << t.name;
    EXPECT_LT(lost, t.size() / 10) << t.name;
    // At rest at the start the specific force is gravity, +1 g (its first second's mean).
    Vec3 mean = Vec3::Zero();
    for (size_t i = 0; i < 285; ++i) mean += t.acc_mps2[i] / 285.0;
    EXPECT_NEAR(mean.norm(), 9.81, 0.1) << t.name;
  }
  auto groups = load_broad_groups(kDir + "/trials.json");
  ASSERT_TRUE(groups.ok()) << groups.error().to_string();
  EXPECT_EQ(groups->groups_of_trial.size(), 39u);
}

TEST_F(SharedBroad, VqfWithThePaperDefaultsIsAtLeastAsGoodAsTheReferenceImplementation) {
  const Rmse m = mean_of("vqf", {});
  EXPECT_LE(m.total_deg, 2.697);
  EXPECT_LE(m.inclination_deg, 0.608);
}

TEST_F(SharedBroad, MadgwickAtTheBenchmarksBetaMatchesTheReferenceNumbers) {
  // Same data, same metric, nearly the same filter: the reference ran the
  // widely copied C code, which misses a factor 2 in its field reference
  // (madgwick.hpp); this one has it. Measured here: 5.52° / 2.94°. A wrong
  // metric (axes, quaternion order, conjugate on the wrong side) or loader
  // is off by far more than half a degree.
  const Rmse m = mean_of("madgwick", {{"beta_rad_s", 0.12}});
  EXPECT_NEAR(m.total_deg, 5.292, 0.5);
  EXPECT_NEAR(m.inclination_deg, 2.686, 0.5);
}

}  // namespace
}  // namespace imulab::eval
