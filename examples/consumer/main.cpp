// The example consumer of the installed imulab library (examples/README.md):
// the emulator's physics (WGS84 gravity, the WMM2025 field at its site,
// seeded white noise) turning the board about its z axis at 30 °/s after
// 5 s at rest, 100 Hz, fed to the VQF filter built by name through the
// registry. Prints the orientation error against the emulator's truth and
// exits 1 when it exceeds the bound, so the test that builds this program
// also checks that the installed library computes.
#include <cmath>
#include <cstdio>
#include <memory>

#include "core/time.hpp"
#include "fusion/registry.hpp"
#include "sim/physics.hpp"

int main() {
  using namespace imulab;
  constexpr double kRate_hz = 100.0;
  constexpr double kDuration_s = 20.0;
  constexpr double kPi = 3.14159265358979323846;
  // The emulator's error models with the calibration errors removed, as a
  // calibrated board: what is left is noise and the gyro's drift.
  sim::ErrorModels errors;
  for (sim::TriaxialErrorModel* m : {&errors.accel, &errors.mag, &errors.gyro}) {
    m->bias.setZero();
    m->turn_on_bias_sigma.setZero();
    m->scale_error.setZero();
    m->misalignment_rad.setZero();
    m->bias_temperature_coefficient.setZero();
  }
  errors.hard_iron_uT.setZero();
  errors.soft_iron.setIdentity();
  auto motion = std::make_shared<sim::ConstantRotation>(sim::attitude_from_euler_deg(10, -20, 30), Vec3::UnitZ(),
                                                        30.0 * kPi / 180.0, from_seconds(5.0));
  auto physics = std::make_shared<sim::Physics>(sim::Site{}, errors, motion, /*seed=*/7);
  auto acc = physics->accel_input();
  auto gyr = physics->gyro_input();
  auto mag = physics->mag_input();
  // The filter's north is magnetic: turn the true-north truth by the
  // declination (the field's east component against its north one).
  const Vec3 field = physics->earth_field_enu_uT();
  const Quat to_magnetic(Eigen::AngleAxisd(std::atan2(field.x(), field.y()), Vec3::UnitZ()));

  auto filter = fusion::make_filter("vqf", 1.0 / kRate_hz);
  if (!filter.ok()) {
    std::fprintf(stderr, "%s\n", filter.error().to_string().c_str());
    return 2;
  }
  const double dt_s = 1.0 / kRate_hz;
  double worst_deg = 0.0;
  fusion::Estimate est;
  for (int i = 0; i < static_cast<int>(kDuration_s * kRate_hz); ++i) {
    const Nanos t = from_seconds(i * dt_s);
    fusion::ImuSample s;
    s.gyr_rad_s = gyr->sample(t - from_seconds(0.5 * dt_s), kRate_hz / 2.0);  // the mean over the period before t
    s.acc_mps2 = acc->sample(t, kRate_hz / 2.0);
    s.mag_uT = mag->sample(t, kRate_hz / 2.0);
    est = filter.value()->update(s);
    const Quat truth = to_magnetic * physics->truth(t).orientation;
    if (i * dt_s >= 3.0) worst_deg = std::max(worst_deg, est.earth_from_sensor.angularDistance(truth) * 180.0 / kPi);
  }
  const Quat& q = est.earth_from_sensor;
  std::printf("vqf after %.0f s: q_wxyz = [%.4f, %.4f, %.4f, %.4f], worst error from 3 s %.3f deg\n", kDuration_s,
              q.w(), q.x(), q.y(), q.z(), worst_deg);
  // tests/fusion/test_truth.cpp bounds VQF's 9D worst total error at 0.5°
  // on a harder motion; 1° leaves room for this scenario's other seed.
  return worst_deg < 1.0 ? 0 : 1;
}
