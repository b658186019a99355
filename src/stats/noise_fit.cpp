#include "stats/noise_fit.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <fmt/format.h>
#include <numbers>
#include <vector>

namespace imulab::stats {

namespace {

constexpr int kTerms = 5;  // Q, N, B, K, R
const double kFlicker = 2.0 * std::numbers::ln2 / std::numbers::pi;  // (0.664)²
constexpr double kBiasFactor = 0.6642824702679411;                   // √(2 ln2 / π)

// σ²(τ) per unit coefficient (Q², N², B², K², R²).
std::array<double, kTerms> basis(double tau) {
  return {3.0 / (tau * tau), 1.0 / tau, kFlicker, tau / 3.0, tau * tau / 2.0};
}

struct Candidate {
  unsigned mask = 0;
  Eigen::VectorXd coef;  // full length kTerms
  double cost = 0.0;
  Eigen::MatrixXd cov;   // on the active set, in mask order
};

// min ‖A c − b‖² with c ≥ 0, by trying every subset of columns.
Candidate nnls(const Eigen::MatrixXd& a, const Eigen::VectorXd& b, unsigned allowed) {
  Candidate best;
  best.cost = b.squaredNorm();
  best.coef = Eigen::VectorXd::Zero(kTerms);
  for (unsigned mask = 1; mask < (1u << kTerms); ++mask) {
    if ((mask & ~allowed) != 0) continue;
    std::vector<int> cols;
    for (int j = 0; j < kTerms; ++j)
      if (mask & (1u << j)) cols.push_back(j);
    if (cols.size() > static_cast<size_t>(a.rows())) continue;
    Eigen::MatrixXd sub(a.rows(), static_cast<Eigen::Index>(cols.size()));
    for (size_t k = 0; k < cols.size(); ++k) sub.col(static_cast<Eigen::Index>(k)) = a.col(cols[k]);
    // Columns span orders of magnitude (τ⁻² .. τ²): scale each to unit norm.
    const Eigen::VectorXd norms = sub.colwise().norm().transpose();
    if ((norms.array() <= 0.0).any()) continue;
    const Eigen::MatrixXd scaled = sub * norms.cwiseInverse().asDiagonal();
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(scaled);
    if (qr.rank() < static_cast<Eigen::Index>(cols.size())) continue;
    const Eigen::VectorXd x = qr.solve(b).cwiseQuotient(norms);
    if ((x.array() <= 0.0).any()) continue;
    const double cost = (sub * x - b).squaredNorm();
    if (cost < best.cost) {
      best.mask = mask;
      best.cost = cost;
      best.coef = Eigen::VectorXd::Zero(kTerms);
      for (size_t k = 0; k < cols.size(); ++k) best.coef[cols[k]] = x[static_cast<Eigen::Index>(k)];
      const Eigen::MatrixXd info = sub.transpose() * sub;
      best.cov = info.inverse();
    }
  }
  return best;
}

}  // namespace

double NoiseModel::white_per_sample() const { return white.value / std::sqrt(tau0_s); }
double NoiseModel::random_walk_per_sample() const { return rate_random_walk.value * std::sqrt(tau0_s); }
double NoiseModel::ramp_per_sample() const { return rate_ramp.value * tau0_s; }

double NoiseModel::adev(double tau) const {
  const auto f = basis(tau);
  const std::array<double, kTerms> c{quantization.value, white.value, bias_instability.value, rate_random_walk.value,
                                     rate_ramp.value};
  double v = 0.0;
  for (int j = 0; j < kTerms; ++j) v += c[j] * c[j] * f[j];
  return std::sqrt(v);
}

Result<NoiseModel> fit_noise_model(const AllanCurve& curve, const NoiseFitOptions& options) {
  std::vector<AllanPoint> pts;
  for (const auto& p : curve.points)
    if (p.tau_s >= options.min_tau_s) pts.push_back(p);
  if (pts.size() < 3)
    return make_error(ErrorKind::InvalidArgument,
                      fmt::format("{} Allan deviation point(s) at τ ≥ {} s: a noise fit needs at least 3", pts.size(),
                                  options.min_tau_s));
  const auto rows = static_cast<Eigen::Index>(pts.size());
  Eigen::MatrixXd f(rows, kTerms);
  Eigen::VectorXd avar(rows), w(rows);
  for (Eigen::Index i = 0; i < rows; ++i) {
    const auto& p = pts[static_cast<size_t>(i)];
    const auto b = basis(p.tau_s);
    for (int j = 0; j < kTerms; ++j) f(i, j) = b[j];
    avar[i] = p.adev * p.adev;
    w[i] = std::sqrt(p.edf / 2.0);
  }
  const double per_decade = std::max(1, curve.points_per_decade);
  // IRLS from the data as denominator to the model (towards the log fit).
  auto fit_terms = [&](unsigned allowed) {
    Eigen::VectorXd denom = avar.cwiseMax(std::numeric_limits<double>::min());
    Candidate c;
    for (int iteration = 0; iteration < 6; ++iteration) {
      const Eigen::VectorXd scale = w.cwiseQuotient(denom);
      c = nnls(scale.asDiagonal() * f, scale.cwiseProduct(avar), allowed);
      if (c.mask == 0) break;
      denom = (f * c.coef).cwiseMax(std::numeric_limits<double>::min());
    }
    return c;
  };
  // A non-negative fit hands noise to spare terms and takes it from the real
  // ones: the least significant term (coefficient below twice its standard
  // uncertainty, decade-inflated) is dropped when the fit without it is not
  // significantly worse (Δχ² < 4 after the same inflation), and so on.
  Candidate fit = fit_terms((1u << kTerms) - 1);
  for (;;) {
    int weakest = -1, k = 0;
    double weakest_ratio = 2.0;
    for (int j = 0; j < kTerms; ++j) {
      if (!(fit.mask & (1u << j))) continue;
      const double ratio = fit.coef[j] / std::sqrt(fit.cov(k, k) * per_decade);
      ++k;
      if (ratio < weakest_ratio) {
        weakest_ratio = ratio;
        weakest = j;
      }
    }
    if (weakest < 0 || k <= 1) break;
    Candidate trial = fit_terms(fit.mask & ~(1u << weakest));
    if (trial.mask == 0 || (trial.cost - fit.cost) / per_decade >= 4.0) break;
    fit = std::move(trial);
  }
  // Q without N: over a short range of τ above a flat floor, 3Q²/τ² + B²
  // bends like N²/τ + B² (seen: a quick study's gyro X, fitted from 3.2 s,
  // gave Q and no N, the curve white below that). The sensors measured here
  // output a rate, whose rounding is white rate noise (N); angle
  // quantisation (Q, IEEE 952 C.1.1) needs an integrated output. So when N
  // in Q's place fits not significantly worse (the same Δχ² test), N.
  constexpr unsigned kQ = 1u << 0, kN = 1u << 1;
  if ((fit.mask & kQ) && !(fit.mask & kN)) {
    Candidate swapped = fit_terms((fit.mask & ~kQ) | kN);
    if (swapped.mask != 0 && (swapped.mask & kN) && (swapped.cost - fit.cost) / per_decade < 4.0) fit = std::move(swapped);
  }

  NoiseModel out;
  out.tau0_s = curve.tau0_s;
  out.points_used = pts.size();
  int active = 0;
  for (int j = 0; j < kTerms; ++j) active += (fit.mask >> j) & 1u;
  const double dof = static_cast<double>(rows - active);
  out.reduced_chi2 = dof > 0 ? fit.cost / dof : 0.0;
  const double inflation = per_decade * std::max(1.0, out.reduced_chi2);
  std::array<NoiseTerm*, kTerms> terms{&out.quantization, &out.white, &out.bias_instability, &out.rate_random_walk,
                                       &out.rate_ramp};
  int k = 0;
  for (int j = 0; j < kTerms; ++j) {
    NoiseTerm& t = *terms[j];
    // Upper bound: the term alone reaches no point's upper interval bound.
    double bound = std::numeric_limits<double>::infinity();
    for (Eigen::Index i = 0; i < rows; ++i) {
      const double hi = pts[static_cast<size_t>(i)].interval.high;
      bound = std::min(bound, std::sqrt(hi * hi / f(i, j)));
    }
    t.upper_bound = bound;
    if (!(fit.mask & (1u << j))) continue;
    const double c = fit.coef[j];
    const double var_c = fit.cov(k, k) * inflation;
    ++k;
    t.resolved = true;
    t.value = std::sqrt(c);
    t.uncertainty = std::sqrt(var_c) / (2.0 * t.value);  // u(√c) = u(c) / (2√c)
  }
  const auto min_it = std::min_element(pts.begin(), pts.end(), [](const AllanPoint& a, const AllanPoint& b) {
    return a.adev < b.adev;
  });
  out.tau_at_minimum_s = min_it->tau_s;
  out.bias_instability_from_minimum = min_it->adev / kBiasFactor;
  out.bias_instability_from_minimum_interval = {min_it->interval.low / kBiasFactor, min_it->interval.high / kBiasFactor};
  return out;
}

std::string kalibr_yaml(std::span<const NoiseModel> accelerometer, std::span<const NoiseModel> gyroscope,
                        double update_rate_hz) {
  auto largest = [](std::span<const NoiseModel> models, auto pick) {
    double v = 0.0;
    for (const auto& m : models) v = std::max(v, pick(m));
    return v;
  };
  auto density = [](const NoiseModel& m) { return m.white.resolved ? m.white.value : m.white.upper_bound; };
  auto walk = [](const NoiseModel& m) {
    return m.rate_random_walk.resolved ? m.rate_random_walk.value : m.rate_random_walk.upper_bound;
  };
  std::string out =
      "# Kalibr IMU noise model (continuous time), from the overlapping Allan deviation\n"
      "# (imulab allan): the largest value over the axes; a random walk the fit did not\n"
      "# resolve is its upper bound from the longest averaging times.\n";
  if (!accelerometer.empty()) {
    out += fmt::format("accelerometer_noise_density: {:.6e}  # m/s^2/sqrt(Hz)\n", largest(accelerometer, density));
    out += fmt::format("accelerometer_random_walk: {:.6e}  # m/s^3/sqrt(Hz)\n", largest(accelerometer, walk));
  }
  if (!gyroscope.empty()) {
    out += fmt::format("gyroscope_noise_density: {:.6e}  # rad/s/sqrt(Hz)\n", largest(gyroscope, density));
    out += fmt::format("gyroscope_random_walk: {:.6e}  # rad/s^2/sqrt(Hz)\n", largest(gyroscope, walk));
  }
  out += fmt::format("update_rate: {:.6g}  # Hz\n", update_rate_hz);
  return out;
}

}  // namespace imulab::stats
