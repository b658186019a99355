// The emulated stick's command-line specs (sim::parse_attitude, parse_turn):
// the accepted forms, the range edges of the configuration file's and the
// gyroscope's limits, and a one-line error naming the option for the rest.
#include <gtest/gtest.h>

#include "sim/stick.hpp"

using namespace imulab;
using namespace imulab::sim;

namespace {

void expect_refused(const Result<Attitude>& r, const std::string& text, const std::string& says) {
  ASSERT_FALSE(r.ok()) << text;
  EXPECT_EQ(r.error().kind, ErrorKind::InvalidArgument);
  EXPECT_EQ(r.error().message.rfind("--attitude '" + text + "' ", 0), 0u) << r.error().message;
  EXPECT_NE(r.error().message.find(says), std::string::npos) << r.error().message;
  EXPECT_EQ(r.error().message.find('\n'), std::string::npos);
}

void expect_refused(const Result<Turn>& r, const std::string& text, const std::string& says) {
  ASSERT_FALSE(r.ok()) << text;
  EXPECT_EQ(r.error().kind, ErrorKind::InvalidArgument);
  EXPECT_EQ(r.error().message.rfind("--turn '" + text + "' ", 0), 0u) << r.error().message;
  EXPECT_NE(r.error().message.find(says), std::string::npos) << r.error().message;
}

}  // namespace

TEST(CliSpecs, AttitudeIsRollPitchHeadingInDegrees) {
  const auto a = parse_attitude("20,-35,123");
  ASSERT_TRUE(a.ok()) << a.error().to_string();
  EXPECT_EQ(a->roll_deg, 20.0);
  EXPECT_EQ(a->pitch_deg, -35.0);
  EXPECT_EQ(a->heading_deg, 123.0);
  // Blanks after the commas, as a person types them; the range edges themselves.
  const auto edges = parse_attitude("-180, 90, -360");
  ASSERT_TRUE(edges.ok()) << edges.error().to_string();
  EXPECT_EQ(edges->heading_deg, -360.0);
  ASSERT_TRUE(parse_attitude("180,-90,360").ok());
}

TEST(CliSpecs, AttitudeOutsideTheConfigFilesRangesOrMalformedIsRefused) {
  for (const std::string t : {"180.001,0,0", "-180.5,0,0"}) expect_refused(parse_attitude(t), t, "roll must be in [-180, 180]");
  for (const std::string t : {"0,90.5,0", "0,-91,0"}) expect_refused(parse_attitude(t), t, "pitch in [-90, 90]");
  for (const std::string t : {"0,0,361", "0,0,-360.01"}) expect_refused(parse_attitude(t), t, "heading in [-360, 360]");
  for (const std::string t : {"1,2", "1,2,3,4", "", "1,,3", "1,2,3,", "1;2;3", "a,b,c", "0,0,nan", "0,0,inf", "1,2,3x"})
    expect_refused(parse_attitude(t), t, "must be ROLL,PITCH,HEADING");
}

TEST(CliSpecs, TurnIsAnAxisARateAndAnOptionalStart) {
  const auto t = parse_turn("z,40,12");
  ASSERT_TRUE(t.ok()) << t.error().to_string();
  EXPECT_EQ(t->axis, 'z');
  EXPECT_EQ(t->board_axis, Vec3::UnitZ());
  EXPECT_EQ(t->rate_dps, 40.0);
  EXPECT_EQ(t->start_s, 12.0);
  const auto x = parse_turn("X,-2000");  // either case; the gyroscope's full scale itself; from 0 s
  ASSERT_TRUE(x.ok()) << x.error().to_string();
  EXPECT_EQ(x->axis, 'x');
  EXPECT_EQ(x->board_axis, Vec3::UnitX());
  EXPECT_EQ(x->rate_dps, -2000.0);
  EXPECT_EQ(x->start_s, 0.0);
  const auto y = parse_turn(" y , 0.5 , 1e8 ");
  ASSERT_TRUE(y.ok()) << y.error().to_string();
  EXPECT_EQ(y->board_axis, Vec3::UnitY());
  EXPECT_EQ(y->start_s, kMaxTurnStart_s);
}

TEST(CliSpecs, TurnBeyondTheGyroscopeOrTheClockOrMalformedIsRefused) {
  expect_refused(parse_turn("q,40"), "q,40", "names no board axis");
  for (const std::string t : {"z,2000.5", "z,-2001"}) expect_refused(parse_turn(t), t, "within ±2000 °/s");
  // 1e300 s was accepted before the bound and overflowed from_seconds (a double
  // beyond int64 cast to int64: undefined behaviour) when the turntable started.
  for (const std::string t : {"z,40,-1", "z,40,1.0001e8", "z,40,1e300"}) expect_refused(parse_turn(t), t, "start time must be in [0, 1e8] s");
  for (const std::string t : {"z", "z,", "z,40,", "z,40,1,2", "zz,40", ",40", "z,fast", "z,nan", "z,40,inf", ""})
    expect_refused(parse_turn(t), t, "must be AXIS,DPS[,START_S]");
}
