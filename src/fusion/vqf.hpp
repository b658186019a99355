// A VQF-class orientation filter, written from its paper: D. Laidig,
// T. Seel, "VQF: Highly Accurate IMU Orientation Estimation with Bias
// Estimation and Magnetic Disturbance Rejection", Information Fusion 91
// (2023) 187–204, arXiv:2203.17024 (cited below as [VQF]).
//
// The orientation is kept as three factors (sensor S → ENU earth E):
//   q = q_z(δ) ⊗ q_acc ⊗ q_gyr
// q_gyr: strapdown integration of the bias-corrected rate, S → I, an
//   "almost inertial" frame that only drifts as slowly as the gyro does;
// q_acc: the inclination correction I → E', from the specific force rotated
//   into I and low-pass filtered there (2nd-order Butterworth, tau_acc):
//   accelerations average out in I, gravity does not [VQF, inclination correction];
// δ: the heading offset E' → E about the vertical, from the magnetometer
//   through a first-order filter (tau_mag), so magnetic errors never touch
//   the inclination [VQF, heading correction].
// Plus rest detection with gyro-bias estimation at rest, bias estimation
// during motion from the inclination corrections (a 3-state Kalman filter)
// [VQF, bias estimation], and magnetic disturbance detection (field norm
// and dip against a learnt reference) with rejection of the heading
// correction [VQF, magnetic disturbance rejection].
//
// Where this differs from the paper, knowingly: the very first field
// reference is accepted after mag_new_first_time without the turn a later
// one needs (at start-up there is nothing better); no motion-bias update
// while the accelerometer low pass still averages its first samples; the
// vertical bias pseudo-measurement's noise is the horizontal one divided by
// bias_vertical_forgetting_factor; output_lead_s and correction_divider
// (defaults 0 and 1: the paper's filter) are ours.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/result.hpp"
#include "fusion/filter.hpp"
#include "fusion/params.hpp"

namespace imulab::fusion {

// Defaults: the paper's (as its authors publish them with the method);
// the same for every sampling rate. The switches are 0/1 (the registry carries every value as a double).
struct VqfParams {
  double tau_acc_s = 3.0;   // accelerometer low-pass time constant (inclination trust)
  double tau_mag_s = 9.0;   // heading-correction time constant (magnetometer trust)
  double motion_bias_estimation = 1.0;
  double rest_bias_estimation = 1.0;
  double mag_disturbance_rejection = 1.0;
  double bias_sigma_init_dps = 0.5;       // std of the initial bias estimate
  double bias_forgetting_time_s = 100.0;  // time for the bias uncertainty to grow back to sigma_init
  double bias_clip_dps = 2.0;             // |bias| and the bias disagreement are clipped to this
  double bias_sigma_motion_dps = 0.1;     // steady-state std of the bias from motion alone
  double bias_vertical_forgetting_factor = 1e-4;  // weight of the vertical (unobservable) bias pull-to-zero
  double bias_sigma_rest_dps = 0.03;      // steady-state std of the bias at rest
  double rest_min_time_s = 1.5;           // stillness needed before "at rest"
  double rest_filter_tau_s = 0.5;         // low pass the deviations are measured from
  double rest_threshold_gyr_dps = 2.0;    // |gyr − lowpass(gyr)| below this is still
  double rest_threshold_acc_mps2 = 0.5;   // |acc − lowpass(acc)| below this is still
  double mag_current_tau_s = 0.05;        // low pass of the field norm and dip being judged
  double mag_ref_tau_s = 20.0;            // adaptation of the reference norm and dip
  double mag_norm_threshold = 0.1;        // relative norm deviation that counts as disturbed
  double mag_dip_threshold_deg = 10.0;    // dip deviation that counts as disturbed
  double mag_new_time_s = 20.0;           // a new homogeneous field is accepted after this
  double mag_new_first_time_s = 5.0;      // ... and the very first one after this
  double mag_new_min_gyr_dps = 20.0;      // ... counting only time while turning at least this fast
  double mag_min_undisturbed_time_s = 0.5;  // agreement needed before trusting the field again
  double mag_max_rejection_time_s = 60.0;   // longest full rejection; then the gain is divided
  double mag_rejection_factor = 2.0;        // gain divisor after that; rejection time recovers this fast
  // Not in the paper: the output is predicted this far ahead along the
  // current rate, q ⊗ exp(ω·lead/2), to compensate a sensor whose samples
  // lag the motion (its internal low pass's group delay). 0: the paper's
  // output. The state is never predicted, only what update() returns.
  double output_lead_s = 0.0;
  // Not in the paper: the bias estimation and the heading correction run
  // once every this many samples (1: every sample, the paper), each with its
  // gains, low passes and times designed for that longer step; the
  // inclination corrections of the samples between are summed into the
  // bias measurement, so none is lost. Both estimate quantities that change
  // over seconds (tau_acc, tau_mag, the bias), and together they are 60 %
  // of an update's cost.
  double correction_divider = 1.0;
};

// A 2nd-order Butterworth low pass's memory (direct form II transposed).
// For its first tau/Ts samples the filter outputs their running mean and
// then starts from the steady state of that mean, so it does not spend
// several time constants converging from zero [VQF, filter initialisation].
template <int N>
struct LowPassState {
  Eigen::Matrix<double, N, 1> z1 = Eigen::Matrix<double, N, 1>::Zero();  // during start-up: the sum
  Eigen::Matrix<double, N, 1> z2 = Eigen::Matrix<double, N, 1>::Zero();
  double count = 0.0;  // samples averaged during start-up
  bool running = false;
  bool operator==(const LowPassState&) const = default;
};

// Everything that changes while the filter runs; restore(state()) resumes
// bit for bit.
struct VqfState {
  Quat gyr_quat = Quat::Identity();  // S → I
  Quat acc_quat = Quat::Identity();  // I → E'
  double delta_rad = 0.0;            // E' → E about z
  LowPassState<3> acc_lp;            // specific force in I
  double k_mag_init = 1.0;           // start-up heading gain 1, 1/2, 1/3, ... (0: done)
  // gyro bias, sensor frame, and its covariance
  Vec3 bias_rad_s = Vec3::Zero();
  Mat3 bias_p = Mat3::Zero();
  LowPassState<9> motion_r_lp;       // low-passed rotation matrix S → E′ (column-major)
  LowPassState<2> motion_rb_lp;      // low-passed horizontal part of R·bias
  // the bias step's window (correction_divider samples)
  int bias_window_samples = 0;
  Eigen::Vector2d bias_window_correction = Eigen::Vector2d::Zero();  // Σ of the horizontal low-passed a in E'
  bool bias_window_startup = false;  // a sample of the window came while the accelerometer low pass started
  int mag_samples_to_skip = 0;       // field samples until the next heading step
  // rest detection
  bool rest = false;
  double rest_time_s = 0.0;
  LowPassState<3> rest_gyr_lp;
  LowPassState<3> rest_acc_lp;
  Vec3 rest_gyr_lp_rad_s = Vec3::Zero();
  // magnetic disturbance detection
  bool mag_disturbed = false;
  double mag_ref_norm_uT = 0.0;      // 0: no reference yet
  double mag_ref_dip_rad = 0.0;
  double mag_undisturbed_time_s = 0.0;
  double mag_reject_time_s = 0.0;
  double mag_candidate_norm_uT = -1.0;  // < 0: no candidate yet
  double mag_candidate_dip_rad = 0.0;
  double mag_candidate_time_s = 0.0;
  LowPassState<2> mag_norm_dip_lp;
  bool mag_seen = false;
};

class VqfFilter final : public OrientationFilter {
 public:
  using Params = VqfParams;
  using State = VqfState;
  static constexpr const char* kName = "vqf";
  static constexpr const char* kSummary =
      "VQF (Laidig & Seel 2023): inclination from a low-passed accelerometer in an almost-inertial frame, "
      "separate heading, rest and motion bias estimation, magnetic disturbance rejection";
  static std::span<const ParamField<Params>> param_fields();

  // Error naming the parameter unless every field and the period are in
  // range (also: each low pass's cut-off below Nyquist).
  static Result<VqfFilter> create(const Params& params, double sample_period_s);

  std::string name() const override { return kName; }
  void reset() override;
  Estimate update(const ImuSample& sample) override;
  std::unique_ptr<OrientationFilter> clone() const override { return std::make_unique<VqfFilter>(*this); }

  const Params& params() const { return params_; }
  double sample_period_s() const { return ts_; }
  const State& state() const { return state_; }
  void restore(const State& state);
  Quat quat6d() const { return state_.acc_quat * state_.gyr_quat; }  // heading from the gyro alone
  Quat quat9d() const;

  struct LowPass {  // b0 b1 b2 a1 a2 (a0 = 1) and the start-up length in samples
    double b0 = 0, b1 = 0, b2 = 0, a1 = 0, a2 = 0, init_samples = 0;
  };

 private:
  VqfFilter(const Params& params, double sample_period_s);
  void rest_detection(const Vec3& gyr, const Vec3& acc);
  void gyro_step(const Vec3& gyr);
  void acc_step(const Vec3& acc);
  void bias_step(const Quat& q6);  // q6: quat6d() after this sample's corrections
  double mag_gain(const Vec3& gyr, const Vec3& mag_earth);
  void mag_step(const Vec3& gyr, const Vec3& mag, const Quat& q6);
  uint32_t flags() const;

  Params params_;
  double ts_;
  double ts_correction_;  // the bias and heading steps' period: correction_divider × ts_
  int divider_;
  LowPass acc_lp_, rest_lp_, bias_lp_, mag_lp_;
  double k_mag_ = 0.0, k_mag_ref_ = 0.0;
  double bias_v_ = 0.0, bias_w_motion_ = 0.0, bias_w_vertical_ = 0.0, bias_w_rest_ = 0.0, bias_p0_ = 0.0;
  State state_;
  Quat heading_quat_ = Quat::Identity();  // about_z(state_.delta_rad): the sin and cos only when δ moves
};

// VqfParams from values by key over the defaults (the registry's keys):
// an unknown key is an error naming it; ranges are checked by create().
Result<VqfParams> vqf_params(const ParamMap& values);

// Offline (non-causal) VQF over a whole recording: the causal filter run
// forwards and, on the time-reversed recording (rates negated), backwards;
// the two estimates at each sample are blended, each weighted by how long
// it has run (1 − exp(−t/τ), τ the slower correction time constant). The
// lag errors of the two passes' low passes have opposite signs and cancel;
// either end gets the pass that has converged there. Without any usable
// field (6D) the heading is the forward pass's and only inclination blends.
// output_lead_s is applied once, to the blend.
Result<std::vector<Estimate>> vqf_offline(const std::vector<ImuSample>& samples, double sample_period_s,
                                          const VqfParams& params = {});

}  // namespace imulab::fusion
