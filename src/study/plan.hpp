// What the virtual rig does during one experiment, and what the analysis
// needs to know about it afterwards: the ground-truth keyframes (board ->
// ENU, as sim::ScriptedMotion) and the named windows of interest (a
// protractor angle held, a turn, a rest), each with its reference values.
// A Plan travels inside the recording's header (as JSON), so a recording
// re-analysed with `imulab study --from` sees exactly what the live run saw.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/result.hpp"
#include "core/time.hpp"
#include "sim/physics.hpp"
#include "sim/rig.hpp"

namespace imulab::study {

struct Window {
  std::string phase;   // which part of the experiment: "x", "y", "turn", "rest", ...
  std::string name;    // "roll -30", "step 12", ...
  Nanos start{0};
  Nanos end{0};
  nlohmann::json ref = nlohmann::json::object();  // reference values (angle_deg, heading_deg, rate_dps, up, ...)
  double start_s() const { return to_seconds(start); }
  double end_s() const { return to_seconds(end); }
};

struct Plan {
  std::vector<sim::ScriptedMotion::Keyframe> keys;
  std::vector<Window> windows;
  // Samples before this are not recorded (a warm-up of the die before a
  // noise recording, IEEE Std 952 §A: thermal equilibrium first).
  Nanos record_from{0};
  Nanos duration{0};

  std::shared_ptr<sim::ScriptedMotion> motion() const;
  std::vector<const Window*> in_phase(const std::string& phase) const;
};

nlohmann::json to_json(const Plan& plan);
Result<Plan> plan_from_json(const nlohmann::json& j);

// Builds a plan as an experimenter works: hold a pose, turn to the next, sweep.
class PlanBuilder {
 public:
  explicit PlanBuilder(const Quat& start);
  Nanos now() const { return t_; }
  const Quat& orientation() const { return q_; }
  // Turn to `q` in `seconds` at a constant rate (slerp: the shorter way).
  void move_to(const Quat& q, double seconds);
  // Hold still for `seconds`; returns the window (added to the plan when phase is not empty).
  Window hold(double seconds, const std::string& phase = "", const std::string& name = "",
              nlohmann::json ref = nlohmann::json::object());
  // Turn by `angle_deg` about a board axis at `rate_dps`, in keyframes of at
  // most 90° (each is a constant-rate turn about that same board axis).
  Window turn_about(const Vec3& board_axis, double angle_deg, double rate_dps, const std::string& phase = "",
                    const std::string& name = "", nlohmann::json ref = nlohmann::json::object());
  // A sim::RigScript (six-position test, static poses, tumble), entered by a
  // move of move_s; its poses become windows of `phase` (ref: the pose's
  // "up" direction in board axes and its quaternion).
  void append(const sim::RigScript& script, const std::string& phase, double move_s);
  void add_window(Window w) { plan_.windows.push_back(std::move(w)); }
  void record_from_now() { plan_.record_from = t_; }
  Plan build();

 private:
  void key(Nanos t, const Quat& q);
  Plan plan_;
  Nanos t_{0};
  Quat q_;
};

}  // namespace imulab::study
