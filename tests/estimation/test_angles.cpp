// The angle formulas against hand-computed values (thesis §5.2, Tables 5-6,
// SPEC §1) and at their edges: ±90°, ±180°, zero vectors, NaN/inf.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "estimation/angles.hpp"
#include "estimation/low_pass.hpp"
#include "sim/wmm/wmm.hpp"

using namespace imulab;
using namespace imulab::estimation;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kTight = 1e-12;

double deg(double rad) { return rad * 180.0 / M_PI; }
double rad(double d) { return d * M_PI / 180.0; }

template <class T>
void expect_invalid(const Result<T>& r, const char* what) {
  ASSERT_FALSE(r.ok()) << what << ": expected an error";
  EXPECT_EQ(r.error().kind, ErrorKind::InvalidArgument) << what;
  EXPECT_FALSE(r.error().message.empty()) << what;
}

}  // namespace

// ------------------------------------------------------------------ units --

TEST(Units, CountsToGDividesBySensitivityAndGToMps2UsesStandardGravity) {
  auto g = counts_to_g({256, -128, 512}, 256.0);  // ADXL345 ±2 g 10-bit: 256 LSB/g
  ASSERT_TRUE(g.ok());
  EXPECT_DOUBLE_EQ(g->x(), 1.0);
  EXPECT_DOUBLE_EQ(g->y(), -0.5);
  EXPECT_DOUBLE_EQ(g->z(), 2.0);
  EXPECT_DOUBLE_EQ(g_to_mps2(Vec3(1, 0, -2)).x(), 9.80665);
  EXPECT_DOUBLE_EQ(g_to_mps2(Vec3(1, 0, -2)).z(), -19.6133);
  expect_invalid(counts_to_g({1, 2, 3}, 0.0), "zero sensitivity");
  expect_invalid(counts_to_g({1, 2, 3}, kNaN), "NaN sensitivity");
}

// ---------------------------------------------------------------- low-pass --

TEST(LowPass, ThesisAlphaOnAStepFollowsOneMinus065ToTheN) {
  auto f = LowPassFilter::create();
  ASSERT_TRUE(f.ok());
  EXPECT_DOUBLE_EQ(f->params().alpha, 0.35);
  auto y0 = f->update(Vec3::Zero());  // the first sample initialises
  ASSERT_TRUE(y0.ok());
  EXPECT_EQ(*y0, Vec3::Zero());
  // y_n = 1 - 0.65^n after a unit step: 0.35, 0.5775, 0.725375
  const double expected[] = {0.35, 0.5775, 0.725375};
  for (double e : expected) {
    auto y = f->update(Vec3(1, -2, 4));
    ASSERT_TRUE(y.ok());
    EXPECT_NEAR(y->x(), e, kTight);
    EXPECT_NEAR(y->y(), -2 * e, kTight);
    EXPECT_NEAR(y->z(), 4 * e, kTight);
  }
}

TEST(LowPass, FirstSampleInitialisesTheState) {
  auto f = LowPassFilter::create();
  ASSERT_TRUE(f.ok());
  EXPECT_FALSE(f->state().initialised);
  auto y = f->update(Vec3(0.1, 0.2, 1.0));
  ASSERT_TRUE(y.ok());
  EXPECT_EQ(*y, Vec3(0.1, 0.2, 1.0));
  EXPECT_TRUE(f->state().initialised);
}

TEST(LowPass, WhiteNoiseStdShrinksBySqrtAlphaOverTwoMinusAlpha) {
  // Steady-state variance of y = αx + (1-α)y' for white x: α/(2-α) of x's.
  // At α = 0.35 that is a 54 % cut of σ; the thesis's "42 %" was for its
  // chip's noise, which was not white. Seeded.
  auto f = LowPassFilter::create();
  ASSERT_TRUE(f.ok());
  std::mt19937_64 rng(42);
  std::normal_distribution<double> n;
  double s2 = 0;
  const int count = 200000;
  for (int i = 0; i < count; ++i) {
    auto y = f->update(Vec3(n(rng), 0, 0));
    ASSERT_TRUE(y.ok());
    if (i > 100) s2 += y->x() * y->x();
  }
  const double ratio = std::sqrt(s2 / (count - 101));
  EXPECT_NEAR(ratio, std::sqrt(0.35 / 1.65), 0.01);
}

TEST(LowPass, BadAlphaAndNonFiniteInputAreErrorsAndKeepTheState) {
  expect_invalid(LowPassFilter::create({0.0}), "alpha 0");
  expect_invalid(LowPassFilter::create({1.5}), "alpha 1.5");
  expect_invalid(LowPassFilter::create({kNaN}), "alpha NaN");
  auto f = LowPassFilter::create();
  ASSERT_TRUE(f.ok());
  ASSERT_TRUE(f->update(Vec3(1, 1, 1)).ok());
  expect_invalid(f->update(Vec3(kNaN, 0, 0)), "NaN sample");
  expect_invalid(f->update(Vec3(0, kInf, 0)), "inf sample");
  EXPECT_EQ(f->state().y, Vec3(1, 1, 1));
}

// ------------------------------------------------------------ wrap, quantise --

TEST(Wrap, HalfOpenRangesAtTheirEdges) {
  struct Case {
    double in, zero_to_360, pm180;
  };
  const Case cases[] = {{0, 0, 0},       {10, 10, 10},     {370, 10, 10},     {-10, 350, -10},
                        {360, 0, 0},     {-360, 0, 0},     {180, 180, -180},  {-180, 180, -180},
                        {540, 180, -180}, {179.5, 179.5, 179.5}, {-179.5, 180.5, -179.5}, {720.25, 0.25, 0.25},
                        {-1e-18, 0, 0}};
  for (const auto& c : cases) {
    auto a = wrap_deg(c.in, AngleRange::ZeroTo360);
    auto b = wrap_deg(c.in, AngleRange::PlusMinus180);
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_NEAR(*a, c.zero_to_360, 1e-12) << c.in;
    EXPECT_NEAR(*b, c.pm180, 1e-12) << c.in;
    EXPECT_GE(*a, 0.0);
    EXPECT_LT(*a, 360.0);
    EXPECT_GE(*b, -180.0);
    EXPECT_LT(*b, 180.0);
  }
  expect_invalid(wrap_deg(kNaN, AngleRange::ZeroTo360), "NaN");
  expect_invalid(wrap_deg(-kInf, AngleRange::PlusMinus180), "-inf");
}

TEST(Quantise, NearestAndFloorTo5And10Degrees) {
  EXPECT_DOUBLE_EQ(*quantise_deg(12.4, 5), 10);
  EXPECT_DOUBLE_EQ(*quantise_deg(12.5, 5), 15);  // C round(): half away from zero
  EXPECT_DOUBLE_EQ(*quantise_deg(7.49, 5), 5);
  EXPECT_DOUBLE_EQ(*quantise_deg(-2.4, 5), 0);
  EXPECT_DOUBLE_EQ(*quantise_deg(-2.6, 5), -5);
  EXPECT_DOUBLE_EQ(*quantise_deg(44.9, 10), 40);
  EXPECT_DOUBLE_EQ(*quantise_deg(45.0, 10), 50);
  EXPECT_DOUBLE_EQ(*quantise_deg(14.9, 5, QuantiseMode::Floor), 10);
  EXPECT_DOUBLE_EQ(*quantise_deg(359.9, 10, QuantiseMode::Floor), 350);
  expect_invalid(quantise_deg(10, 0), "step 0");
  expect_invalid(quantise_deg(10, -5), "negative step");
  expect_invalid(quantise_deg(kNaN, 5), "NaN angle");
}

// --------------------------------------------------------- thesis's tilt ---

TEST(ThesisTilt, TwoAxisFormulasByHand) {
  // angle_x = atan(a_y / a_z), angle_y = atan(a_x / a_z)
  auto t = tilt_two_axis_deg(Vec3(std::sqrt(3.0), 1, 1));
  ASSERT_TRUE(t.ok());
  EXPECT_NEAR(t->angle_x_deg, 45.0, kTight);
  EXPECT_NEAR(t->angle_y_deg, 60.0, kTight);
  auto u = tilt_two_axis_deg(Vec3(-1, 0.5, -1));
  ASSERT_TRUE(u.ok());
  EXPECT_NEAR(u->angle_x_deg, deg(std::atan(-0.5)), kTight);  // -26.565°: the printed formula folds
  EXPECT_NEAR(u->angle_y_deg, 45.0, kTight);
  auto v = tilt_two_axis_deg(Vec3(-1, 0.5, -1), AtanExtension::FullTurnFromSignOfZ);
  ASSERT_TRUE(v.ok());
  EXPECT_NEAR(v->angle_x_deg, 180.0 + deg(std::atan(-0.5)), kTight);  // 153.435° = atan2(0.5, -1)
  EXPECT_NEAR(v->angle_y_deg, 225.0, kTight);                          // atan2(-1, -1) wrapped
}

TEST(ThesisTilt, ThreeAxisFormulasByHand) {
  // angle_x = atan(a_y / sqrt(a_x² + a_z²)), angle_y = atan(a_x / sqrt(a_y² + a_z²))
  auto t = tilt_three_axis_deg(Vec3(1, 1, 1));
  ASSERT_TRUE(t.ok());
  EXPECT_NEAR(t->angle_x_deg, deg(std::atan(1 / std::sqrt(2.0))), kTight);  // 35.264°
  EXPECT_NEAR(t->angle_y_deg, 35.26438968275466, 1e-12);
  auto r = tilt_three_axis_deg(Vec3(0, 0.5, std::sqrt(3.0) / 2));
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r->angle_x_deg, 30.0, kTight);
  EXPECT_NEAR(r->angle_y_deg, 0.0, kTight);
  // Tilted about x alone the three-axis formula equals the two-axis one (thesis §5.2).
  auto two = tilt_two_axis_deg(Vec3(0, 0.5, std::sqrt(3.0) / 2));
  EXPECT_NEAR(two->angle_x_deg, r->angle_x_deg, kTight);
}

TEST(ThesisTilt, FullTurnAboutXFromTheSignOfZ) {
  // A turn about x by r: a = (0, sin r, cos r). atan alone folds; with the
  // sign of a_z both formulas give r over the whole turn.
  for (int r = 0; r < 360; r += 5) {
    const Vec3 a(0, std::sin(rad(r)), std::cos(rad(r)));
    for (auto formula : {ThesisTiltFormula::TwoAxis, ThesisTiltFormula::ThreeAxis}) {
      ThesisTiltOptions o;
      o.formula = formula;
      auto t = thesis_tilt_deg(a, o);
      ASSERT_TRUE(t.ok()) << r;
      EXPECT_NEAR(t->angle_x_deg, r, 1e-9) << r;
      o.range = AngleRange::PlusMinus180;
      auto s = thesis_tilt_deg(a, o);
      ASSERT_TRUE(s.ok()) << r;
      EXPECT_NEAR(s->angle_x_deg, r >= 180 ? r - 360 : r, 1e-9) << r;
    }
  }
  // Without the extension, 120° reads as the fold: 60° (three-axis), -60° (two-axis).
  const Vec3 a120(0, std::sin(rad(120)), std::cos(rad(120)));
  EXPECT_NEAR(tilt_three_axis_deg(a120)->angle_x_deg, 60.0, 1e-9);
  EXPECT_NEAR(tilt_two_axis_deg(a120)->angle_x_deg, -60.0, 1e-9);
}

TEST(ThesisTilt, PipelineQuantisesAndWrapsAgain) {
  ThesisTiltOptions o;
  o.quantise_step_deg = 10;
  const Vec3 a358(0, std::sin(rad(358)), std::cos(rad(358)));
  EXPECT_NEAR(thesis_tilt_deg(a358, o)->angle_x_deg, 0.0, 1e-12);  // 358 -> 360 -> 0
  o.quantise_step_deg = 5;
  const Vec3 a33(0, std::sin(rad(33)), std::cos(rad(33)));
  EXPECT_NEAR(thesis_tilt_deg(a33, o)->angle_x_deg, 35.0, 1e-12);
  o.quantise_mode = QuantiseMode::Floor;
  EXPECT_NEAR(thesis_tilt_deg(a33, o)->angle_x_deg, 30.0, 1e-12);
}

TEST(ThesisTilt, EdgesNinetyDegreesZeroAndNonFinite) {
  // a_z = 0: atan(±inf) = ±90°, as the thesis's C would give.
  auto t = tilt_two_axis_deg(Vec3(1, -1, 0));
  ASSERT_TRUE(t.ok());
  EXPECT_DOUBLE_EQ(t->angle_x_deg, -90.0);
  EXPECT_DOUBLE_EQ(t->angle_y_deg, 90.0);
  auto u = tilt_three_axis_deg(Vec3(0, 1, 0));  // on its side: angle_x 90, angle_y atan(0/1) = 0
  ASSERT_TRUE(u.ok());
  EXPECT_DOUBLE_EQ(u->angle_x_deg, 90.0);
  EXPECT_DOUBLE_EQ(u->angle_y_deg, 0.0);
  // Undefined: 0/0 in a formula.
  expect_invalid(tilt_two_axis_deg(Vec3(0, 1, 0)), "two-axis angle_y at a = (0, 1, 0)");
  expect_invalid(tilt_two_axis_deg(Vec3::Zero()), "zero acceleration (two-axis)");
  expect_invalid(tilt_three_axis_deg(Vec3::Zero()), "zero acceleration (three-axis)");
  expect_invalid(tilt_three_axis_deg(Vec3(kNaN, 0, 1)), "NaN");
  expect_invalid(tilt_two_axis_deg(Vec3(0, kInf, 1)), "inf");
  expect_invalid(thesis_tilt_deg(Vec3(0, 0, kNaN)), "NaN in pipeline");
}

// ------------------------------------------------------------ roll, pitch --

TEST(RollPitch, AerospaceAnglesByHand) {
  struct Case {
    Vec3 a;
    double roll, pitch;
  };
  const double s30 = 0.5, c30 = std::sqrt(3.0) / 2;
  const Case cases[] = {
      {Vec3(0, 0, 1), 0, 0},
      {Vec3(0, 1, 0), 90, 0},              // right side down by 90°: +g on y (left side up)
      {Vec3(0, -1, 0), -90, 0},
      {Vec3(0, 0, -1), -180, 0},           // upside down: [-180, 180), so -180
      {Vec3(0, -0.0, -1), -180, 0},
      {Vec3(s30, 0, c30), 0, 30},          // nose up 30°
      {Vec3(-s30, 0, c30), 0, -30},
      // g (sin p, cos p sin r, cos p cos r) at roll 30, pitch 30
      {Vec3(s30, c30 * s30, c30 * c30), 30, 30},
      {Vec3(s30, -c30 * c30, -c30 * s30), -120, 30},
  };
  for (const auto& c : cases) {
    auto rp = roll_pitch_deg(c.a * 9.8);
    ASSERT_TRUE(rp.ok());
    EXPECT_NEAR(rp->roll_deg, c.roll, 1e-9) << c.a.transpose();
    EXPECT_NEAR(rp->pitch_deg, c.pitch, 1e-9) << c.a.transpose();
    EXPECT_TRUE(rp->roll_defined);
  }
}

TEST(RollPitch, NearPitchNinetyRollIsHeldAndFlaggedNeverNaN) {
  auto up = roll_pitch_deg(Vec3(9.8, 0, 0), {}, 12.5);
  ASSERT_TRUE(up.ok());
  EXPECT_DOUBLE_EQ(up->pitch_deg, 90.0);
  EXPECT_FALSE(up->roll_defined);
  EXPECT_DOUBLE_EQ(up->roll_deg, 12.5);
  auto down = roll_pitch_deg(Vec3(-1, 0, 0));
  ASSERT_TRUE(down.ok());
  EXPECT_DOUBLE_EQ(down->pitch_deg, -90.0);
  EXPECT_FALSE(down->roll_defined);
  EXPECT_DOUBLE_EQ(down->roll_deg, 0.0);
  // Inside the 1° band (pitch 89.5°) undefined; outside (88°) defined.
  auto in_band = roll_pitch_deg(Vec3(std::sin(rad(89.5)), 0, std::cos(rad(89.5))));
  EXPECT_FALSE(in_band->roll_defined);
  EXPECT_NEAR(in_band->pitch_deg, 89.5, 1e-9);
  auto outside = roll_pitch_deg(Vec3(std::sin(rad(88)), std::cos(rad(88)) * std::sin(rad(40)),
                                     std::cos(rad(88)) * std::cos(rad(40))));
  EXPECT_TRUE(outside->roll_defined);
  EXPECT_NEAR(outside->roll_deg, 40.0, 1e-9);
  // Zero band: even a = exactly along x gives a defined-but-held answer, not NaN.
  auto zero_band = roll_pitch_deg(Vec3(1, 0, 0), {0.0});
  ASSERT_TRUE(zero_band.ok());
  EXPECT_FALSE(zero_band->roll_defined);
}

TEST(RollPitch, ZeroAndNonFiniteAccelerationAreErrors) {
  expect_invalid(roll_pitch_deg(Vec3::Zero()), "free fall");
  expect_invalid(roll_pitch_deg(Vec3(kNaN, 0, 9.8)), "NaN");
  expect_invalid(roll_pitch_deg(Vec3(0, 0, kInf)), "inf");
  expect_invalid(roll_pitch_deg(Vec3(0, 0, 1), {}, kNaN), "NaN held roll");
  expect_invalid(roll_pitch_deg(Vec3(0, 0, 1), {90.0}), "band 90");
}

// ----------------------------------------------------------------- heading --

TEST(Heading, ClockwiseFromNorthWithYLeft) {
  // Field (H cos h, H sin h) in (x, y) for a nose h clockwise from magnetic north.
  struct Case {
    Vec3 b;
    double heading;
  };
  const Case cases[] = {{Vec3(20, 0, -40), 0},   {Vec3(0, 20, -40), 90},   {Vec3(-20, 0, -40), 180},
                        {Vec3(0, -20, -40), 270}, {Vec3(10, 10, 0), 45},   {Vec3(10, -10, 5), 315}};
  for (const auto& c : cases) {
    auto h = heading_deg(c.b);
    ASSERT_TRUE(h.ok());
    EXPECT_NEAR(*h, c.heading, 1e-12) << c.b.transpose();
  }
  // Corrected by the thesis's Teruel 2016 declination, 0°14' W: true = magnetic - 0.2333°.
  EXPECT_NEAR(kTeruel2016Declination_deg, -0.23333333333333334, 1e-15);
  EXPECT_NEAR(*heading_deg(Vec3(20, 0, 0), kTeruel2016Declination_deg), 360.0 - 14.0 / 60.0, 1e-12);
  EXPECT_NEAR(*heading_deg(Vec3(20, 0, 0), kTeruel2016Declination_deg, AngleRange::PlusMinus180), -14.0 / 60.0,
              1e-12);
  EXPECT_NEAR(*heading_deg(Vec3(-20, -0.0, 0), 0.0, AngleRange::PlusMinus180), -180.0, 1e-12);
}

TEST(Heading, ZeroHorizontalFieldAndNonFiniteAreErrors) {
  expect_invalid(heading_deg(Vec3(0, 0, 45)), "vertical field");
  expect_invalid(heading_deg(Vec3::Zero()), "zero field");
  expect_invalid(heading_deg(Vec3(kNaN, 1, 0)), "NaN field");
  expect_invalid(heading_deg(Vec3(1, 1, 0), kNaN), "NaN declination");
  expect_invalid(tilt_compensated_heading_deg(Vec3::Zero(), 0, 0), "zero field, compensated");
  expect_invalid(tilt_compensated_heading_deg(Vec3(1, 0, 0), Vec3::Zero()), "zero acceleration, compensated");
  expect_invalid(tilt_compensated_heading_deg(Vec3(1, 0, 0), kNaN, 0), "NaN roll");
  // Field along the levelled vertical: at roll 90° a field on board -y is vertical.
  expect_invalid(tilt_compensated_heading_deg(Vec3(0, -30, 0), 90, 0), "vertical once levelled");
}

TEST(TiltCompensatedHeading, ByHandAtRollAndPitchNinety) {
  // Level-frame field b_h = (cos 30°, sin 30°, -1.5): heading 30°.
  const Vec3 bh(std::cos(rad(30)), std::sin(rad(30)), -1.5);
  // Roll 90 (right side down): board b = Rx(-90) b_h = (Hx, Hz, -Hy).
  EXPECT_NEAR(*tilt_compensated_heading_deg(Vec3(bh.x(), bh.z(), -bh.y()), 90, 0), 30.0, 1e-9);
  // Pitch 90 (nose up): board b = Ry(90) b_h = (Hz, Hy, -Hx).
  EXPECT_NEAR(*tilt_compensated_heading_deg(Vec3(bh.z(), bh.y(), -bh.x()), 0, 90), 30.0, 1e-9);
  // Level: the same as heading_deg.
  EXPECT_NEAR(*tilt_compensated_heading_deg(bh, 0, 0), *heading_deg(bh), 1e-12);
  // Roll 90 uncompensated would be wrong by far: atan2(-1.5, 0.866) = -60°.
  EXPECT_NEAR(*heading_deg(Vec3(bh.x(), bh.z(), -bh.y()), 0, AngleRange::PlusMinus180), -60.0, 1e-9);
}

TEST(RotatedAngle, HeadingNowMinusHeadingAtStartWrapped) {
  EXPECT_NEAR(*rotated_angle_deg(10, 350), 20, 1e-12);
  EXPECT_NEAR(*rotated_angle_deg(350, 10), -20, 1e-12);
  EXPECT_NEAR(*rotated_angle_deg(350, 10, AngleRange::ZeroTo360), 340, 1e-12);
  EXPECT_NEAR(*rotated_angle_deg(190, 10), -180, 1e-12);
  expect_invalid(rotated_angle_deg(kNaN, 0), "NaN now");
  expect_invalid(rotated_angle_deg(0, kInf), "inf start");
}

// -------------------------------------------------------------- declination --

TEST(Declination, ThesisYearIsOutsideWmm2025SoItIsAGivenConstant) {
  const double lat = 40.0 + 24.0 / 60 + 44.0 / 3600, lon = -(1.0 + 6.0 / 60 + 23.0 / 3600);
  auto d2016 = wmm_declination_deg(lat, lon, 0.915, 2016.4);
  ASSERT_FALSE(d2016.ok());
  EXPECT_NE(d2016.error().to_string().find("WMM2025"), std::string::npos) << d2016.error().to_string();
  auto d2026 = wmm_declination_deg(lat, lon, 0.915, 2026.0);
  ASSERT_TRUE(d2026.ok()) << d2026.error().to_string();
  // Independent truth: the IGN's 0°14' W for 2016 (thesis §4) and the
  // eastward secular change over Iberia. WMM2025's own rate carried back
  // ten years should land within half a degree of the thesis's value.
  auto field = sim::WorldMagneticModel::wmm2025().field({lat, lon, 0.915}, 2026.0);
  ASSERT_TRUE(field.ok());
  EXPECT_DOUBLE_EQ(*d2026, field->declination_deg);
  const double carried_back = *d2026 - (2026.0 - 2016.4) * field->d_declination_deg_per_year;
  EXPECT_NEAR(carried_back, kTeruel2016Declination_deg, 0.5) << "WMM2025 at 2026: " << *d2026 << "°";
  EXPECT_GT(*d2026, kTeruel2016Declination_deg) << "declination in Spain has moved east since 2016";
  expect_invalid(wmm_declination_deg(kNaN, 0, 0, 2026.0), "NaN latitude");
}

// ---------------------------------------------------------- iron correction --

TEST(IronCorrection, ThesisTables5And6MakeTheTurnACircleOfRadiusY) {
  // Table 5: Xmax 0.114579, Xmin -0.331884, Ymax 0.15804, Ymin -0.263839 Ga
  // → α -0.1086525, β -0.0528995; Table 6: σ = 0.2232315 / 0.2109395.
  auto c = thesis_iron_correction(-0.1086525, -0.0528995, 1.0582726327);
  ASSERT_TRUE(c.ok());
  const double radius_y = 0.2109395;
  EXPECT_NEAR(apply_iron_correction(Vec3(0.114579, 0, 0), *c)->x(), radius_y, 1e-9);
  EXPECT_NEAR(apply_iron_correction(Vec3(-0.331884, 0, 0), *c)->x(), -radius_y, 1e-9);
  EXPECT_NEAR(apply_iron_correction(Vec3(0, 0.15804, 0), *c)->y(), radius_y, 1e-9);
  EXPECT_NEAR(apply_iron_correction(Vec3(0, -0.263839, 0), *c)->y(), -radius_y, 1e-9);
  // σ < 1: Y (the longer axis) is multiplied by σ.
  auto d = thesis_iron_correction(0, 0, 0.5);
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->soft_iron, Mat3(Vec3(1, 0.5, 1).asDiagonal()));
  expect_invalid(thesis_iron_correction(0, 0, 0), "sigma 0");
  expect_invalid(thesis_iron_correction(kNaN, 0, 1), "NaN alpha");
}

TEST(IronCorrection, SoftIronTimesRawMinusHardIron) {
  IronCorrection c;
  c.hard_iron = Vec3(1, 2, 3);
  c.soft_iron << 1, 2, 0,  //
      0, 1, 0,             //
      0, 0, 2;
  auto out = apply_iron_correction(Vec3(2, 3, 4), c);  // raw - hard = (1, 1, 1)
  ASSERT_TRUE(out.ok());
  EXPECT_EQ(*out, Vec3(3, 1, 2));
  expect_invalid(apply_iron_correction(Vec3(kNaN, 0, 0), c), "NaN raw");
  c.soft_iron(1, 1) = kInf;
  expect_invalid(apply_iron_correction(Vec3(0, 0, 0), c), "inf soft iron");
}

// ------------------------------------------------ euler from an attitude --

TEST(EulerFromAttitude, NonFiniteOrZeroQuaternionIsAnErrorNotNaNAngles) {
  // A diverged fusion filter's quaternion: the angles are undefined.
  expect_invalid(euler_from_attitude_deg(Quat(kNaN, 0, 0, 1)), "NaN w");
  expect_invalid(euler_from_attitude_deg(Quat(1, 0, kInf, 0)), "inf y");
  expect_invalid(euler_from_attitude_deg(Quat(0, 0, 0, 0)), "zero quaternion");
  // Not unit: normalised first. A rotation of 90° about z (ENU up) turns the
  // nose from east (heading 90°) to north (heading 0°): Rz(90° − heading).
  auto e = euler_from_attitude_deg(Quat(2 * std::cos(rad(45)), 0, 0, 2 * std::sin(rad(45))));
  ASSERT_TRUE(e.ok());
  EXPECT_NEAR(e->roll_deg, 0.0, 1e-12);
  EXPECT_NEAR(e->pitch_deg, 0.0, 1e-12);
  EXPECT_NEAR(e->heading_deg, 0.0, 1e-9);
}
