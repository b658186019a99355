#include "sim/physics.hpp"

#include <cmath>

#include "core/units.hpp"
#include "sim/wmm/wmm.hpp"

namespace imulab::sim {
namespace {

using units::deg_to_rad;

constexpr double kDegPerSecToRad = units::kRadPerDeg;
constexpr double kMilliG = units::kStandardGravity_mps2 * 1e-3;

Vec3 uniform3(double v) { return Vec3::Constant(v); }

// Independent, reproducible stream per sensor: (seed, stream id).
std::mt19937_64 make_stream(uint64_t seed, uint64_t stream) {
  std::seed_seq seq{static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32), static_cast<uint32_t>(stream)};
  return std::mt19937_64(seq);
}

Mat3 cross_axis_matrix(const Vec3& m) {
  Mat3 out = Mat3::Identity();
  out(0, 1) = m.x();
  out(1, 0) = m.x();
  out(0, 2) = m.y();
  out(2, 0) = m.y();
  out(1, 2) = m.z();
  out(2, 1) = m.z();
  return out;
}

// One sensor channel: truth (board frame) -> chip axes -> errors.
class ErrorChannel final : public emulator::VectorInput {
 public:
  using TruthFn = Vec3 (Physics::*)(Nanos) const;
  ErrorChannel(std::shared_ptr<const Physics> physics, TruthFn truth, const TriaxialErrorModel& model,
               uint64_t seed, uint64_t stream, double vibration)
      : physics_(std::move(physics)),
        truth_(truth),
        model_(model),
        rng_(make_stream(seed, stream)),
        vibration_(vibration) {
    gain_ = (Mat3::Identity() + Mat3(model.scale_error.asDiagonal())) * cross_axis_matrix(model.misalignment_rad) *
            model.mounting;
    for (int i = 0; i < 3; ++i) turn_on_bias_[i] = model.turn_on_bias_sigma[i] * normal_(rng_);
  }

  Vec3 sample(Nanos t, double noise_bandwidth_hz) override {
    advance_bias(t);
    Vec3 truth = ((*physics_).*truth_)(t);
    if (vibration_ > 0.0) {
      for (int i = 0; i < 3; ++i) truth[i] += vibration_ * normal_(rng_);
    }
    const double temperature = physics_->die_temperature_c(t);
    Vec3 out = gain_ * truth + model_.bias + turn_on_bias_ + drift_bias_ +
               model_.bias_temperature_coefficient * (temperature - model_.reference_temperature_c);
    const double root_bw = std::sqrt(std::max(noise_bandwidth_hz, 0.0));
    for (int i = 0; i < 3; ++i) out[i] += model_.noise_density[i] * root_bw * normal_(rng_);
    return out;
  }

 private:
  // Gauss-Markov bias instability plus a random walk, integrated exactly
  // over the time since the last sample.
  void advance_bias(Nanos t) {
    if (!started_) {
      started_ = true;
      last_ = t;
      return;
    }
    const double dt = to_seconds(t - last_);
    if (dt <= 0.0) return;
    last_ = t;
    if (model_.bias_instability > 0.0) {
      const double phi = std::exp(-dt / model_.bias_correlation_time_s);
      const double sd = model_.bias_instability * std::sqrt(1.0 - phi * phi);
      for (int i = 0; i < 3; ++i) markov_[i] = phi * markov_[i] + sd * normal_(rng_);
    }
    if (model_.bias_random_walk > 0.0) {
      for (int i = 0; i < 3; ++i) walk_[i] += model_.bias_random_walk * std::sqrt(dt) * normal_(rng_);
    }
    drift_bias_ = markov_ + walk_;
  }

  std::shared_ptr<const Physics> physics_;
  TruthFn truth_;
  TriaxialErrorModel model_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_;
  double vibration_;
  Mat3 gain_;
  Vec3 turn_on_bias_ = Vec3::Zero();
  Vec3 markov_ = Vec3::Zero();
  Vec3 walk_ = Vec3::Zero();
  Vec3 drift_bias_ = Vec3::Zero();
  bool started_ = false;
  Nanos last_{0};
};

class TemperatureChannel final : public emulator::ScalarInput {
 public:
  TemperatureChannel(std::shared_ptr<const Physics> physics, uint64_t seed, uint64_t stream)
      : physics_(std::move(physics)), rng_(make_stream(seed, stream)) {}
  double sample(Nanos t) override {
    return physics_->die_temperature_c(t) + physics_->errors().thermal.noise_c * normal_(rng_);
  }

 private:
  std::shared_ptr<const Physics> physics_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_;
};

}  // namespace

double normal_gravity_mps2(double latitude_deg, double height_m) {
  // WGS84 (NIMA TR8350.2 eq. 4-1): Somigliana's closed formula.
  const double s2 = std::pow(std::sin(deg_to_rad(latitude_deg)), 2);
  const double gamma = 9.7803253359 * (1.0 + 0.00193185265241 * s2) / std::sqrt(1.0 - 0.00669437999013 * s2);
  return gamma - 3.086e-6 * height_m;
}

TriaxialErrorModel ErrorModels::default_accel() {
  TriaxialErrorModel m;
  // Thesis Table 3 read as bias/scale per axis ((up+down)/2, (up-down)/2 in g):
  // X 0.025 g / 1.035, Y 0.040 g / 1.010, Z 0.055 g / 0.995 (SPEC §4.4).
  m.bias = Vec3(0.025, 0.040, 0.055) * units::kStandardGravity_mps2;
  m.scale_error = Vec3(0.035, 0.010, -0.005);
  m.misalignment_rad = Vec3(0.004, -0.003, 0.002);
  // ADXL345 datasheet: 0.75 LSB rms (X, Y) and 1.1 LSB rms (Z) at 100 Hz ODR
  // (50 Hz bandwidth), 3.9 mg/LSB => ~410 and ~600 µg/√Hz. Raised x2.5: the
  // thesis's protractor rig saw tilt σ of 0.5-1.5° (Tables 7-8).
  m.noise_density = Vec3(1.0, 1.0, 1.5) * kMilliG;
  m.bias_instability = 0.5 * kMilliG;
  m.bias_correlation_time_s = 300.0;
  m.bias_temperature_coefficient = uniform3(0.4 * kMilliG);  // datasheet ±0.4 mg/°C (X, Y)
  return m;
}

TriaxialErrorModel ErrorModels::default_mag() {
  TriaxialErrorModel m;
  m.scale_error = Vec3(0.01, -0.01, 0.0);
  m.misalignment_rad = Vec3(0.002, 0.001, -0.002);
  // HMC5883L datasheet: 2 mG (0.2 µT) noise floor at gain 1090. The thesis's
  // heading σ of at most 0.079° (Table 10) at ~25 µT of horizontal field
  // allows only ~0.03 µT per reading, quantisation (0.073 µT at 1370 LSB/G,
  // 0.021 µT rms) included: 0.015 µT/√Hz over the 1.5 Hz the driver's 3 Hz,
  // 1-sample setting gives. Its chip was quieter than the datasheet's bound.
  m.noise_density = uniform3(0.015);
  return m;
}

TriaxialErrorModel ErrorModels::default_gyro() {
  TriaxialErrorModel m;
  // ITG-3200: initial ZRO tolerance ±40 °/s; typical parts a few °/s.
  m.turn_on_bias_sigma = uniform3(3.0 * kDegPerSecToRad);
  m.scale_error = Vec3(0.01, -0.015, 0.02);  // sensitivity tolerance ±6 %
  m.misalignment_rad = Vec3(0.005, -0.004, 0.003);  // cross-axis ±2 %
  m.noise_density = uniform3(0.03 * kDegPerSecToRad);  // 0.03 °/s/√Hz (datasheet)
  m.bias_instability = 0.01 * kDegPerSecToRad;
  m.bias_correlation_time_s = 200.0;
  m.bias_random_walk = 0.0005 * kDegPerSecToRad;
  // ZRO over temperature: the datasheet's ±40 °/s over -40..85 °C bounds it
  // at 0.32 °/s/°C. With the 5 °C warm-up this leaves, after the thesis's
  // 200-sample bias, drifts of X -0.1, Y +0.03, Z +0.25 °/s over the next
  // 100 s: the signs and orders of Table 12 (X -0.15..-0.2, Y ±0.05, Z +0.5).
  m.bias_temperature_coefficient = Vec3(-0.15, 0.04, 0.3) * kDegPerSecToRad;
  return m;
}

Mat3 ErrorModels::default_soft_iron() {
  // Thesis Table 6: radius X / radius Y = 1.0583 (sigma).
  return Vec3(1.0291, 0.9724, 1.0).asDiagonal();
}

Quat attitude_from_euler_deg(double roll_deg, double pitch_deg, double heading_deg) {
  // ENU yaw is measured from east, counter-clockwise; heading from north,
  // clockwise. Board frame is x forward, y left, z up: nose-up pitch is a
  // negative rotation about +y; right side down is a positive rotation
  // about +x.
  const double yaw_enu = deg_to_rad(90.0 - heading_deg);
  return (Eigen::AngleAxisd(yaw_enu, Vec3::UnitZ()) * Eigen::AngleAxisd(-deg_to_rad(pitch_deg), Vec3::UnitY()) *
          Eigen::AngleAxisd(deg_to_rad(roll_deg), Vec3::UnitX()))
      .normalized();
}

ConstantRotation::ConstantRotation(Quat start, Vec3 board_axis, double rate_rad_s, Nanos start_time)
    : start_(start.normalized()), axis_(board_axis.normalized()), rate_(rate_rad_s), start_time_(start_time) {}

MotionState ConstantRotation::at(Nanos t) const {
  if (t < start_time_) return {start_, Vec3::Zero(), Vec3::Zero()};
  const double angle = rate_ * to_seconds(t - start_time_);
  // Turning about a board axis: q(t) = q0 * exp(angle * axis / 2).
  return {(start_ * Quat(Eigen::AngleAxisd(angle, axis_))).normalized(), axis_ * rate_, Vec3::Zero()};
}

ScriptedMotion::ScriptedMotion(std::vector<Keyframe> keyframes) : keyframes_(std::move(keyframes)) {
  for (auto& k : keyframes_) k.orientation.normalize();
}

MotionState ScriptedMotion::at(Nanos t) const {
  if (keyframes_.empty()) return {};
  if (t <= keyframes_.front().t) return {keyframes_.front().orientation, Vec3::Zero(), Vec3::Zero()};
  for (size_t i = 0; i + 1 < keyframes_.size(); ++i) {
    const Keyframe& a = keyframes_[i];
    const Keyframe& b = keyframes_[i + 1];
    if (t >= b.t) continue;
    // q(t) = q_a * exp(s * log(q_a^-1 q_b)): a constant rate about a board axis.
    const Eigen::AngleAxisd step(a.orientation.conjugate() * b.orientation);
    const double duration_s = to_seconds(b.t - a.t);
    const double s = to_seconds(t - a.t) / duration_s;
    const Quat q = a.orientation * Quat(Eigen::AngleAxisd(step.angle() * s, step.axis()));
    return {q.normalized(), step.axis() * (step.angle() / duration_s), Vec3::Zero()};
  }
  return {keyframes_.back().orientation, Vec3::Zero(), Vec3::Zero()};
}

Physics::Physics(const Site& site, const ErrorModels& errors, std::shared_ptr<const MotionProfile> motion,
                 uint64_t seed)
    : site_(site), errors_(errors), motion_(std::move(motion)), seed_(seed) {
  gravity_mps2_ = normal_gravity_mps2(site.latitude_deg, site.height_m);
  auto field = WorldMagneticModel::wmm2025().field({site.latitude_deg, site.longitude_deg, site.height_m / 1000.0},
                                                   site.decimal_year);
  if (field.ok()) {
    // NED nT -> ENU µT
    field_enu_uT_ = Vec3(field->east_nT, field->north_nT, -field->down_nT) / units::kNanoteslaPerMicrotesla;
    declination_deg_ = field->declination_deg;
  } else {
    // The stick config validates the site; a bad one here is a bug upstream.
    field_enu_uT_ = Vec3::Zero();
    declination_deg_ = 0.0;
  }
}

Vec3 Physics::specific_force_board_mps2(Nanos t) const {
  const MotionState s = motion_->at(t);
  const Vec3 f_enu = s.linear_acceleration_mps2 + Vec3(0.0, 0.0, gravity_mps2_);
  return s.orientation.conjugate() * f_enu;
}

Vec3 Physics::earth_field_board_uT(Nanos t) const {
  const MotionState s = motion_->at(t);
  const Vec3 b = errors_.soft_iron * (s.orientation.conjugate() * field_enu_uT_) + errors_.hard_iron_uT;
  return disturbance_uT_ ? Vec3(b + disturbance_uT_(t)) : b;
}

double Physics::die_temperature_c(Nanos t) const {
  const auto& th = errors_.thermal;
  const double seconds = std::max(0.0, to_seconds(t));
  return th.ambient_c + th.warmup_rise_c * (1.0 - std::exp(-seconds / th.warmup_time_constant_s));
}

// The channels keep the Physics alive; Physics is always owned by a
// shared_ptr (EmulatedStick), so aliasing a non-owning pointer is not needed.
std::shared_ptr<emulator::VectorInput> Physics::accel_input() {
  return std::make_shared<ErrorChannel>(shared_from_this(), &Physics::specific_force_board_mps2, errors_.accel, seed_,
                                        1, errors_.vibration_mps2);
}
std::shared_ptr<emulator::VectorInput> Physics::mag_input() {
  return std::make_shared<ErrorChannel>(shared_from_this(), &Physics::earth_field_board_uT, errors_.mag, seed_, 2, 0.0);
}
std::shared_ptr<emulator::VectorInput> Physics::gyro_input() {
  return std::make_shared<ErrorChannel>(shared_from_this(), &Physics::angular_rate_board_rad_s, errors_.gyro, seed_, 3,
                                        0.0);
}
std::shared_ptr<emulator::ScalarInput> Physics::temperature_input() {
  // Each chip with a thermometer gets its own noise stream (4, 5, ...).
  return std::make_shared<TemperatureChannel>(shared_from_this(), seed_, 4 + temperature_inputs_++);
}

}  // namespace imulab::sim
