// The one processing path for live and replayed data (issue 3: "replay
// feeds a recording back through the same processing as live data"):
// calibration (each section of a CalibrationFile, when present), then
// estimation (the thesis's angles, SPEC §1, or the product's, SPEC §4.6,
// §4.7) and, when chosen, a fusion filter's orientation (src/fusion), fed one
// devices::SensorSample at a time, any sensor, any rate.
//
// Deterministic: the estimate depends only on the Options and on the
// samples fed (values, flags, temperatures, timestamps), never on a clock or
// on when feed() is called, so replaying a recording reproduces a live run
// bit for bit.
//
// Frames and units: samples are in chip axes, which on the Sensor Stick are
// the board's (x forward, y left, z up); calibrated values in SI (m/s², µT,
// rad/s); angles in degrees.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "calib/calibration_file.hpp"
#include "core/result.hpp"
#include "core/time.hpp"
#include "core/vec.hpp"
#include "devices/sample.hpp"
#include "estimation/angles.hpp"
#include "estimation/gyro.hpp"
#include "estimation/low_pass.hpp"
#include "fusion/filter.hpp"
#include "fusion/params.hpp"

namespace imulab::processing {

// thesis: low-pass, atan tilt, level heading, first-200 gyro bias (SPEC §1).
// product: aerospace roll/pitch, tilt-compensated heading, gyro bias at rest.
enum class Method { Thesis, Product };
const char* to_string(Method m);  // "thesis" | "product"

struct Options {
  Method method = Method::Product;
  // The thesis's choices (SPEC §1; estimation/angles.hpp). `range` applies
  // to the thesis's tilt and to the heading of both methods.
  estimation::ThesisTiltFormula tilt_formula = estimation::ThesisTiltFormula::ThreeAxis;
  estimation::AngleRange range = estimation::AngleRange::PlusMinus180;
  double quantise_step_deg = 0.0;                    // 0 off; the thesis used 5 or 10
  double alpha = estimation::LowPassParams{}.alpha;  // per accelerometer sample
  estimation::GyroRounding gyro_rounding = estimation::GyroRounding::None;
  double declination_deg = 0.0;  // east positive; 0: headings are magnetic
  // Time each gyroscope sample stands for, s: the chip's output period in
  // the multi-rate loop (1/125 Hz), the loop period in the thesis's loop
  // (0.1 s). Every sample is integrated over exactly this (SPEC §1:
  // angle += rate · period), not over the difference of timestamps: the
  // ITG-3200 samples on its own oscillator at its output rate, while a
  // timestamp is taken after the I2C transfer and carries the host's
  // read jitter, which differencing would add to every step. A sample
  // dropped by a full ring is therefore missing from the angle (the
  // acquisition counts drops).
  double gyro_period_s = 0.1;
  // Applied to every sample before estimation; absent sections do nothing.
  calib::CalibrationFile calibration;
  // A fusion filter by name (fusion/registry.hpp: "vqf", "madgwick", ...)
  // over its defaults and these parameters; empty: no fused orientation.
  std::string fusion_filter;
  fusion::ParamMap fusion_params;
};

enum class GyroState {
  NoData,          // no gyroscope sample yet
  Calibrating,     // thesis: inside the first 200 samples (the bias)
  WaitingForRest,  // product: no bias yet (no rest seen, no calibration)
  Integrating,
};
// "", "calibrating", "waiting for rest", "integrating"
const char* to_string(GyroState s);

// The current estimate. A field is absent until its sensor has given a good
// sample, and again after a sample of that sensor failed (never data from a
// failed computation); the filter, bias and integrator states are not
// touched by a failed sample.
struct Estimate {
  Nanos t{0};                                 // time of the last sample fed
  std::optional<devices::SensorId> sensor;    // its sensor
  // Latest calibrated value of each sensor (= the raw SI value without a
  // calibration section): m/s², µT, rad/s; die temperature °C.
  std::optional<Vec3> accel_mps2, mag_uT, gyro_rad_s;
  std::optional<double> gyro_temperature_c;
  // thesis: angle of the X and Y axes (estimation::ThesisTilt);
  // product: roll ([-180, 180)) and pitch ([-90, 90]).
  std::optional<double> tilt_x_deg, tilt_y_deg;
  std::optional<double> heading_deg;  // of board x from north, clockwise
  std::optional<double> rotated_deg;  // heading now − the first heading, ±180
  std::optional<Vec3> gyro_angle_deg; // integrated per axis since the bias was known
  GyroState gyro_state = GyroState::NoData;
  // The fusion filter's output (board -> ENU, its gyro bias, its flags),
  // updated at every good gyroscope sample once an accelerometer sample is
  // known: the filter runs at the gyroscope's period with the latest
  // calibrated accelerometer and magnetometer samples held (a 6D update
  // while there is no good magnetometer sample). Absent without a filter.
  std::optional<fusion::Estimate> fused;
  // Its roll, pitch (aerospace, as the product's tilt) and heading (the
  // declination added, in the Options' range), degrees.
  std::optional<estimation::EulerDeg> fused_euler_deg;
};

// Samples fed per sensor, and how many of them failed.
struct ProcessorCounts {
  std::array<uint64_t, devices::kSensorCount> samples{};
  std::array<uint64_t, devices::kSensorCount> errors{};
};

class Processor {
 public:
  // Errors (InvalidArgument): alpha outside (0, 1], a negative or
  // non-finite quantisation step, a non-positive gyro period, a non-finite
  // declination, an unknown fusion filter or parameter (fusion::make_filter).
  static Result<Processor> create(Options options);
  Processor(const Processor& other);
  Processor& operator=(const Processor& other);
  Processor(Processor&&) = default;
  Processor& operator=(Processor&&) = default;

  // One sample of any sensor. An Error (naming the sensor and the sample's
  // time) leaves that sensor's fields absent until its next good sample.
  Status feed(const devices::SensorSample& sample);

  const Estimate& estimate() const { return estimate_; }
  const Options& options() const { return options_; }
  const ProcessorCounts& counts() const { return counts_; }

 private:
  Processor(Options o, estimation::LowPassFilter f, estimation::FirstSamplesBias first,
            estimation::GyroBiasEstimator rest, estimation::GyroIntegrator integrator,
            std::unique_ptr<fusion::OrientationFilter> fusion);
  Status accel(const devices::SensorSample& s);
  Status mag(const devices::SensorSample& s);
  Status gyro(const devices::SensorSample& s);
  void fuse(const Vec3& rate_rad_s);

  Options options_;
  estimation::LowPassFilter filter_;  // in g, as the thesis filtered
  estimation::FirstSamplesBias first_bias_;
  estimation::GyroBiasEstimator rest_bias_;
  estimation::GyroIntegrator integrator_;
  std::unique_ptr<fusion::OrientationFilter> fusion_;  // null: none chosen
  std::optional<double> heading_start_deg_;
  double held_roll_deg_ = 0.0;
  Estimate estimate_;
  ProcessorCounts counts_;
};

// The product's rest detector at any gyro rate: GyroBiasParams' windows are
// 2 s (20 samples at the thesis's 10 Hz); the same 2 s at `gyro_period_s`.
estimation::GyroBiasParams rest_bias_params(double gyro_period_s);

}  // namespace imulab::processing
