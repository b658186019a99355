// imulab calibrate, live: the data for each fit, collected through the
// drivers. On the emulated stick the virtual rig moves the board by script
// (src/sim/rig.hpp) unless --guided is given; on hardware, and with
// --guided, the guided procedure: prompts on stderr, the operator answers
// with Enter on stdin, Ctrl-C (or the end of stdin) stops it saying what
// was collected, and nothing is written. On the emulator the operator is
// emulated: the board is moved to the asked pose when Enter is read.
#include <poll.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <fmt/format.h>

#include "calib/recording_import.hpp"
#include "cmd_calibrate.hpp"
#include "console.hpp"
#include "core/units.hpp"
#include "devices/adxl345/adxl345.hpp"
#include "devices/hmc5883l/hmc5883l.hpp"
#include "devices/itg3200/itg3200.hpp"
#include "devices/probe/probe.hpp"
#include "runtime/stop_signal.hpp"
#include "sim/rig.hpp"

namespace imulab::app::calibrate {
namespace {

constexpr const char* kStoppedDevice = "calibrate: stopped";
// Guided accelerometer poses: a pose is 2 s of stillness after 2 s of
// stillness (rest detection's σ threshold, calib::LiveRestDetector), looked
// for during 10 s after Enter: long enough to settle a board held by hand,
// short enough to ask again soon when it does not.
constexpr double kRestHold_s = 2.0;
constexpr double kRestTimeout_s = 10.0;
// The gyroscope is read once per 0.1 s, the thesis's period, for which the
// rest estimator's defaults are set (estimation::GyroBiasParams).
constexpr double kGyroPeriod_s = 0.1;
// The emulated operator's shake on the rig's gyro hold: from 10 s, for 5 s.
constexpr double kRigShakeStart_s = 10.0, kRigShake_s = 5.0;

void say(const std::string& line) { std::fprintf(stderr, "imulab calibrate: %s\n", line.c_str()); }

// Stdin line by line: console.hpp (shared with the guided study).
using app::Console;

Error stopped_by(Console::Answer a, const std::string& collected) {
  return stopped(std::string(a == Console::Answer::Stop ? "Ctrl-C" : "end of input") + " " + collected);
}

// The person at the board, when it is the emulator's: the board follows
// what was asked once Enter is read. On hardware it does nothing (the
// person moves the board).
class EmulatedOperator {
 public:
  EmulatedOperator(Session& s, int shake_pose) : stick_(s.stick()), clock_(s.clock()), shake_pose_(shake_pose) {}
  void perform(const sim::RigScript& script, double move_s = 2.0) {
    if (stick_ == nullptr) return;
    const Nanos now = clock_.now();
    stick_->physics().set_motion(sim::follow_from(stick_->physics().truth(now).orientation, now, script, move_s));
  }
  // Pose `number` (1-based): held still, or — the shaking pose, on its
  // first attempt — shaken for longer than a rest is looked for.
  void hold(const Quat& q, int number, int attempt) {
    if (shakes(number, attempt)) {
      perform(sim::hold_still(q, 2 * kRestTimeout_s, 0.0, 2 * kRestTimeout_s));
    } else {
      perform(sim::hold_still(q, 1.0));
    }
  }
  bool shakes(int number, int attempt) const { return stick_ != nullptr && number == shake_pose_ && attempt == 0; }
  Quat attitude() const { return stick_ == nullptr ? Quat::Identity() : stick_->physics().truth(clock_.now()).orientation; }

 private:
  sim::EmulatedStick* stick_;
  Clock& clock_;
  int shake_pose_;
};

struct FoundChip {
  uint16_t address = 0;
  std::string part;
  std::string chip_id;  // for the calibration file
};

// Where the chip answers and what it is, from the probe (SPEC §1 IDs).
Result<FoundChip> find_chip(Session& s, const std::string& role) {
  const devices::ProbeReport report = devices::probe_sensor_stick(s.bus());
  for (const auto& c : report.chips) {
    if (c.role != role) continue;
    if (!c.address || (c.verdict != devices::Verdict::Genuine && c.verdict != devices::Verdict::Clone)) {
      Error e = make_error(ErrorKind::Nack, "no usable " + role + " to calibrate: " + c.detail);
      e.device = s.bus().name();
      return e;
    }
    std::string hex;
    for (const auto& r : c.id_registers)
      for (uint8_t b : r.bytes) hex += fmt::format("{:02X}", b);
    return FoundChip{*c.address, c.found_part, calib::chip_id_text(c.found_part, hex)};
  }
  return make_error(ErrorKind::Nack, "the probe does not know a " + role);
}

// ---- accelerometer ----

struct GuidedPose {
  std::string name;
  std::string how;
  Vec3 up;  // the board axis that points up, unit
};

std::vector<GuidedPose> accel_plan(const std::string& method) {
  std::vector<GuidedPose> plan;
  const char* how[] = {"front edge up (x up)", "front edge down (x down)", "left edge up (y up)",
                       "left edge down (y down)", "flat, chips up (z up)", "flat, upside down (z down)"};
  int k = 0;
  for (const auto& [name, up] : six_faces()) plan.push_back({name, how[k++], up});
  if (method == "best") {
    // The 9-parameter fit needs 10 distinct poses: the eight corners too,
    // each 54.7° from the faces.
    for (int x : {1, -1})
      for (int y : {1, -1})
        for (int z : {1, -1}) {
          const std::string name = fmt::format("corner {}x{}y{}z", x > 0 ? '+' : '-', y > 0 ? '+' : '-', z > 0 ? '+' : '-');
          plan.push_back({name, "on the corner where " + name.substr(7) + " point up (each axis 35° above level)",
                          Vec3(x, y, z).normalized()});
        }
  }
  return plan;
}

Result<std::vector<calib::AccelSample>> read_accel_until(devices::adxl345::Adxl345& accel, Clock& clock, Nanos end) {
  std::vector<calib::AccelSample> out;
  while (clock.now() < end) {
    IMULAB_TRY_ASSIGN(auto s, accel.read_when_ready(from_seconds(1.0)));
    out.push_back({to_seconds(s.t), s.value});
  }
  return out;
}

Status rig_accel(Session& s, const Options& o, devices::adxl345::Adxl345& accel, AccelInput& in) {
  // 26 poses over the sphere for the fits (the 12-parameter one's σ come
  // from 22 degrees of freedom per axis); the thesis's six faces for its method.
  const sim::RigScript script = o.method == "thesis" ? sim::six_position_test(sim::RigTiming{2.0, 5.0, 2.0})
                                                     : sim::static_poses(26, sim::RigTiming{2.0, 4.0, 2.0});
  s.stick()->physics().set_motion(script.motion);
  IMULAB_TRY_ASSIGN(in.samples, read_accel_until(accel, s.clock(), script.duration));
  if (o.method == "best") return {};  // the poses are found by rest detection, as in a recording
  std::vector<calib::ReferenceWindow> windows;
  for (const auto& p : script.poses)
    windows.push_back({to_seconds(p.start), to_seconds(p.end), p.orientation.conjugate() * Vec3(0, 0, in.gravity_mps2)});
  IMULAB_TRY_ASSIGN(in.poses, calib::reference_poses(in.samples, windows));
  in.references_known = true;
  return {};
}

// A pose within 10 s, or nothing (with how still it got).
Result<std::optional<calib::StaticPose>> wait_for_rest(devices::adxl345::Adxl345& accel, Clock& clock,
                                                        double& least_stddev) {
  calib::LiveRestDetector rest(kRestHold_s);
  const Nanos end = clock.now() + from_seconds(kRestTimeout_s);
  while (clock.now() < end) {
    if (runtime::stop_requested()) return stopped("");
    IMULAB_TRY_ASSIGN(auto s, accel.read_when_ready(from_seconds(1.0)));
    if (auto pose = rest.push({to_seconds(s.t), s.value})) return pose;
  }
  least_stddev = rest.least_stddev_mps2();
  return std::optional<calib::StaticPose>();
}

Status guided_accel(Session& s, const Options& o, devices::adxl345::Adxl345& accel, AccelInput& in) {
  const std::vector<GuidedPose> plan = accel_plan(o.method);
  const size_t n = plan.size();
  say(fmt::format("accelerometer, {} poses: put the board in each pose asked, hold it still and press Enter; "
                  "a pose that is not still, not at 1 g, a repeat or not the one asked is asked again. "
                  "Ctrl-C stops (nothing is written).",
                  n));
  if (o.method != "best")
    say("--method " + o.method + " takes each pose as exact: hold the board against a fixture square to its edges");
  Console console("imulab calibrate");
  EmulatedOperator op(s, o.sim_shake);
  std::vector<calib::StaticPose> accepted;
  for (size_t i = 0; i < n; ++i) {
    const GuidedPose& asked = plan[i];
    for (int attempt = 0;; ++attempt) {
      const auto answer = console.wait_enter(
          fmt::format("pose {}/{} ({}): {}; hold it still, then press Enter", i + 1, n, asked.name, asked.how));
      const std::string collected = fmt::format("after {} of {} poses", accepted.size(), n);
      if (answer != Console::Answer::Enter) return stopped_by(answer, collected);
      op.hold(sim::axis_up_attitude(asked.up), static_cast<int>(i + 1), attempt);
      double least_stddev = 0.0;
      auto rest = wait_for_rest(accel, s.clock(), least_stddev);
      if (!rest) return is_stopped(rest.error()) ? stopped("Ctrl-C " + collected) : rest.error();
      const Status check =
          *rest ? calib::check_guided_pose(**rest, asked.up, accepted, in.gravity_mps2)
                : Status(make_error(ErrorKind::InvalidArgument,
                                    fmt::format("not still within {:.0f} s (σ at least {:.2f} m/s²)",
                                                kRestTimeout_s, least_stddev)));
      if (check.ok()) {
        const calib::StaticPose& p = **rest;
        say(fmt::format("pose {}: ok: |a| {:.3f} m/s², σ {:.3f} m/s², {:.1f}° from the asked orientation", i + 1,
                        p.mean_mps2.norm(), p.stddev_mps2.maxCoeff(),
                        units::rad_to_deg(std::atan2(p.mean_mps2.cross(asked.up).norm(), p.mean_mps2.dot(asked.up)))));
        accepted.push_back(p);
        in.poses.push_back({p.mean_mps2, in.gravity_mps2 * asked.up, p.count, (p.t_start_s + p.t_end_s) / 2});
        break;
      }
      say(fmt::format("pose {}: {}: do it again", i + 1, check.error().message));
    }
  }
  in.references_known = o.method != "best";
  return {};
}

// ---- magnetometer ----

Result<std::vector<Vec3>> guided_mag(Session& s, const Options& o, devices::hmc5883l::Hmc5883l& mag) {
  const bool level = o.method == "thesis";
  Console console("imulab calibrate");
  EmulatedOperator op(s, o.sim_shake);
  const auto answer = console.wait_enter(
      level ? "magnetometer: turn the board flat on the table through one full turn, slowly (the thesis's "
              "calibration); press Enter to start, Enter again to stop early"
            : "magnetometer: turn the board slowly through every orientation, each face up in turn with a full "
              "turn about the vertical in each; press Enter to start. It stops when every direction is covered "
              "(or press Enter again)");
  if (answer != Console::Answer::Enter) return stopped_by(answer, "before the turn began");
  op.perform(level ? sim::level_turn() : sim::full_sphere_tumble());
  const int cells_total = level ? calib::kTurnSectors : calib::kSphereCells;
  const Nanos end = s.clock().now() + from_seconds(o.duration_s.value_or(kMagGuidedDefaultDuration_s));
  std::vector<Vec3> out;
  Vec3 lo = Vec3::Constant(INFINITY), hi = Vec3::Constant(-INFINITY);
  int shown = -1;
  Nanos next_count = s.clock().now();
  while (s.clock().now() < end) {
    if (runtime::stop_requested())
      return stopped(fmt::format("Ctrl-C after {} samples ({} of {} directions)", out.size(), shown, cells_total));
    if (console.enter_pending()) {
      say("stopped by Enter");
      return out;
    }
    IMULAB_TRY_ASSIGN(auto sample, mag.read_when_ready(from_seconds(1.0)));
    if (sample.flags & devices::kOverflow) continue;
    out.push_back(sample.value);
    lo = lo.cwiseMin(sample.value);
    hi = hi.cwiseMax(sample.value);
    if (sample.t < next_count) continue;
    next_count = sample.t + from_seconds(1.0);  // counting is O(n): once a second of samples
    const Vec3 centre = (lo + hi) / 2;          // the hard iron, roughly, until the fit
    const int hit = level ? calib::level_turn_sectors_hit(out, centre) : calib::sphere_cells_hit(out, centre);
    if (hit != shown) {
      shown = hit;
      say(fmt::format("coverage {} of {} {} ({} samples)", hit, cells_total, level ? "10° sectors" : "directions",
                      out.size()));
    }
    if (hit == cells_total) {
      say("every direction covered");
      return out;
    }
  }
  say(fmt::format("{:.0f} s passed", o.duration_s.value_or(kMagGuidedDefaultDuration_s)));
  return out;
}

// ---- gyroscope ----

Result<std::vector<calib::GyroRateSample>> record_gyro(devices::itg3200::Itg3200& gyro, Clock& clock, double duration_s,
                                                       bool progress) {
  std::vector<calib::GyroRateSample> out;
  const Nanos t0 = clock.now();
  const auto n = static_cast<int>(std::lround(duration_s / kGyroPeriod_s));
  for (int k = 1; k <= n; ++k) {
    if (runtime::stop_requested()) return stopped(fmt::format("Ctrl-C after {:.0f} s of {:.0f}", (k - 1) * kGyroPeriod_s, duration_s));
    clock.sleep_until(t0 + from_seconds(kGyroPeriod_s * k));
    IMULAB_TRY_ASSIGN(auto s, gyro.read_when_ready(from_seconds(0.5)));
    out.push_back({to_seconds(s.gyro.t), s.gyro.value, s.temperature_c});
    if (progress && k % 600 == 0) say(fmt::format("{:.0f} s of {:.0f}: die {:.2f} °C", k * kGyroPeriod_s, duration_s, s.temperature_c));
  }
  return out;
}

}  // namespace

Error stopped(const std::string& what_was_collected) {
  Error e = make_error(ErrorKind::NotReady, "stopped by " + what_was_collected + ": nothing written");
  e.device = kStoppedDevice;
  return e;
}

bool is_stopped(const Error& e) { return e.device == kStoppedDevice; }

std::vector<std::pair<std::string, Vec3>> six_faces() {
  return {{"X+", Vec3::UnitX()}, {"X-", -Vec3::UnitX()}, {"Y+", Vec3::UnitY()},
          {"Y-", -Vec3::UnitY()}, {"Z+", Vec3::UnitZ()}, {"Z-", -Vec3::UnitZ()}};
}

Result<AccelInput> live_accel(Session& s, const Options& o) {
  IMULAB_TRY_ASSIGN(const FoundChip chip, find_chip(s, "accelerometer"));
  AccelInput in;
  in.chip_id = chip.chip_id;
  if (s.emulated()) in.gravity_mps2 = s.stick()->physics().gravity_mps2();
  devices::adxl345::Config c;
  c.offsets = {0, 0, 0};     // calibrate the chip as it is
  c.full_resolution = true;  // 3.9 mg/LSB
  devices::adxl345::Adxl345 accel(s.bus(), chip.address, s.clock(), c);
  IMULAB_TRY(accel.initialise());
  if (s.emulated() && !o.guided) {
    IMULAB_TRY(rig_accel(s, o, accel, in));
  } else {
    IMULAB_TRY(guided_accel(s, o, accel, in));
  }
  return in;
}

Result<MagInput> live_mag(Session& s, const Options& o) {
  IMULAB_TRY_ASSIGN(const FoundChip chip, find_chip(s, "magnetometer"));
  if (chip.part != "HMC5883L")
    return make_error(ErrorKind::Unsupported, "calibrate mag drives the HMC5883L; for the " + chip.part +
                                                  ": record the turn with `imulab record` and use --from");
  MagInput in;
  in.chip_id = chip.chip_id;
  in.fit.expected_field_uT = o.expected_field_uT;
  if (s.emulated()) {
    const Vec3 f = s.stick()->physics().earth_field_enu_uT();
    if (!in.fit.expected_field_uT) in.fit.expected_field_uT = f.norm();
    in.fit.expected_horizontal_uT = std::hypot(f.x(), f.y());
  }
  devices::hmc5883l::Config c;
  c.rate = devices::hmc5883l::OutputRate::k75Hz;  // more samples for the fit per turn
  devices::hmc5883l::Hmc5883l mag(s.bus(), chip.address, s.clock(), c);
  IMULAB_TRY(mag.initialise());
  if (s.emulated() && !o.guided) {
    // The thesis turned the board once, level (SPEC §2); the ellipsoid fit needs the whole sphere.
    const sim::RigScript script = o.method == "thesis" ? sim::level_turn() : sim::full_sphere_tumble();
    s.stick()->physics().set_motion(script.motion);
    while (s.clock().now() < script.duration) {
      IMULAB_TRY_ASSIGN(auto sample, mag.read_when_ready(from_seconds(1.0)));
      if (!(sample.flags & devices::kOverflow)) in.samples_uT.push_back(sample.value);
    }
  } else {
    IMULAB_TRY_ASSIGN(in.samples_uT, guided_mag(s, o, mag));
  }
  return in;
}

Result<GyroInput> live_gyro(Session& s, const Options& o) {
  IMULAB_TRY_ASSIGN(const FoundChip chip, find_chip(s, "gyroscope"));
  GyroInput in;
  in.chip_id = chip.chip_id;
  devices::itg3200::Itg3200 gyro(s.bus(), chip.address, s.clock());
  IMULAB_TRY(gyro.initialise());
  const double duration_s = o.duration_s.value_or(kGyroDefaultDuration_s);
  if (s.emulated() && !o.guided) {
    // The rig holds the board still from power-on while the die warms.
    EmulatedOperator rig(s, 0);
    if (o.sim_shake == 1) rig.perform(sim::hold_still(rig.attitude(), duration_s, kRigShakeStart_s, kRigShake_s), 0.0);
    IMULAB_TRY_ASSIGN(in.samples, record_gyro(gyro, s.clock(), duration_s, false));
    return in;
  }
  Console console("imulab calibrate");
  EmulatedOperator op(s, o.sim_shake);
  for (int attempt = 0;; ++attempt) {
    const auto answer = console.wait_enter(fmt::format(
        "gyroscope: put the board down on a steady surface and leave it untouched for {:.0f} s (best right after "
        "power-on: the die warms meanwhile, which the temperature model needs); press Enter to start",
        duration_s));
    if (answer != Console::Answer::Enter) return stopped_by(answer, "before the hold began");
    if (op.shakes(1, attempt))
      op.perform(sim::hold_still(op.attitude(), duration_s, kRigShakeStart_s, kRigShake_s), 0.0);
    IMULAB_TRY_ASSIGN(in.samples, record_gyro(gyro, s.clock(), duration_s, true));
    auto check = calib::calibrate_gyro(in.samples, in.fit);
    if (check.ok()) return in;
    say(check.error().message);
  }
}

}  // namespace imulab::app::calibrate
