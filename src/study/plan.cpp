#include "study/plan.hpp"

#include <cmath>

#include "core/units.hpp"

namespace imulab::study {

using nlohmann::json;

std::shared_ptr<sim::ScriptedMotion> Plan::motion() const { return std::make_shared<sim::ScriptedMotion>(keys); }

std::vector<const Window*> Plan::in_phase(const std::string& phase) const {
  std::vector<const Window*> out;
  for (const auto& w : windows)
    if (w.phase == phase) out.push_back(&w);
  return out;
}

json to_json(const Plan& plan) {
  json keys = json::array();
  for (const auto& k : plan.keys)
    keys.push_back({k.t.count(), k.orientation.w(), k.orientation.x(), k.orientation.y(), k.orientation.z()});
  json windows = json::array();
  for (const auto& w : plan.windows)
    windows.push_back({{"phase", w.phase}, {"name", w.name}, {"start_ns", w.start.count()}, {"end_ns", w.end.count()},
                       {"ref", w.ref}});
  return {{"keys", keys},
          {"windows", windows},
          {"record_from_ns", plan.record_from.count()},
          {"duration_ns", plan.duration.count()}};
}

Result<Plan> plan_from_json(const json& j) {
  try {
    Plan p;
    for (const auto& k : j.at("keys")) {
      if (!k.is_array() || k.size() != 5) return make_error(ErrorKind::InvalidArgument, "study plan: a keyframe is not [t, w, x, y, z]");
      p.keys.push_back({Nanos(k[0].get<int64_t>()), Quat(k[1].get<double>(), k[2].get<double>(), k[3].get<double>(),
                                                        k[4].get<double>())});
    }
    for (const auto& w : j.at("windows"))
      p.windows.push_back({w.at("phase").get<std::string>(), w.at("name").get<std::string>(),
                           Nanos(w.at("start_ns").get<int64_t>()), Nanos(w.at("end_ns").get<int64_t>()), w.at("ref")});
    p.record_from = Nanos(j.at("record_from_ns").get<int64_t>());
    p.duration = Nanos(j.at("duration_ns").get<int64_t>());
    if (p.keys.empty()) return make_error(ErrorKind::InvalidArgument, "study plan: no keyframes");
    for (size_t i = 1; i < p.keys.size(); ++i)
      if (p.keys[i].t <= p.keys[i - 1].t)
        return make_error(ErrorKind::InvalidArgument, "study plan: keyframes not in increasing time");
    return p;
  } catch (const json::exception& e) {
    return make_error(ErrorKind::InvalidArgument, std::string("study plan: ") + e.what());
  }
}

PlanBuilder::PlanBuilder(const Quat& start) : q_(start.normalized()) { plan_.keys.push_back({Nanos(0), q_}); }

void PlanBuilder::key(Nanos t, const Quat& q) {
  if (t > plan_.keys.back().t) {
    plan_.keys.push_back({t, q.normalized()});
  } else {
    plan_.keys.back().orientation = q.normalized();
  }
}

void PlanBuilder::move_to(const Quat& q, double seconds) {
  // Slerp takes the shorter way; a turn of more than 180° must be split by the caller (turn_about).
  Quat target = q.normalized();
  if (q_.dot(target) < 0.0) target.coeffs() = -target.coeffs();
  t_ += from_seconds(seconds);
  key(t_, target);
  q_ = target;
}

Window PlanBuilder::hold(double seconds, const std::string& phase, const std::string& name, json ref) {
  Window w{phase, name, t_, t_ + from_seconds(seconds), std::move(ref)};
  key(t_, q_);
  t_ = w.end;
  key(t_, q_);
  if (!phase.empty()) plan_.windows.push_back(w);
  return w;
}

Window PlanBuilder::turn_about(const Vec3& board_axis, double angle_deg, double rate_dps, const std::string& phase,
                               const std::string& name, json ref) {
  Window w{phase, name, t_, t_, std::move(ref)};
  key(t_, q_);
  const int pieces = std::max(1, static_cast<int>(std::ceil(std::abs(angle_deg) / 90.0 - 1e-9)));
  const double piece_deg = angle_deg / pieces;
  const double piece_s = std::abs(piece_deg) / rate_dps;
  for (int i = 0; i < pieces; ++i) {
    q_ = (q_ * Quat(Eigen::AngleAxisd(units::deg_to_rad(piece_deg), board_axis.normalized()))).normalized();
    t_ += from_seconds(piece_s);
    key(t_, q_);
  }
  w.end = t_;
  if (!phase.empty()) plan_.windows.push_back(w);
  return w;
}

void PlanBuilder::append(const sim::RigScript& script, const std::string& phase, double move_s) {
  const auto& keys = script.motion->keyframes();
  move_to(keys.front().orientation, move_s);
  const Nanos offset = t_ - keys.front().t;
  for (const auto& k : keys) {
    Quat q = k.orientation;
    if (q_.dot(q) < 0.0) q.coeffs() = -q.coeffs();
    key(k.t + offset, q);
    q_ = q;
  }
  for (const auto& p : script.poses) {
    const Vec3 up = p.orientation.conjugate() * Vec3::UnitZ();
    plan_.windows.push_back({phase, p.name, p.start + offset, p.end + offset,
                             json{{"up", {up.x(), up.y(), up.z()}},
                                  {"q", {p.orientation.w(), p.orientation.x(), p.orientation.y(), p.orientation.z()}}}});
  }
  t_ = std::max(t_, script.duration + offset);
  key(t_, q_);
}

Plan PlanBuilder::build() {
  plan_.duration = t_;
  return plan_;
}

}  // namespace imulab::study
