#include "study/thesis.hpp"

#include <algorithm>
#include <cmath>

#include "stats/distributions.hpp"

namespace imulab::study::thesis {

const std::vector<AngleRow>& table7_x() {
  static const std::vector<AngleRow> t{
      {0, -0.020, 0.585},       {-5, -5.465, 0.915},      {-10, -10.182, 0.674},    {-15, -15.505, 0.977},
      {-20, -20.879, 1.157},    {-30, -31.020, 0.666},    {-40, -40.202, 1.474},    {-60, -60.949, 0.513},
      {-80, -79.778, 0.415},    {-100, -99.687, 0.740},   {-120, -119.889, 1.473},  {-130, -129.566, 1.155},
      {-140, -139.343, 0.771},  {-145, -144.051, 0.997},  {-150, -149.929, 0.167},  {-155, -154.970, 1.140},
      {-160, -160.586, 1.212}};
  return t;
}

const std::vector<AngleRow>& table8_y() {
  static const std::vector<AngleRow> t{
      {0, 0.354, 0.471},      {5, 5.101, 0.333},      {10, 10.040, 0.564},    {15, 14.768, 0.219},
      {20, 19.657, 0.630},    {30, 29.434, 0.609},    {40, 40.717, 0.748},    {60, 59.909, 0.891},
      {80, 79.303, 0.413},    {100, 100.596, 0.382},  {120, 119.737, 0.335},  {130, 130.465, 0.289},
      {140, 139.646, 0.269},  {145, 144.495, 0.250},  {150, 150.697, 0.292},  {155, 155.242, 0.285},
      {160, 160.576, 0.264}};
  return t;
}

const std::vector<AngleRow>& table10_heading() {
  // Reference: unknown start near 352.5°, then −10° per step (the means);
  // stored as the nearest multiple of 10 for display only.
  static const std::vector<AngleRow> t = [] {
    const double means[] = {352.494, 341.326, 331.939, 322.350, 311.906, 302.196, 289.769, 280.289, 269.954,
                            259.895, 249.904, 239.283, 229.408, 219.029, 208.281, 197.326, 188.040, 178.020,
                            167.614, 0.736,   11.134,  20.471,  31.100,  40.033,  52.063,  62.032,  71.066,
                            82.504,  92.136,  102.098, 111.628, 121.752, 131.115, 140.376, 150.598, 160.038};
    const double sigmas[] = {0.042, 0.066, 0.044, 0.066, 0.033, 0.041, 0.065, 0.079, 0.041, 0.061, 0.063, 0.039,
                             0.061, 0.053, 0.071, 0.048, 0.054, 0.060, 0.042, 0.053, 0.031, 0.051, 0.061, 0.044,
                             0.054, 0.048, 0.054, 0.051, 0.030, 0.055, 0.064, 0.066, 0.033, 0.040, 0.045, 0.055};
    std::vector<AngleRow> rows;
    for (size_t i = 0; i < 36; ++i) rows.push_back({std::nan(""), means[i], sigmas[i]});
    return rows;
  }();
  return t;
}

const std::vector<DriftRow>& table12() {
  static const std::vector<DriftRow> t{{'X', 30, -0.15, "-0.15 °/s"},
                                       {'X', 60, -0.17, "-0.17 °/s"},
                                       {'X', 90, -0.2, "-0.2 °/s"},
                                       {'Y', 60, 0.05, "±0.05 °/s"},
                                       {'Z', 60, 0.5, "+0.5 °/s"}};
  return t;
}

const std::array<std::array<double, 6>, 3>& table3_g() {
  static const std::array<std::array<double, 6>, 3> t{{{1.06, -1.01, 0.04, 0.07, 0.08, 0.07},
                                                       {0.06, 0.06, 1.05, -0.97, 0.03, 0.03},
                                                       {0.08, 0.09, 0.09, 0.06, 1.05, -0.94}}};
  return t;
}

Table9 table9_by_thesis_method(std::span<const double> sigmas) {
  Table9 t;
  for (double s : sigmas) t.sigma_max = std::max(t.sigma_max, s);
  t.plus_minus_95 = 2.0 * t.sigma_max;
  t.plus_minus_99_7 = 3.0 * t.sigma_max;
  return t;
}

Result<CorrectedAxis> corrected_from_summary(std::span<const AngleRow> rows, int n, double quantisation_step_deg) {
  if (n < 2) return make_error(ErrorKind::InvalidArgument, "corrected_from_summary: n must be at least 2");
  if (rows.empty()) return make_error(ErrorKind::InvalidArgument, "corrected_from_summary: no rows");
  CorrectedAxis out;
  double sum_sq = 0.0;
  const auto protractor = stats::rectangular_step("protractor 0.5°", kProtractorResolution_deg);
  const auto quant = stats::rectangular_step("quantisation", quantisation_step_deg);
  for (const auto& r : rows) {
    if (!std::isfinite(r.mean_deg) || !std::isfinite(r.sigma_deg) || !std::isfinite(r.reference_deg) || r.sigma_deg < 0)
      return make_error(ErrorKind::InvalidArgument, "corrected_from_summary: a row is not finite");
    CorrectedRow c;
    c.row = r;
    c.bias_deg = r.mean_deg - r.reference_deg;
    const double ua = r.sigma_deg / std::sqrt(static_cast<double>(n));
    const double u[] = {ua, protractor.standard_uncertainty, quant.standard_uncertainty};
    const double dof[] = {static_cast<double>(n - 1), stats::kInfiniteDof, stats::kInfiniteDof};
    const double uc = std::sqrt(ua * ua + u[1] * u[1] + u[2] * u[2]);
    c.effective_dof = stats::welch_satterthwaite(u, dof);
    c.k = stats::coverage_factor(0.95, c.effective_dof);
    c.expanded_u_deg = c.k * uc;
    // One reading: its scatter s√(1 + 1/n) (the prediction interval's) and
    // the reference's and quantisation's type B, same dof rule.
    const double up = r.sigma_deg * std::sqrt(1.0 + 1.0 / n);
    const double ur[] = {up, u[1], u[2]};
    const double ucr = std::sqrt(up * up + u[1] * u[1] + u[2] * u[2]);
    const double kr = stats::coverage_factor(0.95, stats::welch_satterthwaite(ur, dof));
    c.reading_error_95_deg = std::abs(c.bias_deg) + kr * ucr;
    out.max_abs_bias_deg = std::max(out.max_abs_bias_deg, std::abs(c.bias_deg));
    out.max_expanded_u_deg = std::max(out.max_expanded_u_deg, c.expanded_u_deg);
    out.max_reading_error_95_deg = std::max(out.max_reading_error_95_deg, c.reading_error_95_deg);
    sum_sq += c.bias_deg * c.bias_deg;
    out.rows.push_back(c);
  }
  out.rms_bias_deg = std::sqrt(sum_sq / static_cast<double>(rows.size()));
  return out;
}

}  // namespace imulab::study::thesis
