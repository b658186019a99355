#include "fusion/vqf.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <tuple>

#include "core/units.hpp"
#include "fusion/geometry.hpp"

namespace imulab::fusion {
namespace {

using std::numbers::pi;
using units::deg_to_rad;
using LowPass = VqfFilter::LowPass;

constexpr ParamField<VqfParams> kFields[] = {
    {"tau_acc_s", &VqfParams::tau_acc_s, "s", 0.01, 1000.0, "accelerometer low-pass time constant (paper: 3)"},
    {"tau_mag_s", &VqfParams::tau_mag_s, "s", 0.01, 1000.0, "heading-correction time constant (paper: 9)"},
    {"motion_bias_estimation", &VqfParams::motion_bias_estimation, "0/1", 0.0, 1.0,
     "gyro bias from the inclination corrections in motion (paper: 1)"},
    {"rest_bias_estimation", &VqfParams::rest_bias_estimation, "0/1", 0.0, 1.0, "gyro bias at rest (paper: 1)"},
    {"mag_disturbance_rejection", &VqfParams::mag_disturbance_rejection, "0/1", 0.0, 1.0,
     "detect and reject magnetic disturbances (paper: 1)"},
    {"bias_sigma_init_dps", &VqfParams::bias_sigma_init_dps, "deg/s", 1e-4, 100.0, "std of the initial bias (paper: 0.5)"},
    {"bias_forgetting_time_s", &VqfParams::bias_forgetting_time_s, "s", 1.0, 1e5,
     "bias uncertainty regrows to sigma_init in this time (paper: 100)"},
    {"bias_clip_dps", &VqfParams::bias_clip_dps, "deg/s", 0.01, 100.0, "largest bias and bias disagreement (paper: 2)"},
    {"bias_sigma_motion_dps", &VqfParams::bias_sigma_motion_dps, "deg/s", 1e-4, 100.0,
     "steady bias std from motion alone (paper: 0.1)"},
    {"bias_vertical_forgetting_factor", &VqfParams::bias_vertical_forgetting_factor, "1", 1e-9, 1.0,
     "relative pull of the vertical bias towards zero in motion (paper: 1e-4)"},
    {"bias_sigma_rest_dps", &VqfParams::bias_sigma_rest_dps, "deg/s", 1e-5, 100.0, "steady bias std at rest (paper: 0.03)"},
    {"rest_min_time_s", &VqfParams::rest_min_time_s, "s", 0.0, 100.0, "stillness before rest is detected (paper: 1.5)"},
    {"rest_filter_tau_s", &VqfParams::rest_filter_tau_s, "s", 0.01, 100.0, "low pass of the rest detection (paper: 0.5)"},
    {"rest_threshold_gyr_dps", &VqfParams::rest_threshold_gyr_dps, "deg/s", 1e-3, 100.0,
     "rate deviation still counting as rest (paper: 2)"},
    {"rest_threshold_acc_mps2", &VqfParams::rest_threshold_acc_mps2, "m/s^2", 1e-3, 100.0,
     "specific-force deviation still counting as rest (paper: 0.5)"},
    {"mag_current_tau_s", &VqfParams::mag_current_tau_s, "s", 1e-3, 10.0,
     "low pass of the judged field norm and dip (paper: 0.05)"},
    {"mag_ref_tau_s", &VqfParams::mag_ref_tau_s, "s", 0.1, 1e4, "adaptation of the reference field (paper: 20)"},
    {"mag_norm_threshold", &VqfParams::mag_norm_threshold, "1", 1e-3, 10.0,
     "relative norm deviation that means disturbed (paper: 0.1)"},
    {"mag_dip_threshold_deg", &VqfParams::mag_dip_threshold_deg, "deg", 0.01, 90.0,
     "dip deviation that means disturbed (paper: 10)"},
    {"mag_new_time_s", &VqfParams::mag_new_time_s, "s", 0.0, 1e4, "a new homogeneous field is accepted after (paper: 20)"},
    {"mag_new_first_time_s", &VqfParams::mag_new_first_time_s, "s", 0.0, 1e4, "the first field is accepted after (paper: 5)"},
    {"mag_new_min_gyr_dps", &VqfParams::mag_new_min_gyr_dps, "deg/s", 0.0, 2000.0,
     "turn rate for a new field's time to count (paper: 20)"},
    {"mag_min_undisturbed_time_s", &VqfParams::mag_min_undisturbed_time_s, "s", 0.0, 1000.0,
     "agreement needed before trusting the field again (paper: 0.5)"},
    {"mag_max_rejection_time_s", &VqfParams::mag_max_rejection_time_s, "s", 0.0, 1e4, "longest full rejection (paper: 60)"},
    {"mag_rejection_factor", &VqfParams::mag_rejection_factor, "1", 1.0, 1000.0,
     "gain divisor after the longest rejection (paper: 2)"},
    {"output_lead_s", &VqfParams::output_lead_s, "s", 0.0, 0.1,
     "output predicted this far ahead: sensor latency compensation (paper: 0, none)"},
    {"correction_divider", &VqfParams::correction_divider, "samples", 1.0, 64.0,
     "bias and heading steps once every this many samples, a whole number (paper: 1, every sample)"},
};

// A 2nd-order Butterworth low pass standing for a time constant tau: the
// paper relates the two by f_c = √2 / (2π·tau) [VQF, inclination correction]. Discretised
// with the bilinear transform, pre-warped at f_c.
double cutoff_hz(double tau_s) { return std::numbers::sqrt2 / (2.0 * pi * tau_s); }

LowPass butterworth(double tau_s, double ts) {
  const double k = std::tan(pi * cutoff_hz(tau_s) * ts);
  const double norm = 1.0 / (1.0 + std::numbers::sqrt2 * k + k * k);
  LowPass c;
  c.b0 = k * k * norm;
  c.b1 = 2.0 * c.b0;
  c.b2 = c.b0;
  c.a1 = 2.0 * (k * k - 1.0) * norm;
  c.a2 = (1.0 - std::numbers::sqrt2 * k + k * k) * norm;
  c.init_samples = tau_s / ts;
  return c;
}

template <int N>
Eigen::Matrix<double, N, 1> low_pass(const LowPass& c, LowPassState<N>& s, const Eigen::Matrix<double, N, 1>& x) {
  if (!s.running) {  // start-up: the running mean, then the steady state of that mean
    s.z1 += x;
    s.count += 1.0;
    const Eigen::Matrix<double, N, 1> mean = s.z1 / s.count;
    if (s.count >= c.init_samples) {
      s.z1 = (1.0 - c.b0) * mean;
      s.z2 = (c.b2 - c.a2) * mean;
      s.running = true;
    }
    return mean;
  }
  const Eigen::Matrix<double, N, 1> y = c.b0 * x + s.z1;
  s.z1 = c.b1 * x - c.a1 * y + s.z2;
  s.z2 = c.b2 * x - c.a2 * y;
  return y;
}

// First-order low-pass gain for a time constant (exact discretisation).
double gain(double tau_s, double ts) { return 1.0 - std::exp(-ts / tau_s); }

// Into (−π, π]. The angles wrapped here are sums of two wrapped angles, so
// a conditional turn replaces std::fmod (its cost was 5 % of an update).
double wrap_pi(double a) {
  if (a > pi) {
    a -= 2.0 * pi;
    if (a > pi) a = std::fmod(a + pi, 2.0 * pi) - pi;  // never from (−2π, 2π]; kept exact for any input
  } else if (a <= -pi) {
    a += 2.0 * pi;
    if (a <= -pi) a = std::fmod(a - pi, 2.0 * pi) + pi;
  }
  return a;
}

Quat about_z(double angle_rad) { return Quat(std::cos(angle_rad / 2), 0.0, 0.0, std::sin(angle_rad / 2)); }

// Steady-state design of a scalar Kalman filter: with process noise v per
// step, the measurement noise w that makes the posterior variance settle at
// p solves p = (p + v)·w / (p + v + w), i.e. w = p²/v + p (our reading of the paper's tuning by steady-state σ).
double measurement_noise_for(double p, double v) { return p * p / v + p; }

}  // namespace

std::span<const ParamField<VqfParams>> VqfFilter::param_fields() { return kFields; }

Result<VqfFilter> VqfFilter::create(const Params& params, double sample_period_s) {
  IMULAB_TRY(check_sample_period(kName, sample_period_s));
  IMULAB_TRY(check_params<Params>(kName, params, kFields));
  if (params.correction_divider != std::floor(params.correction_divider))
    return make_error(ErrorKind::InvalidArgument, std::string(kName) + ": correction_divider = " +
                                                      std::to_string(params.correction_divider) + " is not a whole number");
  // A Butterworth cut-off at or above Nyquist has no discrete form; the
  // motion-bias and field-norm low passes run at the divided rate.
  const double ts_correction = params.correction_divider * sample_period_s;
  for (auto [tau, key, ts] : {std::tuple{params.tau_acc_s, "tau_acc_s", ts_correction},
                              std::tuple{params.rest_filter_tau_s, "rest_filter_tau_s", sample_period_s},
                              std::tuple{params.mag_current_tau_s, "mag_current_tau_s", ts_correction}}) {
    if (cutoff_hz(tau) >= 0.5 / ts)
      return make_error(ErrorKind::InvalidArgument,
                        std::string(kName) + ": " + key + " = " + std::to_string(tau) + " s is too short for a step of " +
                            std::to_string(ts) + " s (cut-off above Nyquist" +
                            (ts != sample_period_s ? "; the step is correction_divider samples)" : ")"));
  }
  return VqfFilter(params, sample_period_s);
}

VqfFilter::VqfFilter(const Params& params, double sample_period_s)
    : params_(params),
      ts_(sample_period_s),
      ts_correction_(params.correction_divider * sample_period_s),
      divider_(static_cast<int>(params.correction_divider)) {
  acc_lp_ = butterworth(params_.tau_acc_s, ts_);
  rest_lp_ = butterworth(params_.rest_filter_tau_s, ts_);
  bias_lp_ = butterworth(params_.tau_acc_s, ts_correction_);
  mag_lp_ = butterworth(params_.mag_current_tau_s, ts_correction_);
  k_mag_ = gain(params_.tau_mag_s, ts_correction_);
  k_mag_ref_ = gain(params_.mag_ref_tau_s, ts_correction_);
  // Bias as a random walk whose variance grows back to sigma_init² over
  // the forgetting time; the measurement noises follow from the wanted
  // steady-state uncertainties (bias_sigma_motion, bias_sigma_rest).
  bias_p0_ = std::pow(deg_to_rad(params_.bias_sigma_init_dps), 2);
  bias_v_ = bias_p0_ * ts_correction_ / params_.bias_forgetting_time_s;
  bias_w_motion_ = measurement_noise_for(std::pow(deg_to_rad(params_.bias_sigma_motion_dps), 2), bias_v_);
  bias_w_vertical_ = bias_w_motion_ / params_.bias_vertical_forgetting_factor;
  bias_w_rest_ = measurement_noise_for(std::pow(deg_to_rad(params_.bias_sigma_rest_dps), 2), bias_v_);
  reset();
}

void VqfFilter::reset() {
  State fresh;
  fresh.bias_p = bias_p0_ * Mat3::Identity();
  restore(fresh);
}

void VqfFilter::restore(const State& state) {
  state_ = state;
  heading_quat_ = about_z(state_.delta_rad);
}

Quat VqfFilter::quat9d() const { return heading_quat_ * quat6d(); }

Estimate VqfFilter::update(const ImuSample& sample) {
  const SampleUse use = classify(sample);
  if (use.gyro && use.acc) rest_detection(sample.gyr_rad_s, sample.acc_mps2);
  if (use.gyro) gyro_step(sample.gyr_rad_s);
  if (use.acc) acc_step(sample.acc_mps2);
  const Quat q6 = quat6d();  // once: the bias and heading steps and the output share it
  if (state_.bias_window_samples >= divider_) bias_step(q6);
  if (use.mag) mag_step(sample.gyr_rad_s, *sample.mag_uT, q6);
  Quat q = heading_quat_ * q6;
  if (params_.output_lead_s > 0.0 && use.gyro)
    q = (q * quat_from_rotation_vector((sample.gyr_rad_s - state_.bias_rad_s) * params_.output_lead_s)).normalized();
  return {q, state_.bias_rad_s, flags() | use.flags};
}

uint32_t VqfFilter::flags() const {
  const State& s = state_;
  const bool rejection = params_.mag_disturbance_rejection != 0.0;
  const bool heading_starting = s.mag_seen && (s.k_mag_init != 0.0 || (rejection && s.mag_ref_norm_uT == 0.0));
  uint32_t f = 0;
  if (!s.acc_lp.running || heading_starting) f |= kInitialising;
  if (s.rest) f |= kAtRest;
  // Before the first reference the field is not judged yet: that is start-up.
  if (s.mag_seen && s.mag_disturbed && rejection && s.mag_ref_norm_uT > 0.0) f |= kRejectingMag;
  return f;
}

// Still when the rate and the specific force stay near their own recent
// means, and the mean rate is small enough to be a bias [VQF, rest detection].
void VqfFilter::rest_detection(const Vec3& gyr, const Vec3& acc) {
  State& s = state_;
  const Vec3 gyr_lp = low_pass(rest_lp_, s.rest_gyr_lp, gyr);
  const Vec3 acc_lp = low_pass(rest_lp_, s.rest_acc_lp, acc);
  s.rest_gyr_lp_rad_s = gyr_lp;
  const double th_gyr = deg_to_rad(params_.rest_threshold_gyr_dps);
  const double th_acc = params_.rest_threshold_acc_mps2;
  const bool still = (gyr - gyr_lp).squaredNorm() < th_gyr * th_gyr && (acc - acc_lp).squaredNorm() < th_acc * th_acc &&
                     gyr_lp.cwiseAbs().maxCoeff() <= deg_to_rad(params_.bias_clip_dps);
  if (!still) {
    s.rest_time_s = 0.0;
    s.rest = false;
    return;
  }
  s.rest_time_s += ts_;
  s.rest = s.rest_time_s >= params_.rest_min_time_s;
}

// Strapdown integration of the bias-corrected rate, q_gyr ⊗ exp(ω·Ts/2):
// the rate of sample i turns sample i−1 into sample i.
void VqfFilter::gyro_step(const Vec3& gyr) {
  state_.gyr_quat = (state_.gyr_quat * quat_from_rotation_vector((gyr - state_.bias_rad_s) * ts_)).normalized();
}

// Inclination: the low-passed specific force in I, seen through q_acc,
// must point up; q_acc is turned by the smallest rotation that makes it so
// (the whole way each sample: the low pass is the only smoothing) [VQF, inclination correction].
void VqfFilter::acc_step(const Vec3& acc) {
  State& s = state_;
  const bool running_before = s.acc_lp.running;
  const Vec3 acc_i_lp = low_pass(acc_lp_, s.acc_lp, Vec3(s.gyr_quat * acc));
  const Vec3 a = (s.acc_quat * acc_i_lp).normalized();  // in E'
  // Rotation taking a to e_z: axis a × e_z = (a_y, −a_x, 0), cos θ = a_z;
  // with cos(θ/2) = √((1 + a_z)/2) its vector part is (a_y, −a_x, 0)/(2·cos(θ/2)).
  const double qw = std::sqrt(std::max((1.0 + a.z()) / 2.0, 0.0));
  if (qw > 1e-6) s.acc_quat = (Quat(qw, a.y() / (2.0 * qw), -a.x() / (2.0 * qw), 0.0) * s.acc_quat).normalized();
  // The bias step's window: its step runs once it is full (update()).
  if (params_.motion_bias_estimation == 0.0 && params_.rest_bias_estimation == 0.0) return;
  s.bias_window_correction += a.head<2>();
  s.bias_window_startup = s.bias_window_startup || !running_before;
  ++s.bias_window_samples;
}

// The bias Kalman filter [VQF, bias estimation]. State: the bias b in S, covariance P.
// At rest the low-passed rate measures b directly. In motion, the
// inclination correction is what an unmodelled bias causes: the estimate
// turns by R·(b − b̂)·Ts per step in E' and the correction turns it back,
// both seen through the same low pass. So y = −corr/Ts + LP(R·b̂) measures
// LP(R)·b in its horizontal rows; the vertical row, unobservable from the
// accelerometer, is a very weak pull towards zero (the forgetting factor).
// With correction_divider N the step comes every N samples and corr is the
// mean of their corrections (still a rate once divided by Ts).
void VqfFilter::bias_step(const Quat& q6) {
  State& s = state_;
  const Eigen::Vector2d a_earth = s.bias_window_correction / divider_;
  const bool acc_filter_running = !s.bias_window_startup;
  s.bias_window_samples = 0;
  s.bias_window_correction.setZero();
  s.bias_window_startup = false;
  const Mat3 r = q6.toRotationMatrix();  // S → E'
  const Eigen::Matrix<double, 9, 1> r_lp =
      low_pass(bias_lp_, s.motion_r_lp, Eigen::Matrix<double, 9, 1>(Eigen::Map<const Eigen::Matrix<double, 9, 1>>(r.data())));
  const Eigen::Vector2d rb_lp = low_pass(bias_lp_, s.motion_rb_lp, Eigen::Vector2d(r.topRows<2>() * s.bias_rad_s));
  s.bias_p.diagonal().array() += bias_v_;

  const double clip = deg_to_rad(params_.bias_clip_dps);
  if (s.rest && params_.rest_bias_estimation != 0.0) {
    // H = I: K = P·(P + W)⁻¹, P ← P − K·P.
    const Vec3 e = (s.rest_gyr_lp_rad_s - s.bias_rad_s).cwiseMax(-clip).cwiseMin(clip);
    Mat3 innovation = s.bias_p;
    innovation.diagonal().array() += bias_w_rest_;
    const Mat3 k = s.bias_p * innovation.inverse();
    s.bias_rad_s = (s.bias_rad_s + k * e).cwiseMax(-clip).cwiseMin(clip);
    s.bias_p -= k * s.bias_p;
    return;
  }
  // While the low pass still averages its first samples its corrections
  // are the start-up, not drift: no measurement then.
  if (params_.motion_bias_estimation == 0.0 || !acc_filter_running) return;
  const Mat3 h = Eigen::Map<const Mat3>(r_lp.data());
  const Vec3 e = (Vec3(-a_earth.y() / ts_ + rb_lp.x(), a_earth.x() / ts_ + rb_lp.y(), 0.0) - h * s.bias_rad_s)
                     .cwiseMax(-clip)
                     .cwiseMin(clip);
  const Mat3 ph = s.bias_p * h.transpose();
  Mat3 innovation = h * ph;
  innovation.diagonal() += Vec3(bias_w_motion_, bias_w_motion_, bias_w_vertical_);
  const Mat3 k = ph * innovation.inverse();
  s.bias_rad_s = (s.bias_rad_s + k * e).cwiseMax(-clip).cwiseMin(clip);
  s.bias_p -= k * ph.transpose();  // H·P = (P·Hᵀ)ᵀ, P symmetric
}

// The heading-correction gain after disturbance detection [VQF, magnetic disturbance rejection]: the
// field's norm and dip (in E') are compared with a reference learnt while
// undisturbed. Disturbed: no correction for up to mag_max_rejection_time,
// a reduced one after. A different field that stays homogeneous while the
// sensor turns becomes the new reference after mag_new_time.
double VqfFilter::mag_gain(const Vec3& gyr, const Vec3& mag_earth) {
  State& s = state_;
  if (params_.mag_disturbance_rejection == 0.0) return k_mag_;
  const double norm = mag_earth.norm();
  const double dip = -std::asin(std::clamp(mag_earth.z() / norm, -1.0, 1.0));  // positive downwards
  const Eigen::Vector2d cur = low_pass(mag_lp_, s.mag_norm_dip_lp, Eigen::Vector2d(norm, dip));
  const double th_norm = params_.mag_norm_threshold, th_dip = deg_to_rad(params_.mag_dip_threshold_deg);
  auto agrees = [&](double ref_norm, double ref_dip) {
    return ref_norm > 0.0 && std::abs(cur.x() - ref_norm) < th_norm * ref_norm && std::abs(cur.y() - ref_dip) < th_dip;
  };

  if (agrees(s.mag_ref_norm_uT, s.mag_ref_dip_rad)) {
    s.mag_undisturbed_time_s += ts_correction_;
    if (s.mag_undisturbed_time_s >= params_.mag_min_undisturbed_time_s) {
      s.mag_disturbed = false;
      s.mag_ref_norm_uT += k_mag_ref_ * (cur.x() - s.mag_ref_norm_uT);
      s.mag_ref_dip_rad += k_mag_ref_ * (cur.y() - s.mag_ref_dip_rad);
    }
  } else {
    s.mag_undisturbed_time_s = 0.0;
    s.mag_disturbed = true;
  }

  if (agrees(s.mag_candidate_norm_uT, s.mag_candidate_dip_rad)) {
    // A field is homogeneous only if it stays the same while turning; the
    // first reference needs no turn: there is nothing better yet.
    const bool first = s.mag_ref_norm_uT == 0.0;
    if (first || (gyr - s.bias_rad_s).norm() >= deg_to_rad(params_.mag_new_min_gyr_dps)) s.mag_candidate_time_s += ts_correction_;
    s.mag_candidate_norm_uT += k_mag_ref_ * (cur.x() - s.mag_candidate_norm_uT);
    s.mag_candidate_dip_rad += k_mag_ref_ * (cur.y() - s.mag_candidate_dip_rad);
    const double needed = first ? params_.mag_new_first_time_s : params_.mag_new_time_s;
    if (s.mag_disturbed && s.mag_candidate_time_s >= needed) {
      s.mag_ref_norm_uT = s.mag_candidate_norm_uT;
      s.mag_ref_dip_rad = s.mag_candidate_dip_rad;
      s.mag_disturbed = false;
      s.mag_undisturbed_time_s = params_.mag_min_undisturbed_time_s;
    }
  } else {
    s.mag_candidate_time_s = 0.0;
    s.mag_candidate_norm_uT = cur.x();
    s.mag_candidate_dip_rad = cur.y();
  }

  if (!s.mag_disturbed) {
    s.mag_reject_time_s = std::max(s.mag_reject_time_s - params_.mag_rejection_factor * ts_correction_, 0.0);
    return k_mag_;
  }
  if (s.mag_reject_time_s <= params_.mag_max_rejection_time_s) {
    s.mag_reject_time_s += ts_correction_;
    return 0.0;
  }
  return k_mag_ / params_.mag_rejection_factor;
}

// Heading: the field in E' should point north (+y in ENU); δ follows that
// offset through a first-order low pass [VQF, heading correction]. At start-up the gain
// is 1, 1/2, 1/3, ...: the running mean of the first offsets, until it
// falls below the steady gain.
void VqfFilter::mag_step(const Vec3& gyr, const Vec3& mag, const Quat& q6) {
  State& s = state_;
  s.mag_seen = true;
  if (s.mag_samples_to_skip > 0) {  // correction_divider: a step every N field samples, the first at once
    --s.mag_samples_to_skip;
    return;
  }
  s.mag_samples_to_skip = divider_ - 1;
  const Vec3 mag_earth = q6 * mag;  // in E'
  double k = mag_gain(gyr, mag_earth);
  if (s.k_mag_init != 0.0) {
    k = std::max(k, s.k_mag_init);
    s.k_mag_init = s.k_mag_init / (s.k_mag_init + 1.0);
    if (s.k_mag_init < k_mag_) s.k_mag_init = 0.0;
  }
  // heading_residual_rad's angle, from the field already in E'
  s.delta_rad = wrap_pi(s.delta_rad + k * wrap_pi(std::atan2(mag_earth.x(), mag_earth.y()) - s.delta_rad));
  heading_quat_ = about_z(s.delta_rad);
}

Result<VqfParams> vqf_params(const ParamMap& values) {
  VqfParams p;
  for (const auto& entry : values) {
    // Not a structured binding: Clang before 16 cannot capture one in a lambda (P1091R3), and the fuzz build uses clang-14.
    const std::string& key = entry.first;
    const double value = entry.second;
    auto f = std::find_if(std::begin(kFields), std::end(kFields), [&](const auto& field) { return key == field.key; });
    if (f == std::end(kFields))
      return make_error(ErrorKind::InvalidArgument, std::string(VqfFilter::kName) + ": unknown parameter '" + key + "'");
    p.*(f->member) = value;
  }
  return p;
}

Result<std::vector<Estimate>> vqf_offline(const std::vector<ImuSample>& samples, double sample_period_s,
                                          const VqfParams& params) {
  VqfParams pass_params = params;
  pass_params.output_lead_s = 0.0;  // applied once, to the blend (a backward pass would predict backwards)
  IMULAB_TRY_ASSIGN(VqfFilter forward, VqfFilter::create(pass_params, sample_period_s));
  VqfFilter backward = forward;
  const size_t n = samples.size();
  std::vector<Estimate> fwd(n), out(n);
  bool any_mag = false;
  for (size_t i = 0; i < n; ++i) {
    fwd[i] = forward.update(samples[i]);
    any_mag = any_mag || !(fwd[i].flags & (kMagUnavailable | kRejectingMag));
  }
  // Weight of a pass that has run for t seconds: 1 − exp(−t/τ), τ the
  // slower of the two correction time constants.
  const double tau = std::max(params.tau_acc_s, params.tau_mag_s);
  for (size_t j = 0; j < n; ++j) {
    const size_t i = n - 1 - j;
    // Forwards, q_i = q_{i−1} ⊗ exp(ω_i·Ts): the rate of sample i turns
    // i−1 into i. Backwards, i+1 turns into i by the inverse of that step,
    // −ω_{i+1}; pairing −ω_i with sample i instead would shift the
    // backward estimate by a sample (a degree at 300 °/s).
    ImuSample reversed = samples[i];
    reversed.gyr_rad_s = -samples[std::min(i + 1, n - 1)].gyr_rad_s;
    const Estimate b = backward.update(reversed);
    const double wf = 1.0 - std::exp(-static_cast<double>(i + 1) * sample_period_s / tau);
    const double wb = 1.0 - std::exp(-static_cast<double>(j + 1) * sample_period_s / tau);
    const Quat& qf = fwd[i].earth_from_sensor;
    Quat qb = b.earth_from_sensor;
    if (!any_mag) {
      // 6D: each pass's heading is its own arbitrary start plus gyro
      // drift; the forward one is kept, the backward one turned onto it
      // (the twist of qf ⊗ qb* about up), and only the inclinations blend.
      const Quat d = qf * qb.conjugate();
      qb = about_z(2.0 * std::atan2(d.z(), d.w())) * qb;
    }
    const double sign = qf.dot(qb) < 0.0 ? -1.0 : 1.0;  // q and −q are one rotation
    Quat q = Quat(wf * qf.coeffs() + sign * wb * qb.coeffs()).normalized();
    // The backward pass sees the rates negated: its bias is −b.
    const Vec3 bias = (wf * fwd[i].gyro_bias_rad_s - wb * b.gyro_bias_rad_s) / (wf + wb);
    if (params.output_lead_s > 0.0 && samples[i].gyr_rad_s.allFinite())
      q = (q * quat_from_rotation_vector((samples[i].gyr_rad_s - bias) * params.output_lead_s)).normalized();
    out[i] = {q, bias, fwd[i].flags & b.flags};  // a flag stays where both passes raise it
  }
  return out;
}

}  // namespace imulab::fusion
