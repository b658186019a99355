#include "processing/processor.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

#include "core/units.hpp"
#include "fusion/registry.hpp"

namespace imulab::processing {
namespace {

using devices::SensorId;

Error invalid(std::string message) {
  return make_error(ErrorKind::InvalidArgument, std::move(message)).with_device("processing");
}

// "gyroscope sample at t = 12.345678901 s": which sample failed.
std::string sample_name(const devices::SensorSample& s) {
  char t[48];
  std::snprintf(t, sizeof t, " sample at t = %.9f s", to_seconds(s.sample.t));
  return devices::sensor_name(s.sensor) + std::string(t);
}

}  // namespace

const char* to_string(Method m) { return m == Method::Thesis ? "thesis" : "product"; }

const char* to_string(GyroState s) {
  switch (s) {
    case GyroState::NoData: return "";
    case GyroState::Calibrating: return "calibrating";
    case GyroState::WaitingForRest: return "waiting for rest";
    case GyroState::Integrating: return "integrating";
  }
  return "";
}

estimation::GyroBiasParams rest_bias_params(double gyro_period_s) {
  estimation::GyroBiasParams p;
  const double window_s = static_cast<double>(p.window_samples) * 0.1;  // the defaults are for 10 Hz
  p.window_samples = static_cast<size_t>(std::max(1.0, std::round(window_s / gyro_period_s)));
  return p;
}

Result<Processor> Processor::create(Options o) {
  if (!std::isfinite(o.quantise_step_deg) || o.quantise_step_deg < 0.0)
    return invalid("quantisation step must be 0 (off) or positive degrees, got " + std::to_string(o.quantise_step_deg));
  if (!std::isfinite(o.gyro_period_s) || o.gyro_period_s <= 0.0)
    return invalid("gyroscope sample period must be positive seconds, got " + std::to_string(o.gyro_period_s));
  if (!std::isfinite(o.declination_deg)) return invalid("declination must be finite");
  IMULAB_TRY_ASSIGN(auto filter, estimation::LowPassFilter::create({o.alpha}));
  IMULAB_TRY_ASSIGN(auto first, estimation::FirstSamplesBias::create());
  IMULAB_TRY_ASSIGN(auto rest, estimation::GyroBiasEstimator::create(rest_bias_params(o.gyro_period_s)));
  IMULAB_TRY_ASSIGN(auto integrator, estimation::GyroIntegrator::create({o.gyro_period_s, o.gyro_rounding}));
  std::unique_ptr<fusion::OrientationFilter> fusion;
  if (!o.fusion_filter.empty()) {
    auto made = fusion::make_filter(o.fusion_filter, o.gyro_period_s, o.fusion_params);
    if (!made) return Error(made.error()).with_device("processing");
    fusion = std::move(*made);
  } else if (!o.fusion_params.empty()) {
    return invalid("fusion parameters given without a fusion filter");
  }
  return Processor(std::move(o), std::move(filter), std::move(first), std::move(rest), std::move(integrator),
                   std::move(fusion));
}

Processor::Processor(Options o, estimation::LowPassFilter f, estimation::FirstSamplesBias first,
                     estimation::GyroBiasEstimator rest, estimation::GyroIntegrator integrator,
                     std::unique_ptr<fusion::OrientationFilter> fusion)
    : options_(std::move(o)),
      filter_(std::move(f)),
      first_bias_(std::move(first)),
      rest_bias_(std::move(rest)),
      integrator_(std::move(integrator)),
      fusion_(std::move(fusion)) {}

// A copy carries the filter's state too (OrientationFilter::clone), so a
// copied processor goes on exactly as the original would.
Processor::Processor(const Processor& o)
    : options_(o.options_),
      filter_(o.filter_),
      first_bias_(o.first_bias_),
      rest_bias_(o.rest_bias_),
      integrator_(o.integrator_),
      fusion_(o.fusion_ ? o.fusion_->clone() : nullptr),
      heading_start_deg_(o.heading_start_deg_),
      held_roll_deg_(o.held_roll_deg_),
      estimate_(o.estimate_),
      counts_(o.counts_) {}

Processor& Processor::operator=(const Processor& o) {
  if (this != &o) *this = Processor(o);
  return *this;
}

Status Processor::feed(const devices::SensorSample& s) {
  const size_t i = devices::sensor_index(s.sensor);
  ++counts_.samples[i];
  estimate_.t = s.sample.t;
  estimate_.sensor = s.sensor;
  Status st = s.sensor == SensorId::Accel ? accel(s) : s.sensor == SensorId::Mag ? mag(s) : gyro(s);
  if (!st) {
    ++counts_.errors[i];
    st.error().device = sample_name(s);
  }
  return st;
}

Status Processor::accel(const devices::SensorSample& s) {
  estimate_.accel_mps2.reset();
  estimate_.tilt_x_deg.reset();
  estimate_.tilt_y_deg.reset();
  const Vec3 a_mps2 = options_.calibration.accel ? options_.calibration.accel->apply(s.sample.value) : s.sample.value;
  // The thesis filters in g, then converts (SPEC §1); the angles use ratios only.
  IMULAB_TRY_ASSIGN(const Vec3 a_g, filter_.update(a_mps2 / units::kStandardGravity_mps2));
  estimate_.accel_mps2 = a_mps2;
  if (options_.method == Method::Thesis) {
    estimation::ThesisTiltOptions t;
    t.formula = options_.tilt_formula;
    t.range = options_.range;
    t.quantise_step_deg = options_.quantise_step_deg;
    IMULAB_TRY_ASSIGN(const auto tilt, estimation::thesis_tilt_deg(a_g, t));
    estimate_.tilt_x_deg = tilt.angle_x_deg;
    estimate_.tilt_y_deg = tilt.angle_y_deg;
  } else {
    // Near pitch ±90° roll is undefined: the previous roll is held.
    IMULAB_TRY_ASSIGN(const auto rp, estimation::roll_pitch_deg(a_g, {}, held_roll_deg_));
    held_roll_deg_ = rp.roll_deg;
    estimate_.tilt_x_deg = rp.roll_deg;
    estimate_.tilt_y_deg = rp.pitch_deg;
  }
  return {};
}

Status Processor::mag(const devices::SensorSample& s) {
  estimate_.mag_uT.reset();
  estimate_.heading_deg.reset();
  estimate_.rotated_deg.reset();
  if ((s.sample.flags & devices::kOverflow) != 0)
    return invalid("the chip flagged a measurement overflow (field beyond its range): no heading");
  const Vec3 b_uT = options_.calibration.mag ? options_.calibration.mag->apply(s.sample.value) : s.sample.value;
  if (b_uT.allFinite()) estimate_.mag_uT = b_uT;
  const double declination = options_.declination_deg;
  // The product levels the field with the latest filtered tilt (SPEC §4.6);
  // the thesis, or the product before any accelerometer sample, uses the level formula.
  const bool level = options_.method == Method::Thesis || !filter_.state().initialised;
  IMULAB_TRY_ASSIGN(const double h,
                    level ? estimation::heading_deg(b_uT, declination, options_.range)
                          : estimation::tilt_compensated_heading_deg(b_uT, filter_.state().y, declination,
                                                                     options_.range));
  estimate_.heading_deg = h;
  if (!heading_start_deg_) heading_start_deg_ = h;
  IMULAB_TRY_ASSIGN(estimate_.rotated_deg, estimation::rotated_angle_deg(h, *heading_start_deg_));
  return {};
}

Status Processor::gyro(const devices::SensorSample& s) {
  estimate_.gyro_rad_s.reset();
  estimate_.gyro_angle_deg.reset();
  estimate_.gyro_temperature_c = s.temperature_c;
  const auto& cal = options_.calibration.gyro;
  // Without a die temperature the model is taken at its reference (its constant term only).
  const double temperature_c = s.temperature_c.value_or(cal ? cal->reference_temperature_c : 25.0);
  const Vec3 rate_rad_s = cal ? cal->apply(s.sample.value, temperature_c) : s.sample.value;
  if (!rate_rad_s.allFinite()) return invalid("angular rate has a non-finite component (NaN or inf)");
  estimate_.gyro_rad_s = rate_rad_s;
  fuse(rate_rad_s);
  const Vec3 rate_dps = rate_rad_s * units::kDegPerRad;
  Vec3 bias_dps = Vec3::Zero();
  if (options_.method == Method::Thesis) {
    // rutinaCalibracion: the first 200 samples are the bias (the board must be still).
    if (!first_bias_.complete()) {
      IMULAB_TRY(first_bias_.add(rate_dps));
      estimate_.gyro_state = GyroState::Calibrating;
      return {};
    }
    IMULAB_TRY_ASSIGN(bias_dps, first_bias_.bias_dps());
  } else {
    IMULAB_TRY(rest_bias_.update(rate_dps, temperature_c));
    if (auto b = rest_bias_.bias_dps()) {
      bias_dps = *b;
    } else if (!cal) {
      estimate_.gyro_state = GyroState::WaitingForRest;
      return {};
    }
    // With a calibration the file's bias is already removed: integrate from the
    // first sample, and subtract whatever bias is left once a rest measures it.
  }
  IMULAB_TRY_ASSIGN(estimate_.gyro_angle_deg, integrator_.update(rate_dps, bias_dps));
  estimate_.gyro_state = GyroState::Integrating;
  return {};
}

// The filter is clocked by the gyroscope (its integration step is the
// gyroscope's period) and estimates its own bias, so it gets the calibrated
// rate without the thesis's or the rest detector's bias removed. The
// accelerometer and magnetometer are held from their latest good samples:
// every filter's gains are per update at its sample period, so a field given
// only at 3 Hz to a 125 Hz filter would stretch the heading's time constant
// by 125/3 (measured: VQF still initialising its heading after 20 s).
void Processor::fuse(const Vec3& rate_rad_s) {
  if (!fusion_ || !estimate_.accel_mps2) return;
  fusion::ImuSample in;
  in.gyr_rad_s = rate_rad_s;
  in.acc_mps2 = *estimate_.accel_mps2;
  in.mag_uT = estimate_.mag_uT;
  estimate_.fused = fusion_->update(in);
  auto euler = estimation::euler_from_attitude_deg(estimate_.fused->earth_from_sensor);
  if (!euler) {  // a diverged filter: no angles rather than NaN ones
    estimate_.fused_euler_deg.reset();
    return;
  }
  estimation::EulerDeg e = *euler;
  // Finite (a finite quaternion, a finite declination): wrap_deg cannot fail here.
  if (auto wrapped = estimation::wrap_deg(e.heading_deg + options_.declination_deg, options_.range)) e.heading_deg = *wrapped;
  estimate_.fused_euler_deg = e;
}

}  // namespace imulab::processing
