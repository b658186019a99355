#include "study/guided.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <deque>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "calib/accel_calibration.hpp"
#include "core/units.hpp"
#include "devices/probe/probe.hpp"
#include "devices/stick/sensor_stick.hpp"
#include "record/codec.hpp"
#include "record/reader.hpp"
#include "record/writer.hpp"
#include "replay/chip_description.hpp"
#include "replay/replay.hpp"
#include "runtime/acquisition.hpp"
#include "sim/stick.hpp"
#include "study/acquire.hpp"
#include "study/experiment.hpp"

namespace imulab::study {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;
using Keyframe = sim::ScriptedMotion::Keyframe;

constexpr const char* kStopDevice = "study: stopped";
constexpr const char* kStepKey = "study_step";
// Acquisition continues this long after a step's last window (its samples
// come in with up to a second's latency through the loop).
constexpr double kGuidedTail_s = 1.5;
// Motion to the gyroscope: a change of more than this within 0.5 s, above
// its noise at rest and below a hand's tremor.
constexpr double kGuidedGyroStep_dps = 1.5;

// ---- the plan, read as a person's steps ----

double rotation_deg(const Quat& a, const Quat& b) { return angle_between_deg(a, b); }

// Still over [a, b]: every keyframe there at the orientation of a.
bool still_between(const Plan& p, const sim::ScriptedMotion& m, Nanos a, Nanos b) {
  const Quat qa = m.at(a).orientation;
  if (rotation_deg(qa, m.at(b).orientation) > 0.01) return false;
  for (const auto& k : p.keys)
    if (k.t > a && k.t < b && rotation_deg(qa, k.orientation) > 0.01) return false;
  return true;
}

std::string pose_text(const Quat& q) {
  // The board's up direction gives roll and pitch (the thesis's tilt angles,
  // SPEC §2); the heading of board x from true north (experiment.hpp).
  const Vec3 up = q.conjugate() * Vec3::UnitZ();
  // Nose straight up or down (pitch ±90°): roll is undefined, shown as 0.
  const double roll = std::hypot(up.y(), up.z()) < 1e-3 ? 0.0 : units::rad_to_deg(std::atan2(up.y(), up.z()));
  const double pitch = units::rad_to_deg(std::atan2(-up.x(), std::hypot(up.y(), up.z())));
  const auto r = [](double v) { return std::abs(v) < 0.05 ? 0.0 : v; };
  return fmt::format("roll {:.0f}°, pitch {:.0f}°, heading {:.0f}°", r(roll), r(pitch), r(truth_heading_deg(q)));
}

// The segment (a, b] as a person's sequence: "hold 21 s; turn 30° about
// board X at 30 °/s; ...", from the keyframes.
std::string sequence_text(const Plan& p, Nanos a, Nanos b) {
  struct Piece {
    bool turn;
    double seconds;
    double angle_deg;
    Vec3 axis;
  };
  std::vector<Piece> pieces;
  Nanos t_prev = a;
  const auto m = p.motion();
  Quat q_prev = m->at(a).orientation;
  std::vector<Nanos> times;
  for (const auto& k : p.keys)
    if (k.t > a && k.t < b) times.push_back(k.t);
  times.push_back(b);
  for (Nanos t : times) {
    const Quat q = m->at(t).orientation;
    const double dt = to_seconds(t - t_prev);
    if (dt <= 0) continue;
    const double ang = rotation_deg(q_prev, q);
    Vec3 axis = Vec3::Zero();
    if (ang > 0.01) {
      const Eigen::AngleAxisd aa(q_prev.conjugate() * q);  // in board axes
      axis = aa.axis() * (aa.angle() > M_PI ? -1.0 : 1.0);
    }
    const bool turn = ang > 0.01;
    if (!pieces.empty() && pieces.back().turn == turn &&
        (!turn || (pieces.back().axis.dot(axis) > 0.999 &&
                   std::abs(pieces.back().angle_deg / pieces.back().seconds - ang / dt) < 0.01 * ang / dt + 1e-9))) {
      pieces.back().seconds += dt;
      pieces.back().angle_deg += ang;
    } else {
      pieces.push_back({turn, dt, ang, axis});
    }
    t_prev = t;
    q_prev = q;
  }
  std::string out;
  const size_t shown = std::min<size_t>(pieces.size(), 6);
  for (size_t i = 0; i < shown; ++i) {
    const Piece& x = pieces[i];
    std::string s;
    if (!x.turn) {
      s = fmt::format("hold still {:.0f} s", x.seconds);
    } else {
      const Vec3 a3 = x.axis;
      std::string axis_name;
      for (int k = 0; k < 3; ++k)
        if (std::abs(a3[k]) > 0.99) axis_name = fmt::format("{}{}", a3[k] > 0 ? "+" : "−", "XYZ"[k]);
      if (axis_name.empty()) axis_name = fmt::format("({:.2f}, {:.2f}, {:.2f})", a3.x(), a3.y(), a3.z());
      s = fmt::format("turn {:.0f}° about board {} at about {:.0f} °/s", x.angle_deg, axis_name,
                      x.angle_deg / x.seconds);
    }
    out += (out.empty() ? "" : "; ") + s;
  }
  if (pieces.size() > shown) {
    double total = 0;
    for (const auto& x : pieces) total += x.seconds;
    out += fmt::format("; ... ({} moves and holds in all, {:.0f} s)", pieces.size(), total);
  }
  return out;
}

}  // namespace

std::vector<GuidedStep> guided_steps(const Plan& plan) {
  std::vector<Nanos> ends;
  for (const auto& w : plan.windows) ends.push_back(w.end);
  std::sort(ends.begin(), ends.end());
  ends.erase(std::unique(ends.begin(), ends.end()), ends.end());
  std::vector<Nanos> cuts;
  for (Nanos b : ends) {
    bool straddled = false;
    for (const auto& w : plan.windows) straddled = straddled || (w.start < b && b < w.end);
    if (!straddled) cuts.push_back(b);
  }
  const auto motion = plan.motion();
  std::vector<GuidedStep> steps;
  Nanos from{0};
  for (Nanos to : cuts) {
    GuidedStep s;
    s.index = steps.size();
    s.from = from;
    s.to = to;
    for (size_t i = 0; i < plan.windows.size(); ++i) {
      const Window& w = plan.windows[i];
      if (w.start >= from && w.end <= to) s.windows.push_back(i);
      if (w.end == to && w.end - w.start >= Nanos(1'000'000'000) && still_between(plan, *motion, w.start, w.end))
        s.hold = i;
    }
    if (s.windows.empty()) continue;
    std::string names;
    for (size_t i : s.windows) names += (names.empty() ? "" : ", ") + plan.windows[i].name;
    s.instructions = fmt::format("{}: from {}: {}", names, pose_text(motion->at(from).orientation),
                                 sequence_text(plan, from, to));
    if (s.hold)
      s.instructions += fmt::format(" (the rig ends at {}; the hold is timed from when it is still)",
                                    pose_text(motion->at(to).orientation));
    steps.push_back(std::move(s));
    from = to;
  }
  return steps;
}

std::string emulator_identity(const StudyOptions& o, bool guided) {
  const std::string toml = sim::to_toml([&] {
    sim::StickConfig c = o.config;
    c.seed = 0;  // replaced per experiment from the study's seed
    return c;
  }());
  const uint32_t crc = record::codec::crc32({reinterpret_cast<const uint8_t*>(toml.data()), toml.size()});
  return fmt::format("emulator, {}, seed {}, {}, configuration crc32 {:08x}", guided ? "guided" : "rig script", o.seed,
                     o.quick ? "quick" : "default", crc);
}

namespace {

std::optional<std::string> header_extra(const record::Header& h, const char* key) {
  for (const auto& [k, v] : h.extra)
    if (k == key) return v;
  return std::nullopt;
}

Error stop_error(const std::string& message) {
  Error e = make_error(ErrorKind::NotReady, message);
  e.device = kStopDevice;
  return e;
}

// A JSON file replaced atomically and made durable: written beside, synced,
// renamed over, the directory synced (the step's completion mark).
Status write_durable(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return make_error(ErrorKind::Io, "cannot create the file", errno).with_device(tmp.string());
  size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = errno;
      ::close(fd);
      return make_error(ErrorKind::Io, "cannot write the file", err).with_device(tmp.string());
    }
    done += static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0) {
    const int err = errno;
    ::close(fd);
    return make_error(ErrorKind::Io, "cannot sync the file", err).with_device(tmp.string());
  }
  ::close(fd);
  if (::rename(tmp.c_str(), path.c_str()) != 0)
    return make_error(ErrorKind::Io, "cannot rename the file", errno).with_device(path.string());
  const int dfd = ::open(path.parent_path().c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
  return {};
}

fs::path steps_dir(const fs::path& out, const std::string& experiment) {
  return out / "recordings" / (experiment + ".steps");
}
fs::path step_recording(const fs::path& dir, size_t index) { return dir / fmt::format("{:03d}.imrec", index + 1); }
fs::path step_mark(const fs::path& dir, size_t index) { return dir / fmt::format("{:03d}.json", index + 1); }

// A step is complete when its recording closed cleanly and its mark exists.
std::optional<json> complete_step(const fs::path& dir, size_t index) {
  std::error_code ec;
  if (!fs::exists(step_mark(dir, index), ec)) return std::nullopt;
  // Streamed, no sample kept: only the blocks' checks and the end block are needed.
  auto reader = record::RecordingReader::scan(step_recording(dir, index).string(), [](const record::SampleRecord&) {});
  if (!reader || !reader->recovery().complete()) return std::nullopt;
  try {
    std::ifstream f(step_mark(dir, index));
    return json::parse(f);
  } catch (const json::exception&) {
    return std::nullopt;
  }
}

json window_json(const Window& w) {
  return {{"phase", w.phase}, {"name", w.name}, {"start_ns", w.start.count()}, {"end_ns", w.end.count()}, {"ref", w.ref}};
}
Window window_from(const json& j) {
  return {j.at("phase").get<std::string>(), j.at("name").get<std::string>(), Nanos(j.at("start_ns").get<int64_t>()),
          Nanos(j.at("end_ns").get<int64_t>()), j.at("ref")};
}

Quat small_rotation(std::mt19937_64& rng, double max_deg) {
  std::normal_distribution<double> n(0.0, 1.0);
  Vec3 axis(n(rng), n(rng), n(rng));
  axis.normalize();
  std::uniform_real_distribution<double> u(-max_deg, max_deg);
  return Quat(Eigen::AngleAxisd(units::deg_to_rad(u(rng)), axis));
}

// The person at the rig, when it is the emulator's: after Enter, a moment to
// react, the step's segment as planned, then — coming into the held pose —
// a human's imperfection: the pose first ~2° off, a little shake, then
// settled within the protractor's resolution (0.5°, SPEC §2: ±0.25° off the
// mark at most). The keyframes it sets are the rig's ground truth.
class EmulatedOperator {
 public:
  EmulatedOperator(sim::EmulatedStick& stick, Clock& clock, uint64_t seed) : stick_(stick), clock_(clock), rng_(seed) {}

  struct Performed {
    Nanos shift{0};  // plan time + shift = clock time, for the segment before the hold
    std::vector<Keyframe> keys;
  };

  Performed perform(const Plan& plan, const GuidedStep& step, bool never_still) {
    const auto m = plan.motion();
    const Nanos now = clock_.now();
    Performed p;
    const Quat here = stick_.physics().truth(now).orientation;
    const auto add = [&p](Nanos t, Quat q) {
      if (!p.keys.empty() && p.keys.back().orientation.dot(q) < 0) q.coeffs() = -q.coeffs();
      if (!p.keys.empty() && t <= p.keys.back().t) t = p.keys.back().t + Nanos(1'000'000);
      p.keys.push_back({t, q.normalized()});
    };
    add(now, here);
    // React, then set the rig to the step's start (it is there already
    // unless the study resumed on a fresh power-on).
    const Nanos start = now + from_seconds(0.6) + (rotation_deg(here, m->at(step.from).orientation) > 0.01 ? from_seconds(1.5) : Nanos(0));
    p.shift = start - step.from;
    add(start, m->at(step.from).orientation);
    const Nanos pre_end = step.hold ? plan.windows[*step.hold].start : step.to;
    for (const auto& k : plan.keys)
      if (k.t > step.from && k.t < pre_end) add(k.t + p.shift, k.orientation);
    add(pre_end + p.shift, m->at(pre_end).orientation);
    if (!step.hold) {
      stick_.physics().set_motion(std::make_shared<sim::ScriptedMotion>(p.keys));
      return p;
    }
    const Window& h = plan.windows[*step.hold];
    const Quat pose = m->at(h.start).orientation;
    Nanos t = pre_end + p.shift;
    add(t += from_seconds(0.8), small_rotation(rng_, 2.5) * pose);
    const Quat settled = small_rotation(rng_, 0.25) * pose;
    const double hold_s = to_seconds(h.end - h.start) + 4 * kGuidedRestHold_s + 1.0 + kGuidedTail_s;
    if (never_still) {
      // Fidgets throughout: ±6° every 0.3 s, well above rest detection's σ.
      const Nanos end = t + from_seconds(hold_s * 1.5 + kGuidedRestSlack_s + 10.0);
      for (int k = 0; t < end; ++k) add(t += from_seconds(0.3), small_rotation(rng_, 6.0) * settled);
    } else {
      // ±2°: a hand's tremor, above what rest detection takes as still
      // (0.2 m/s², about 1.2° of tilt), so the hold starts after it.
      for (int k = 0; k < 8; ++k) add(t += from_seconds(0.15), small_rotation(rng_, 2.0) * pose);
      add(t += from_seconds(0.8), settled);
      add(t + from_seconds(hold_s), settled);
    }
    stick_.physics().set_motion(std::make_shared<sim::ScriptedMotion>(p.keys));
    return p;
  }

 private:
  sim::EmulatedStick& stick_;
  Clock& clock_;
  std::mt19937_64 rng_;
};

json spec_to_json(const AcquireSpec& s) {
  return {{"thesis_loop", s.thesis_loop}, {"gyro_rate_divider", s.gyro_rate_divider}, {"mag_rate_hz", s.mag_rate_hz}};
}

devices::hmc5883l::OutputRate mag_rate(double hz) {
  using R = devices::hmc5883l::OutputRate;
  for (R r : {R::k0_75Hz, R::k1_5Hz, R::k3Hz, R::k7_5Hz, R::k15Hz, R::k30Hz, R::k75Hz})
    if (std::abs(devices::hmc5883l::output_rate_hz(r) - hz) < 1e-9) return r;
  return R::k3Hz;
}

// One experiment's live stick and acquisition, for as many steps as asked.
class StepRunner {
 public:
  StepRunner(const GuidedOptions& o, const GuidedIo& io, const Experiment& e, size_t exp_index, std::string identity)
      : o_(o), io_(io), e_(e), exp_index_(exp_index), identity_(std::move(identity)) {}

  Status open(Nanos resume_after) {
    if (o_.hardware_bus == nullptr) {
      clock_ = std::make_unique<VirtualClock>(resume_after);
      sim::StickConfig cfg = o_.study.config;
      cfg.seed = experiment_seed(o_.study.seed, exp_index_);
      emu_ = std::make_unique<sim::EmulatedStick>(cfg, *clock_);
      emu_->physics().set_motion(std::make_shared<sim::ScriptedMotion>(
          std::vector<Keyframe>{{resume_after, e_.plan(o_.study.quick).keys.front().orientation}}));
      op_.emplace(*emu_, *clock_, cfg.seed * 7919 + 17);
      scenario_ = sim::to_toml(cfg);
      seed_ = cfg.seed;
    }
    bus::I2cBus& bus = emu_ ? emu_->bus() : *o_.hardware_bus;
    Clock& clock = emu_ ? static_cast<Clock&>(*clock_) : *o_.hardware_clock;
    probe_ = devices::probe_sensor_stick(bus);
    devices::StickConfig drivers;
    drivers.gyro.sample_rate_divider = e_.spec.gyro_rate_divider;
    drivers.hmc5883l.rate = mag_rate(e_.spec.mag_rate_hz);
    std::vector<std::string> notes;
    IMULAB_TRY_ASSIGN(stick_, devices::SensorStick::open(bus, clock, probe_, drivers, notes));
    ac_ = e_.spec.thesis_loop ? runtime::AcquisitionConfig::thesis() : runtime::AcquisitionConfig{};
    ring_ = std::make_unique<runtime::SampleRing>(1 << 14);
    acq_ = std::make_unique<runtime::Acquisition>(
        runtime::AcquisitionDevices{stick_->accel(), stick_->gyro(), stick_->hmc5883l(), stick_->qmc5883l()}, clock,
        *ring_, ac_);
    IMULAB_TRY(acq_->initialise());
    chips_ = replay::describe_chips(bus, probe_, *stick_);
    return {};
  }

  Clock& clock() { return emu_ ? static_cast<Clock&>(*clock_) : *o_.hardware_clock; }

  // One attempt at a step. Ok(json mark) when done; Ok(nullopt) with
  // `reason` when it must be asked again; an error on a stop or a failure.
  Result<std::optional<json>> attempt(const Plan& plan, const GuidedStep& step, const fs::path& dir, bool never_still,
                                      std::string& reason) {
    Clock& clock = this->clock();
    const Nanos t_enter = clock.now();
    std::optional<EmulatedOperator::Performed> perf;
    if (op_) perf = op_->perform(plan, step, never_still);

    record::Header h = record::header_for_now();
    h.software_version = "imulab 0.1.0";
    h.emulated = emu_ != nullptr;
    h.emulator_seed = seed_;
    h.scenario_toml = scenario_;
    h.extra.emplace_back(replay::kScheduleKey, replay::schedule_name(ac_.schedule));
    h.extra.emplace_back(kExperimentKey, e_.name);
    h.extra.emplace_back(kSpecKey, spec_to_json(e_.spec).dump());
    h.extra.emplace_back(kIdentityKey, identity_);
    h.extra.emplace_back(kStepKey, std::to_string(step.index + 1));
    h.chips = chips_;
    const fs::path path = step_recording(dir, step.index);
    std::error_code ec;
    fs::remove(step_mark(dir, step.index), ec);
    fs::remove(path, ec);
    record::WriterOptions wo;
    wo.max_samples_per_block = emu_ ? 4096 : 256;
    wo.max_block_span = emu_ ? Nanos(20'000'000'000) : Nanos(500'000'000);
    IMULAB_TRY_ASSIGN(auto writer, record::RecordingWriter::create(path.string(), h, wo));

    const double nominal_s = to_seconds(step.to - step.from);
    const Nanos pre_nominal = (step.hold ? plan.windows[*step.hold].start : step.to) - step.from;
    const bool moves_before = [&] {
      const auto m = plan.motion();
      const Nanos pre_end = step.from + pre_nominal;
      return rotation_deg(m->at(step.from).orientation, m->at(pre_end).orientation) > 0.01 ||
             std::any_of(plan.keys.begin(), plan.keys.end(), [&](const Keyframe& k) {
               return k.t > step.from && k.t < pre_end && rotation_deg(m->at(step.from).orientation, k.orientation) > 0.01;
             });
    }();
    const Nanos rest_deadline = t_enter + from_seconds(nominal_s * 1.5 + kGuidedRestSlack_s);
    // On hardware a step without a hold ends at the first rest after the
    // motion (the person's turn takes what it takes); on the emulator at the
    // planned end.
    const Nanos planned_end = perf ? step.to + perf->shift : Nanos::max();

    calib::LiveRestDetector rest(kGuidedRestHold_s);
    bool motion_seen = !moves_before;
    std::deque<std::pair<Nanos, Vec3>> gyro_recent;
    Nanos last_motion = t_enter;
    std::optional<Nanos> hold_start, end_at;
    Vec3 hold_sum = Vec3::Zero(), hold_sq = Vec3::Zero();
    size_t hold_n = 0;
    Nanos next = clock.now();
    for (;;) {
      if (io_.stop_requested && io_.stop_requested()) return stop_error("Ctrl-C");
      next += ac_.base_period;
      clock.sleep_until(next);
      acq_->cycle();
      devices::SensorSample s;
      while (ring_->try_pop(s)) {
        // Samples of the previous step's tail that came in late (the
        // slower chips' latency) are still of the rig held: kept. Older
        // ones (a chip's FIFO from before) are not of this step.
        if (s.sample.t < t_enter - from_seconds(kGuidedTail_s)) continue;
        IMULAB_TRY(writer->append(s));
        if (s.sensor == devices::SensorId::Gyro) {
          // The accelerometer is blind to a turn about the vertical: the
          // gyroscope's change over 0.5 s (its bias, up to ±40 °/s on the
          // ITG-3200, cancels) tells motion too.
          gyro_recent.emplace_back(s.sample.t, s.sample.value);
          while (gyro_recent.size() > 1 && s.sample.t - gyro_recent.front().first > from_seconds(0.5))
            gyro_recent.pop_front();
          if ((s.sample.value - gyro_recent.front().second).cwiseAbs().maxCoeff() > units::deg_to_rad(kGuidedGyroStep_dps)) {
            motion_seen = true;
            last_motion = s.sample.t;
          }
          continue;
        }
        if (s.sensor != devices::SensorId::Accel) continue;
        const double ts = to_seconds(s.sample.t);
        if (step.hold && !hold_start && motion_seen) {
          // Before the planned pre-hold segment is over on the emulator, a
          // rest is a pause in the move, not the pose.
          if (perf && s.sample.t < plan.windows[*step.hold].start + perf->shift) continue;
          auto pose = rest.push({ts, s.sample.value});
          if (pose && from_seconds(pose->t_start_s - kGuidedRestHold_s) < last_motion) {
            rest.reset();  // still to the accelerometer, turning to the gyroscope
            pose.reset();
          }
          if (pose) {
            const Vec3 asked_up = plan.motion()->at(plan.windows[*step.hold].start).orientation.conjugate() * Vec3::UnitZ();
            const double off = units::rad_to_deg(std::atan2(pose->mean_mps2.cross(asked_up).norm(), pose->mean_mps2.dot(asked_up)));
            if (off > 15.0) {
              reason = fmt::format("the rig came to rest {:.0f}° from the asked pose", off);
              return std::optional<json>();
            }
            hold_start = from_seconds(pose->t_start_s);
            end_at = *hold_start + (plan.windows[*step.hold].end - plan.windows[*step.hold].start);
          }
        } else if (!step.hold && !perf && motion_seen && !end_at) {
          auto pose = rest.push({ts, s.sample.value});
          if (pose && from_seconds(pose->t_start_s - kGuidedRestHold_s) < last_motion) {
            rest.reset();
            pose.reset();
          }
          if (pose) end_at = from_seconds(pose->t_start_s);
        }
        if (hold_start && s.sample.t >= *hold_start && s.sample.t <= *end_at) {
          hold_sum += s.sample.value;
          hold_sq += s.sample.value.cwiseAbs2();
          ++hold_n;
        }
      }
      if (!end_at && planned_end != Nanos::max() && !step.hold) end_at = planned_end;
      // The rig is held a little past the window (kGuidedTail_s): the slower
      // chips' samples of its last instants arrive after it.
      if (end_at && clock.now() >= *end_at + from_seconds(kGuidedTail_s)) break;
      if (!hold_start && clock.now() > rest_deadline && (step.hold || !perf)) {
        reason = fmt::format("not still within {:.0f} s (σ at least {:.2f} m/s²)", to_seconds(rest_deadline - t_enter),
                             rest.least_stddev_mps2());
        return std::optional<json>();
      }
    }
    if (hold_n > 2) {
      const Vec3 mean = hold_sum / static_cast<double>(hold_n);
      const Vec3 var = (hold_sq / static_cast<double>(hold_n) - mean.cwiseAbs2()).cwiseMax(0.0);
      const double sd = var.cwiseSqrt().maxCoeff();
      // Twice rest detection's σ: the rig was moved during the hold.
      if (sd > 2 * calib::RestDetectionParams{}.max_stddev_mps2) {
        reason = fmt::format("the rig moved during the hold (σ {:.2f} m/s²)", sd);
        return std::optional<json>();
      }
    }
    IMULAB_TRY(writer->close());

    // The windows where they were found: the hold from rest detection, the
    // others by the segment's start (the emulator's, or on hardware anchored
    // on the hold, else on Enter).
    Nanos shift = perf ? perf->shift : (hold_start ? *hold_start - plan.windows[*step.hold].start : t_enter - step.from);
    json windows = json::array();
    for (size_t i : step.windows) {
      Window w = plan.windows[i];
      if (step.hold && i == *step.hold) {
        w.start = *hold_start;
        w.end = *end_at;
      } else if (!step.hold && !perf && w.end == step.to) {
        w.start += shift;
        w.end = *end_at;
      } else {
        w.start += shift;
        w.end += shift;
      }
      if (w.ref.contains("hold_start_ns"))
        w.ref["hold_start_ns"] = w.ref["hold_start_ns"].get<int64_t>() + shift.count();
      windows.push_back(window_json(w));
    }
    json keys = json::array();
    if (perf) {
      for (const auto& k : perf->keys)
        keys.push_back({k.t.count(), k.orientation.w(), k.orientation.x(), k.orientation.y(), k.orientation.z()});
    } else {
      // Hardware: the asked poses (the person's own are not known).
      for (const auto& k : plan.keys)
        if (k.t >= step.from && k.t <= step.to)
          keys.push_back({(k.t + shift).count(), k.orientation.w(), k.orientation.x(), k.orientation.y(), k.orientation.z()});
    }
    return std::optional<json>(json{{"step", step.index + 1},
                                    {"identity", identity_},
                                    {"windows", windows},
                                    {"keys", keys},
                                    {"first_ns", t_enter.count()},
                                    {"last_ns", (*end_at + from_seconds(kGuidedTail_s)).count()}});
  }

 private:
  const GuidedOptions& o_;
  const GuidedIo& io_;
  const Experiment& e_;
  size_t exp_index_;
  std::string identity_;
  std::unique_ptr<VirtualClock> clock_;
  std::unique_ptr<sim::EmulatedStick> emu_;
  std::optional<EmulatedOperator> op_;
  std::string scenario_;
  uint64_t seed_ = 0;
  devices::ProbeReport probe_;
  std::unique_ptr<devices::SensorStick> stick_;
  runtime::AcquisitionConfig ac_;
  std::unique_ptr<runtime::SampleRing> ring_;
  std::unique_ptr<runtime::Acquisition> acq_;
  std::vector<record::ChipInfo> chips_;
};

// Joins the experiment's complete steps into recordings/<name>.imrec, the
// plan re-timed: the truth keyframes performed, the windows where found.
Status join_steps(const fs::path& out, const Experiment& e, const std::vector<GuidedStep>& steps) {
  const fs::path dir = steps_dir(out, e.name);
  Plan plan;
  std::optional<record::Header> header;
  // Two passes over the step files, streamed (record::RecordingReader::scan),
  // so that joining holds no samples (an Allan step is hours of them): the
  // first finds each step's shift and the plan the header carries, the
  // second appends every sample, shifted, to the joined recording.
  std::vector<Nanos> deltas;
  std::optional<Nanos> last_t;  // the last sample so far, shifted
  for (const auto& st : steps) {
    auto mark = complete_step(dir, st.index);
    if (!mark) return make_error(ErrorKind::InvalidArgument, "a step is missing").with_device(step_mark(dir, st.index).string());
    std::optional<Nanos> step_last;
    IMULAB_TRY_ASSIGN(auto reader, record::RecordingReader::scan(step_recording(dir, st.index).string(),
                                                                 [&](const record::SampleRecord& s) { step_last = s.sample.t; }));
    if (!header) header = reader.header();
    // A later step earlier in time (the board's clock restarted): moved after the previous one.
    Nanos delta{0};
    const Nanos first((*mark)["first_ns"].get<int64_t>());
    if (last_t && first <= *last_t) delta = *last_t - first + Nanos(1'000'000'000);
    deltas.push_back(delta);
    if (step_last) last_t = *step_last + delta;
    for (const auto& k : (*mark)["keys"]) {
      const Nanos t = Nanos(k[0].get<int64_t>()) + delta;
      Quat q(k[1].get<double>(), k[2].get<double>(), k[3].get<double>(), k[4].get<double>());
      if (!plan.keys.empty() && t <= plan.keys.back().t) continue;
      if (!plan.keys.empty() && plan.keys.back().orientation.dot(q) < 0) q.coeffs() = -q.coeffs();
      plan.keys.push_back({t, q});
    }
    for (const auto& wj : (*mark)["windows"]) {
      Window w = window_from(wj);
      w.start += delta;
      w.end += delta;
      if (w.ref.contains("hold_start_ns")) w.ref["hold_start_ns"] = w.ref["hold_start_ns"].get<int64_t>() + delta.count();
      plan.windows.push_back(w);
    }
  }
  if (!header || plan.keys.empty()) return make_error(ErrorKind::InvalidArgument, "no steps to join").with_device(dir.string());
  plan.duration = last_t ? std::max(plan.keys.back().t, *last_t) : plan.keys.back().t;
  record::Header h = *header;
  std::vector<std::pair<std::string, std::string>> extra;
  for (const auto& kv : h.extra)
    if (kv.first != kStepKey) extra.push_back(kv);
  extra.emplace_back(kPlanKey, to_json(plan).dump());
  extra.emplace_back(kGuidedKey, fmt::format("{} steps, joined from {}", steps.size(),
                                             fs::relative(dir, out / "recordings").string()));
  h.extra = extra;
  const fs::path path = out / "recordings" / (e.name + ".imrec");
  record::WriterOptions wo;
  wo.overwrite = true;
  wo.max_samples_per_block = 4096;
  wo.max_block_span = Nanos(20'000'000'000);
  IMULAB_TRY_ASSIGN(auto writer, record::RecordingWriter::create(path.string(), h, wo));
  for (size_t i = 0; i < steps.size(); ++i) {
    Status appended;
    IMULAB_TRY(record::RecordingReader::scan(step_recording(dir, steps[i].index).string(),
                                             [&](const record::SampleRecord& s) {
                                               if (!appended.ok()) return;
                                               record::SampleRecord shifted = s;
                                               shifted.sample.t += deltas[i];
                                               appended = writer->append(shifted);
                                             }));
    IMULAB_TRY(appended);
  }
  return writer->close();
}

std::string hardware_identity(const std::vector<record::ChipInfo>& chips, bool quick) {
  std::string board;
  for (const auto& c : chips) board += fmt::format("{}{} {} at 0x{:02x}", board.empty() ? "" : ", ", c.part, c.chip_id, c.address);
  return fmt::format("hardware, guided, {}, board: {}", quick ? "quick" : "default", board);
}

}  // namespace

Status check_identity(const fs::path& out, const std::string& identity) {
  const fs::path rec = out / "recordings";
  std::error_code ec;
  if (!fs::is_directory(rec, ec)) return {};
  const auto refuse = [&](const fs::path& p, const std::string& found) -> Status {
    return make_error(ErrorKind::InvalidArgument,
                      fmt::format("--out {} holds the recordings of another study ({}; this run: {}): use another "
                                  "--out, or the same options as before",
                                  out.string(), found, identity))
        .with_device(p.string());
  };
  for (const auto& entry : fs::recursive_directory_iterator(rec, ec)) {
    const fs::path& p = entry.path();
    if (p.extension() == ".imrec") {
      // Only the header is needed: streamed, no sample kept.
      auto reader = record::RecordingReader::scan(p.string(), [](const record::SampleRecord&) {});
      if (!reader) continue;  // a file cut before its header: redone
      const auto id = header_extra(reader->header(), kIdentityKey);
      if (id && *id != identity) return refuse(p, *id);
    }
  }
  return {};
}

bool is_guided_stop(const Error& e) { return e.device == kStopDevice; }

Result<StudyResult> run_guided_study(const GuidedOptions& o, const GuidedIo& io, GuidedSummary& summary,
                                     const StudyProgress& progress) {
  std::set<std::string> only(o.study.only.begin(), o.study.only.end());
  for (const auto& n : o.study.only)
    if (find_experiment(n) == nullptr) return make_error(ErrorKind::InvalidArgument, fmt::format("unknown experiment \"{}\"", n));
  std::error_code ec;
  fs::create_directories(o.study.out / "recordings", ec);
  if (ec)
    return make_error(ErrorKind::Io, "cannot create --out: " + ec.message()).with_device(o.study.out.string());

  std::string identity;
  if (o.hardware_bus == nullptr) {
    identity = emulator_identity(o.study, true);
  } else {
    // The board's identity from a probe: its chips and their ID registers.
    const devices::ProbeReport probe = devices::probe_sensor_stick(*o.hardware_bus);
    std::vector<std::string> notes;
    IMULAB_TRY_ASSIGN(auto stick, devices::SensorStick::open(*o.hardware_bus, *o.hardware_clock, probe, {}, notes));
    auto chips = replay::describe_chips(*o.hardware_bus, probe, *stick);
    identity = hardware_identity(chips, o.study.quick);
  }
  IMULAB_TRY(check_identity(o.study.out, identity));
  io.say(fmt::format("guided study on {} into {}: each experiment's steps are recorded as they are taken; run the "
                     "same command again to resume an interrupted study",
                     o.hardware_bus == nullptr ? "the emulator (emulated operator)" : "the board", o.study.out.string()));

  const auto& list = experiments();
  std::vector<std::string> done_names;
  for (size_t i = 0; i < list.size(); ++i) {
    const Experiment& e = list[i];
    if (!only.empty() && !only.count(e.name)) continue;
    const fs::path joined = o.study.out / "recordings" / (e.name + ".imrec");
    const fs::path dir = steps_dir(o.study.out, e.name);
    const Plan plan = e.plan(o.study.quick);
    const auto steps = guided_steps(plan);
    if (recording_complete(joined.string(), e.name)) {
      summary.kept.push_back(e.name);
      io.say(fmt::format("{}: its recording is complete: kept, not asked again", e.name));
      if (progress) progress(i, list.size(), e.name, Stage::Reusing, 1.0);
      continue;
    }
    fs::create_directories(dir, ec);
    size_t kept = 0;
    Nanos last{0};
    for (const auto& st : steps)
      if (auto m = complete_step(dir, st.index)) {
        ++kept;
        last = std::max(last, Nanos((*m)["last_ns"].get<int64_t>()));
      }
    size_t first_missing = steps.size();
    for (const auto& st : steps)
      if (!complete_step(dir, st.index)) {
        first_missing = st.index;
        break;
      }
    if (kept > 0) {
      const std::string line =
          first_missing == steps.size()
              ? fmt::format("{}: all {} steps recorded before: kept; joining them", e.name, steps.size())
              : fmt::format("{}: {} of {} steps recorded before: kept; resuming at step {}", e.name, kept, steps.size(),
                            first_missing + 1);
      summary.resumed.push_back(line);
      io.say(line);
    }
    io.say(fmt::format("{} ({}): {} step{}. For each: do what is asked, then press Enter; the hold is timed from when "
                       "the rig is still. Ctrl-C stops; what is recorded is kept.",
                       e.name, e.title, steps.size(), steps.size() == 1 ? "" : "s"));
    StepRunner runner(o, io, e, i, identity);
    bool opened = false;
    for (const auto& st : steps) {
      if (complete_step(dir, st.index)) continue;
      if (!opened) {
        IMULAB_TRY(runner.open(last + Nanos(10'000'000'000)));
        opened = true;
      }
      for (int attempt = 0;; ++attempt) {
        ++summary.prompts;
        const Answer a = io.wait_enter(fmt::format("{} step {}/{}: {}; press Enter to start", e.name, st.index + 1,
                                                   steps.size(), st.instructions));
        if (a != Answer::Enter) {
          size_t have = 0;
          for (const auto& s2 : steps) have += complete_step(dir, s2.index) ? 1 : 0;
          return stop_error(fmt::format("{}: {} of {} steps of {} recorded (experiments complete: {}); run the same "
                                        "command again to resume",
                                        a == Answer::Stop ? "Ctrl-C" : "end of input", have, steps.size(), e.name,
                                        done_names.empty() ? std::string("none") : fmt::format("{}", fmt::join(done_names, ", "))));
        }
        std::string reason;
        const bool shake = o.sim_shake_step > 0 && attempt == 0 && static_cast<int>(st.index + 1) == o.sim_shake_step;
        auto r = runner.attempt(plan, st, dir, shake, reason);
        if (!r) {
          if (is_guided_stop(r.error())) {
            size_t have = 0;
            for (const auto& s2 : steps) have += complete_step(dir, s2.index) ? 1 : 0;
            return stop_error(fmt::format("Ctrl-C during step {}: {} of {} steps of {} recorded (experiments "
                                          "complete: {}); run the same command again to resume at step {}",
                                          st.index + 1, have, steps.size(), e.name,
                                          done_names.empty() ? std::string("none") : fmt::format("{}", fmt::join(done_names, ", ")),
                                          st.index + 1));
          }
          return r.error();
        }
        if (*r) {
          IMULAB_TRY(write_durable(step_mark(dir, st.index), (*r)->dump() + "\n"));
          io.say(fmt::format("{} step {}/{}: recorded", e.name, st.index + 1, steps.size()));
          if (progress) progress(i, list.size(), e.name, Stage::Recording, double(st.index + 1) / double(steps.size()));
          break;
        }
        io.say(fmt::format("{} step {}/{}: {}: do it again", e.name, st.index + 1, steps.size(), reason));
      }
    }
    IMULAB_TRY(join_steps(o.study.out, e, steps));
    done_names.push_back(e.name);
  }
  // Every selected experiment's joined recording is complete: the analyses.
  StudyOptions so = o.study;
  so.acquire = false;
  so.identity = identity;
  so.source = o.hardware_bus == nullptr ? "guided, emulated operator" : "guided, hardware";
  return run_study(so, progress);
}

}  // namespace imulab::study
