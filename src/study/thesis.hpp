// The thesis's published numbers (SPEC §2–§3; seed/imu-thesis-2016.es.txt
// §4 and §6, Tables 3, 5–12), to print beside the study's own, and its
// interval method (Table 9) next to the GUM's, as functions of a table of
// means and standard deviations so that the thesis's own Tables 7–8 can be
// fed in as data.
#pragma once

#include <array>
#include <span>
#include <string>
#include <vector>

#include "core/result.hpp"
#include "stats/uncertainty.hpp"

namespace imulab::study::thesis {

// Tables 7 (X) and 8 (Y): reference angle, mean, "variance" (a standard
// deviation, SPEC §4.1), 100 readings each. Table 8 prints its angles with
// a minus sign although the text (§6.1) and the means say they are positive.
struct AngleRow {
  double reference_deg;
  double mean_deg;
  double sigma_deg;
};
const std::vector<AngleRow>& table7_x();
const std::vector<AngleRow>& table8_y();
inline constexpr int kReadingsPerAngle = 100;
inline constexpr double kProtractorResolution_deg = 0.5;  // §6: the rig's angle scale

// Table 9 (and 11): ± 2σmax ("95 %") and ± 3σmax ("99.7 %").
struct Table9 {
  double sigma_max = 0.0;
  double plus_minus_95 = 0.0;
  double plus_minus_99_7 = 0.0;
};
Table9 table9_by_thesis_method(std::span<const double> sigmas);
// Published: X ± 2.948 / ± 4.422, Y ± 1.780 / ± 2.670 (Table 9);
// magnetometer ± 0.1576 / ± 0.2364 (Table 11).
inline constexpr Table9 kTable9X{1.474, 2.948, 4.422};
inline constexpr Table9 kTable9Y{0.890, 1.780, 2.670};
inline constexpr Table9 kTable11{0.0788, 0.1576, 0.2364};

// The same readings judged by our method (SPEC §4.2): per angle the bias
// (mean − reference), the GUM expanded uncertainty of that bias (type A
// s/√n with n − 1 dof, type B the protractor 0.5/√12 and the quantisation
// step given), and the error bound of one reading at 95 %: |bias| plus the
// prediction half-width of one reading combined with the reference's
// uncertainty. Over the axis: the largest of each.
struct CorrectedRow {
  AngleRow row;
  double bias_deg = 0.0;
  double expanded_u_deg = 0.0;  // U of the bias (95 %)
  double k = 0.0;
  double effective_dof = 0.0;
  // One reading's error, 95 %: |bias| + k_ν √(s²(1 + 1/n) + u_B²).
  double reading_error_95_deg = 0.0;
};
struct CorrectedAxis {
  std::vector<CorrectedRow> rows;
  double max_abs_bias_deg = 0.0;
  double max_expanded_u_deg = 0.0;
  double max_reading_error_95_deg = 0.0;
  double rms_bias_deg = 0.0;
};
// From a summary (mean, s, n) per angle: the readings themselves are not
// published, so type A is s/√n, uncorrected for autocorrelation.
Result<CorrectedAxis> corrected_from_summary(std::span<const AngleRow> rows, int n, double quantisation_step_deg);

// Table 10: 36 headings (10° steps), mean and σ; the reference was not
// published (an unknown start, then 10° a step), so only σ is comparable.
const std::vector<AngleRow>& table10_heading();

// Table 12: drift slopes (°/s) after the turns, X 30/60/90°, Y and Z 60°.
struct DriftRow {
  char axis;
  double turn_deg;
  double slope_dps;  // Y: ±0.05 (sign not given): 0.05
  const char* as_printed;
};
const std::vector<DriftRow>& table12();

// Table 3: six-position means (g), rows = measured axis, columns X+ X− Y+ Y− Z+ Z−.
const std::array<std::array<double, 6>, 3>& table3_g();
// Table 4: offsets in mg (51, 43, 71) and LSB (3, 3, 5).
inline constexpr std::array<int, 3> kTable4OffsetMg{51, 43, 71};
// Table 5/6 (gauss): α, β, radius X, radius Y, σ.
inline constexpr double kTable5Alpha_G = -0.1086525, kTable5Beta_G = -0.0528995;
inline constexpr double kTable6RadiusX_G = 0.2232315, kTable6RadiusY_G = 0.2109395, kTable6Sigma = 1.0582726327;

// §6.3: ±2000 °/s range; dead zone ±0.07 °/s (1 LSB at 14.375 LSB/(°/s)).
inline constexpr double kGyroRange_dps = 2000.0;
inline constexpr double kGyroDeadZone_dps = 0.07;

}  // namespace imulab::study::thesis
