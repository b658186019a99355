// The thesis's Tables 7–9 as data: its own method gives its Table 9, ours
// the corrected figures (SPEC §3, §4.2).
#include <gtest/gtest.h>

#include <cmath>

#include "study/thesis.hpp"

using namespace imulab::study;

namespace {
std::vector<double> sigmas(const std::vector<thesis::AngleRow>& rows) {
  std::vector<double> s;
  for (const auto& r : rows) s.push_back(r.sigma_deg);
  return s;
}
}  // namespace

TEST(StudyThesis, Table9ByTheThesisMethodFromTables7And8) {
  const auto x = thesis::table9_by_thesis_method(sigmas(thesis::table7_x()));
  EXPECT_DOUBLE_EQ(x.sigma_max, 1.474);  // X at −40°
  EXPECT_NEAR(x.plus_minus_95, thesis::kTable9X.plus_minus_95, 1e-12);    // ± 2.948
  EXPECT_NEAR(x.plus_minus_99_7, thesis::kTable9X.plus_minus_99_7, 1e-12);  // ± 4.422
  const auto y = thesis::table9_by_thesis_method(sigmas(thesis::table8_y()));
  EXPECT_DOUBLE_EQ(y.sigma_max, 0.891);  // Y at 60°
  // The thesis printed ± 1.780 / ± 2.670: 2 × 0.891 = 1.782, 3 × 0.891 = 2.673 (its rounding).
  EXPECT_NEAR(y.plus_minus_95, thesis::kTable9Y.plus_minus_95, 0.0025);
  EXPECT_NEAR(y.plus_minus_99_7, thesis::kTable9Y.plus_minus_99_7, 0.0035);
  // Table 11 from Table 10's σ: 2 × 0.079 = 0.158 (printed 0.1576), 0.237 (0.2364).
  const auto m = thesis::table9_by_thesis_method(sigmas(thesis::table10_heading()));
  EXPECT_DOUBLE_EQ(m.sigma_max, 0.079);
  EXPECT_NEAR(m.plus_minus_95, thesis::kTable11.plus_minus_95, 0.0005);
  EXPECT_NEAR(m.plus_minus_99_7, thesis::kTable11.plus_minus_99_7, 0.0007);
}

TEST(StudyThesis, CorrectedFiguresFromTheThesissOwnData) {
  const double lsb_deg = 180.0 / M_PI / 256.0;  // one ADXL345 LSB of tilt
  auto x = thesis::corrected_from_summary(thesis::table7_x(), 100, lsb_deg);
  ASSERT_TRUE(x.ok());
  // Trueness the thesis never reported: X at −30° reads −31.020 (SPEC §4.2).
  ASSERT_EQ(x->rows.size(), 17u);
  EXPECT_NEAR(x->rows[5].bias_deg, -1.020, 1e-9);
  EXPECT_NEAR(x->max_abs_bias_deg, 1.020, 1e-9);
  // X at −40° (s = 1.474, n = 100), by hand: u_A = 0.1474, u_B = 0.5/√12 =
  // 0.14434 and (1/256 rad = 0.22381°)/√12 = 0.06461; u_c = 0.21618;
  // ν_eff = u_c⁴ / (u_A⁴/99) = 458.06; k = t_0.975(458.06) = 1.96515 (Cornish–Fisher
  // series of t to 1/ν²); U = 0.42483.
  const auto& r40 = x->rows[6];
  EXPECT_NEAR(r40.effective_dof, 458.06, 0.01);
  EXPECT_NEAR(r40.k, 1.96515, 1e-4);
  EXPECT_NEAR(r40.expanded_u_deg, 0.42483, 1e-4);
  // One reading at 95 % there: |bias| 0.202 + k'·√(1.474²·1.01 + 0.14434² + 0.06461²)
  // = 0.202 + t_0.975(101.27)·1.48977 = 0.202 + 1.98366·1.48977 = 3.1572°: beyond the
  // thesis's ± 2.948, which holds neither the bias nor the reference's uncertainty.
  EXPECT_NEAR(r40.reading_error_95_deg, 3.1572, 5e-4);
  EXPECT_GT(x->max_reading_error_95_deg, thesis::kTable9X.plus_minus_95);
  // Y: the largest bias is at 40° (40.717), the thesis's interval ± 1.78 misses several readings' error.
  auto y = thesis::corrected_from_summary(thesis::table8_y(), 100, lsb_deg);
  ASSERT_TRUE(y.ok());
  EXPECT_NEAR(y->max_abs_bias_deg, 0.717, 1e-9);
  EXPECT_GT(y->max_reading_error_95_deg, thesis::kTable9Y.plus_minus_95);
}

TEST(StudyThesis, CorrectedFromSummaryRefusesBadInput) {
  EXPECT_FALSE(thesis::corrected_from_summary(thesis::table7_x(), 1, 0.2).ok());
  EXPECT_FALSE(thesis::corrected_from_summary({}, 100, 0.2).ok());
  std::vector<thesis::AngleRow> bad{{0.0, std::nan(""), 0.5}};
  EXPECT_FALSE(thesis::corrected_from_summary(bad, 100, 0.2).ok());
}
