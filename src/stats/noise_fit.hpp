// The inertial noise terms of an Allan deviation curve (IEEE Std 952-1997
// Annex C; El-Sheimy, Hou & Niu 2008): the curve is fitted as
//   σ²(τ) = 3Q²/τ² + N²/τ + (2 ln2/π) B² + K² τ/3 + R² τ²/2
// (C.1.1 quantisation Q, C.1.2 angle/velocity random walk N, C.1.3 bias
// instability B — σ = 0.664 B on its flat part —, C.1.4 rate random walk K,
// C.1.5 rate ramp R), each coefficient ≥ 0.
//
// Fit: weighted in log space. Each point's relative residual
// (model − σ̂²)/model ≈ ln(model/σ̂²) is weighted by edf/2 (Var ln σ̂² ≈ 2/edf for
// chi-squared σ̂²), minimised by exact non-negative least squares (every subset
// of terms, the best one with all coefficients positive), the denominator
// updated to the model (iteratively reweighted, six passes); a term whose
// coefficient is below twice its standard uncertainty is dropped and the fit
// repeated when that does not make the fit significantly worse (Δχ² < 4): a
// non-negative fit otherwise hands noise to spare terms and takes it from
// the real ones. A fit left with Q and no N is tried with N in Q's place
// and takes it when not significantly worse (the same test): the sensors
// here output a rate, whose noise and rounding are white, and over a short
// τ range 3Q²/τ² + B² can mimic N²/τ + B². Uncertainties: the covariance of that fit, inflated
// by the points per decade (overlapping estimates within a decade of τ share
// most of their data: a decade counts as one independent estimate — measured
// on seeded white noise and random walks, this gives z-scores of rms 0.7–0.9)
// and by the reduced χ² when it exceeds 1.
#pragma once

#include <span>
#include <string>

#include "core/result.hpp"
#include "stats/allan.hpp"

namespace imulab::stats {

struct NoiseTerm {
  double value = 0.0;        // 0 when not resolved
  double uncertainty = 0.0;  // standard uncertainty of value (0 when not resolved)
  bool resolved = false;     // the fit needs this term (its coefficient > 0)
  // The largest value the curve allows: no point's upper confidence bound is
  // exceeded by this term alone (an upper bound when not resolved).
  double upper_bound = 0.0;
};

// In the input unit U (rad/s, m/s², µT).
struct NoiseModel {
  double tau0_s = 0.0;
  NoiseTerm quantization;       // Q, U·s            σ = √3 Q / τ
  NoiseTerm white;              // N, U/√Hz = U·√s   σ = N / √τ   (ARW for a gyro, VRW for an accelerometer)
  NoiseTerm bias_instability;   // B, U              σ = 0.664 B
  NoiseTerm rate_random_walk;   // K, U/√s           σ = K √(τ/3)
  NoiseTerm rate_ramp;          // R, U/s            σ = R τ / √2
  // B from the curve's minimum, σ_min / 0.664 (IEEE 952 C.1.3), with that
  // point's interval scaled alike.
  double bias_instability_from_minimum = 0.0;
  Interval bias_instability_from_minimum_interval;
  double tau_at_minimum_s = 0.0;
  double reduced_chi2 = 0.0;
  size_t points_used = 0;

  // Per-sample (discrete-time) forms at τ0: white noise σ_d = N/√τ0 (U), the
  // random walk's step σ = K √τ0 (U), the ramp's change per sample R τ0 (U).
  double white_per_sample() const;
  double random_walk_per_sample() const;
  double ramp_per_sample() const;
  // σ(τ) of the fitted model.
  double adev(double tau_s) const;
};

struct NoiseFitOptions {
  // Points below this τ are left out of the fit: a sensor's low-pass filter
  // correlates neighbouring samples and lowers σ²(τ) below N²/τ by a part
  // in ~τ/τ_f there (a first-order filter of corner f_c, τ_f = 1/(2π f_c):
  // from τ ≈ 100 τ_f on the effect is below the white term's uncertainty).
  double min_tau_s = 0.0;
};

// Errors: fewer than 3 points at or above min_tau_s.
Result<NoiseModel> fit_noise_model(const AllanCurve& curve, const NoiseFitOptions& options = {});

// Kalibr's IMU noise file (imu.yaml: continuous-time densities,
// the discrete σ = density/√Δt is Kalibr's to take): the noise density is N,
// the random walk K of the fitted model, the largest over the axes given
// (conservative for an estimator); an unresolved K is written as its upper
// bound. Either span may be empty (its keys are then left out).
std::string kalibr_yaml(std::span<const NoiseModel> accelerometer, std::span<const NoiseModel> gyroscope,
                        double update_rate_hz);

}  // namespace imulab::stats
