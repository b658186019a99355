// The physics behind the emulated sensor stick: where it is (gravity, the
// Earth's field from WMM2025), how it moves (ground truth orientation), and
// how each sensor errs (datasheet-based error models), all seeded.
//
// Frames: the earth frame is ENU (x east, y north, z up). The board frame is
// the Sensor Stick's: x forward, y left, z up out of the board when it lies
// flat (the ADXL345 reads +1 g on z at rest). Orientation is the rotation
// board -> ENU, scalar-first quaternion. Each chip's axes are the board's
// turned by its `mounting` rotation (identity by default).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <random>
#include <vector>

#include "core/time.hpp"
#include "core/vec.hpp"
#include "emulator/physical_input.hpp"

namespace imulab::sim {

// Where and when: defaults are the thesis's laboratory in Teruel, Spain
// (40°24'44" N, 1°06'23" W, SPEC §1), about 915 m above the ellipsoid.
struct Site {
  double latitude_deg = 40.0 + 24.0 / 60.0 + 44.0 / 3600.0;
  double longitude_deg = -(1.0 + 6.0 / 60.0 + 23.0 / 3600.0);
  double height_m = 915.0;
  double decimal_year = 2026.0;  // WMM2025 is valid 2025.0 - 2030.0
};

// WGS84 normal gravity at the site (Somigliana, with the free-air
// correction 3.086e-6 s^-2 per metre), m/s².
double normal_gravity_mps2(double latitude_deg, double height_m);

// Errors of one triaxial sensor, in that sensor's SI unit U (m/s², µT, rad/s).
// measured = (I + S)(I + M) truth + bias(t, T) + noise, where S = diag(scale),
// M holds the cross-axis (misalignment) terms.
struct TriaxialErrorModel {
  Vec3 bias = Vec3::Zero();                // U, fixed
  Vec3 turn_on_bias_sigma = Vec3::Zero();  // U, drawn once at power-on
  Vec3 scale_error = Vec3::Zero();         // fraction: 0.035 = +3.5 %
  // Cross-axis sensitivity, rad (small angles): xy, xz, yz pairs.
  Vec3 misalignment_rad = Vec3::Zero();
  Vec3 noise_density = Vec3::Zero();       // U/√Hz, white noise
  double bias_instability = 0.0;           // U, σ of a Gauss-Markov bias
  double bias_correlation_time_s = 100.0;
  double bias_random_walk = 0.0;           // U/√s
  Vec3 bias_temperature_coefficient = Vec3::Zero();  // U per °C from reference_temperature_c
  double reference_temperature_c = 25.0;
  Mat3 mounting = Mat3::Identity();        // chip axes = mounting * board axes
};

// Die temperature: ambient plus a warm-up rise after power-on,
// T(t) = ambient + rise (1 - exp(-t / tau)).
struct ThermalModel {
  double ambient_c = 25.0;
  double warmup_rise_c = 5.0;  // the ITG-3200 draws 6.5 mA; the Pi beside it warms the board too
  double warmup_time_constant_s = 300.0;
  double noise_c = 0.02;  // σ of each reading
};

// Defaults: datasheet figures where the thesis's results agree with them,
// raised where the thesis saw more (SPEC §3 orders of magnitude; see the
// README's emulator section for each number's source).
struct ErrorModels {
  TriaxialErrorModel accel = default_accel();   // m/s²
  TriaxialErrorModel mag = default_mag();       // µT
  TriaxialErrorModel gyro = default_gyro();     // rad/s
  // Iron on the board around the magnetometer (board frame, µT):
  // B_seen = soft_iron * B_earth + hard_iron.
  Vec3 hard_iron_uT = Vec3(-10.86525, -5.28995, 3.0);  // thesis Table 5 (alpha, beta); z assumed
  Mat3 soft_iron = default_soft_iron();
  ThermalModel thermal;
  double vibration_mps2 = 0.0;  // σ of white table vibration (linear acceleration), board frame

  static TriaxialErrorModel default_accel();
  static TriaxialErrorModel default_mag();
  static TriaxialErrorModel default_gyro();
  static Mat3 default_soft_iron();
};

// What is true at one instant (the emulator's ground truth).
struct MotionState {
  Quat orientation = Quat::Identity();        // board -> ENU
  Vec3 angular_rate_rad_s = Vec3::Zero();     // board frame
  Vec3 linear_acceleration_mps2 = Vec3::Zero();  // ENU, excluding gravity
};

class MotionProfile {
 public:
  virtual ~MotionProfile() = default;
  virtual MotionState at(Nanos t) const = 0;
};

// Board orientation from heading (of its x axis, clockwise from true north),
// pitch (x up positive) and roll (right side down positive), degrees.
Quat attitude_from_euler_deg(double roll_deg, double pitch_deg, double heading_deg);

class StaticMotion final : public MotionProfile {
 public:
  explicit StaticMotion(Quat orientation) : q_(orientation.normalized()) {}
  MotionState at(Nanos) const override { return {q_, Vec3::Zero(), Vec3::Zero()}; }

 private:
  Quat q_;
};

// Starts at `start`, at `start_time` begins turning about a board axis at a
// constant rate: a turntable.
class ConstantRotation final : public MotionProfile {
 public:
  ConstantRotation(Quat start, Vec3 board_axis, double rate_rad_s, Nanos start_time = Nanos(0));
  MotionState at(Nanos t) const override;

 private:
  Quat start_;
  Vec3 axis_;
  double rate_;
  Nanos start_time_;
};

// Keyframes of orientation (board -> ENU) at times; between two keyframes
// the board turns at a constant rate about one board axis (slerp), before
// the first and after the last it holds still. The ground truth of a
// scripted experiment: a protractor rig stepping, a turntable turning.
class ScriptedMotion final : public MotionProfile {
 public:
  struct Keyframe {
    Nanos t;
    Quat orientation;
  };
  // Keyframes must be in strictly increasing time; at least one.
  explicit ScriptedMotion(std::vector<Keyframe> keyframes);
  MotionState at(Nanos t) const override;
  const std::vector<Keyframe>& keyframes() const { return keyframes_; }

 private:
  std::vector<Keyframe> keyframes_;
};

class Physics : public std::enable_shared_from_this<Physics> {
 public:
  Physics(const Site& site, const ErrorModels& errors, std::shared_ptr<const MotionProfile> motion, uint64_t seed);

  void set_motion(std::shared_ptr<const MotionProfile> motion) { motion_ = std::move(motion); }
  // A field added to the Earth's and the board's own in the board frame, µT,
  // as a function of time: a magnet passing by, a motor starting. Empty
  // (the default) = none. It goes through the magnetometer's error model
  // like the rest of the field.
  void set_field_disturbance(std::function<Vec3(Nanos)> board_uT) { disturbance_uT_ = std::move(board_uT); }
  MotionState truth(Nanos t) const { return motion_->at(t); }

  // Ground truth in the board frame, before any sensor error.
  Vec3 specific_force_board_mps2(Nanos t) const;  // what an ideal accelerometer reads
  Vec3 earth_field_board_uT(Nanos t) const;       // with the board's hard and soft iron
  Vec3 angular_rate_board_rad_s(Nanos t) const { return motion_->at(t).angular_rate_rad_s; }
  Vec3 earth_field_enu_uT() const { return field_enu_uT_; }
  double gravity_mps2() const { return gravity_mps2_; }
  double declination_deg() const { return declination_deg_; }
  double die_temperature_c(Nanos t) const;

  const ErrorModels& errors() const { return errors_; }
  const Site& site() const { return site_; }

  // Inputs for the chip emulators (one independent random stream each).
  // Physics must be owned by a shared_ptr (the inputs keep it alive).
  std::shared_ptr<emulator::VectorInput> accel_input();
  std::shared_ptr<emulator::VectorInput> mag_input();
  std::shared_ptr<emulator::VectorInput> gyro_input();
  std::shared_ptr<emulator::ScalarInput> temperature_input();

 private:
  Site site_;
  ErrorModels errors_;
  std::shared_ptr<const MotionProfile> motion_;
  uint64_t seed_;
  double gravity_mps2_;
  Vec3 field_enu_uT_;
  double declination_deg_;
  uint64_t temperature_inputs_ = 0;
  std::function<Vec3(Nanos)> disturbance_uT_;
};

}  // namespace imulab::sim
