// The rig plans: keyframes and windows, their JSON form (what a recording's
// header carries), and turns that are constant-rate about one board axis.
#include <gtest/gtest.h>

#include <cmath>

#include "core/units.hpp"
#include "study/experiment.hpp"
#include "study/plan.hpp"

using namespace imulab;
using namespace imulab::study;

TEST(StudyPlan, TurnAboutIsAConstantRateTurnAboutTheBoardAxis) {
  PlanBuilder b(Quat::Identity());
  b.hold(1.0);
  const Window w = b.turn_about(Vec3::UnitX(), 360.0, 10.0, "x", "turn", nlohmann::json{{"rate_dps", 10.0}});
  EXPECT_NEAR(w.end_s() - w.start_s(), 36.0, 1e-9);
  const Plan p = b.build();
  const auto motion = p.motion();
  for (double s : {0.5, 9.0, 17.0, 22.5, 35.0}) {
    const auto st = motion->at(from_seconds(1.0 + s));
    const Eigen::AngleAxisd aa(st.orientation);
    // Angle turned so far, and the rate about +x.
    const double turned = std::fmod(10.0 * s, 360.0);
    const double got = units::rad_to_deg(aa.angle()) * (aa.axis().x() >= 0 ? 1.0 : -1.0);
    EXPECT_NEAR(wrap180(got - turned), 0.0, 1e-6) << s;
    EXPECT_NEAR(units::rad_to_deg(st.angular_rate_rad_s.x()), 10.0, 1e-6);
  }
}

TEST(StudyPlan, JsonRoundTripKeepsKeyframesAndWindows) {
  PlanBuilder b(sim::attitude_from_euler_deg(10, -20, 30));
  b.hold(2.0, "rest", "still", nlohmann::json{{"angle_deg", -30.0}});
  b.append(sim::six_position_test(), "six", 3.0);
  b.record_from_now();
  b.move_to(Quat::Identity(), 2.0);
  const Plan p = b.build();
  auto back = plan_from_json(nlohmann::json::parse(to_json(p).dump()));
  ASSERT_TRUE(back.ok()) << back.error().to_string();
  ASSERT_EQ(back->keys.size(), p.keys.size());
  for (size_t i = 0; i < p.keys.size(); ++i) {
    EXPECT_EQ(back->keys[i].t, p.keys[i].t);
    EXPECT_EQ(back->keys[i].orientation.coeffs(), p.keys[i].orientation.coeffs());
  }
  ASSERT_EQ(back->windows.size(), 7u);  // the rest and the six positions
  EXPECT_EQ(back->in_phase("six").size(), 6u);
  EXPECT_EQ(back->windows[0].ref.at("angle_deg").get<double>(), -30.0);
  EXPECT_EQ(back->record_from, p.record_from);
  EXPECT_EQ(back->duration, p.duration);
  // The six positions' windows hold the pose: X+ is the x axis up.
  const auto six = back->in_phase("six");
  const auto up = six[0]->ref.at("up");
  EXPECT_NEAR(up[0].get<double>(), 1.0, 1e-9);
  const auto q = back->motion()->at((six[0]->start + six[0]->end) / 2).orientation;
  EXPECT_NEAR((q * Vec3::UnitX()).z(), 1.0, 1e-9);
}

TEST(StudyPlan, BadJsonIsRefused) {
  EXPECT_FALSE(plan_from_json(nlohmann::json::object()).ok());
  EXPECT_FALSE(plan_from_json(nlohmann::json{{"keys", nlohmann::json::array()}, {"windows", nlohmann::json::array()},
                                             {"record_from_ns", 0}, {"duration_ns", 0}})
                   .ok());
  EXPECT_FALSE(plan_from_json(nlohmann::json{{"keys", {{5, 1, 0, 0, 0}, {3, 1, 0, 0, 0}}},
                                             {"windows", nlohmann::json::array()}, {"record_from_ns", 0},
                                             {"duration_ns", 0}})
                   .ok());
}
