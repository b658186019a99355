#include "serve/protocol.hpp"

#include <cmath>
#include <ctime>
#include <nlohmann/json.hpp>

namespace imulab::serve {

using nlohmann::json;

namespace {

json base(const char* type) { return json{{"type", type}, {"version", kVersion}}; }

json opt(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }
json vec(const Vec3& v) { return json::array({v.x(), v.y(), v.z()}); }
json opt(const std::optional<Vec3>& v) { return v ? vec(*v) : json(nullptr); }

std::string dump(const json& j) {
  // Invalid UTF-8 in a message (a file name) is replaced, never thrown.
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

json counters_json(const devices::DeviceCounters& c) {
  return {{"samples", c.samples},         {"bus_errors", c.bus_errors},
          {"not_ready", c.not_ready},     {"saturated", c.saturated},
          {"overflows", c.overflows},     {"config_checks", c.config_checks},
          {"config_mismatches", c.config_mismatches}, {"reconfigurations", c.reconfigurations}};
}

Error bad(std::string why) { return make_error(ErrorKind::InvalidArgument, "message refused: " + std::move(why)); }

}  // namespace

double realtime_offset_s(const Clock& clock) {
  const auto realtime_ns = [] {
    timespec ts{};
    clock_gettime(CLOCK_REALTIME, &ts);
    return int64_t(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
  };
  const int64_t before = realtime_ns();
  const int64_t t = clock.now().count();
  const int64_t after = realtime_ns();
  // Integer nanoseconds until the difference is taken; the offset as a
  // double (≈ 1.8e9 s) then keeps 0.24 µs, far below any latency measured.
  const int64_t offset_ns = before + (after - before) / 2 - t;
  return static_cast<double>(offset_ns) * 1e-9;
}

std::string hello_json(const StreamInfo& info, std::optional<double> realtime_offset_s) {
  json j = base("hello");
  j["source"] = info.source;
  j["description"] = info.description;
  j["method"] = info.method;
  j["filter"] = info.filter.empty() ? json(nullptr) : json(info.filter);
  j["calibrated"] = info.calibrated;
  j["frame_period_s"] = info.frame_period_s;
  json sensors = json::array();
  for (auto s : devices::kAllSensors)
    if (info.sensors[devices::sensor_index(s)]) sensors.push_back(devices::sensor_name(s));
  j["sensors"] = sensors;
  j["replay"] = info.replay_duration_s ? json{{"duration_s", *info.replay_duration_s}} : json(nullptr);
  j["realtime_offset_s"] = opt(realtime_offset_s);
  j["units"] = {{"t", "s"}, {"accel", "m/s^2"}, {"mag", "uT"}, {"gyro", "rad/s"}, {"angles", "deg"}};
  return dump(j);
}

std::string health_json(const std::array<SensorHealth, devices::kSensorCount>& sensors,
                        const std::optional<LoopHealthSnapshot>& loop, const ServerCounts& server) {
  json j = base("health");
  json s = json::object();
  for (auto id : devices::kAllSensors) {
    const SensorHealth& h = sensors[devices::sensor_index(id)];
    if (h.samples == 0 && h.processing_errors == 0) continue;
    s[devices::sensor_name(id)] = {{"samples", h.samples},
                                   {"gaps", h.gaps},
                                   {"saturated", h.saturated},
                                   {"processing_errors", h.processing_errors},
                                   {"device", counters_json(h.device)}};
  }
  j["sensors"] = s;
  if (loop) {
    json bins = json::array();
    for (uint64_t b : loop->lateness_bins) bins.push_back(b);
    j["loop"] = {{"period_us", to_seconds(loop->period) * 1e6},
                 {"cycles", loop->cycles},
                 {"overruns", loop->overruns},
                 {"skipped_periods", loop->skipped_periods},
                 {"max_lateness_us", to_seconds(loop->max_lateness) * 1e6},
                 {"lateness_bin_us", to_seconds(loop->bin_width) * 1e6},
                 {"lateness_bins", bins}};
  } else {
    j["loop"] = nullptr;
  }
  j["server"] = {{"clients", server.clients}, {"frames_dropped", server.frames_dropped}};
  return dump(j);
}

std::string replay_json(const ReplayState& s) {
  json j = base("replay");
  j["playing"] = s.playing;
  j["speed"] = s.speed;
  j["position_s"] = s.position_s;
  j["duration_s"] = s.duration_s;
  j["at_end"] = s.at_end;
  return dump(j);
}

std::string error_json(std::string_view message) {
  json j = base("error");
  j["message"] = std::string(message);
  return dump(j);
}

std::string frame_json(uint64_t seq, const FrameBatch& b, processing::Method method, const std::string& filter) {
  json j = base("frame");
  j["seq"] = seq;
  j["accel"] = b.accel;
  j["gyro"] = b.gyro;
  j["mag"] = b.mag;
  if (b.estimate) {
    const processing::Estimate& e = *b.estimate;
    j["t_s"] = to_seconds(e.t);
    j["angles"] = {{"method", processing::to_string(method)},
                   {"tilt_x_deg", opt(e.tilt_x_deg)},
                   {"tilt_y_deg", opt(e.tilt_y_deg)},
                   {"heading_deg", opt(e.heading_deg)},
                   {"rotated_deg", opt(e.rotated_deg)},
                   {"gyro_angle_deg", opt(e.gyro_angle_deg)},
                   {"gyro_state", processing::to_string(e.gyro_state)}};
    if (e.fused) {
      const Quat& q = e.fused->earth_from_sensor;
      j["fused"] = {{"filter", filter},
                    {"q", json::array({q.w(), q.x(), q.y(), q.z()})},
                    {"gyro_bias_rad_s", vec(e.fused->gyro_bias_rad_s)},
                    {"flags", e.fused->flags}};
    } else {
      j["fused"] = nullptr;
    }
  } else {
    j["t_s"] = nullptr;
    j["angles"] = nullptr;
    j["fused"] = nullptr;
  }
  return dump(j);
}

Result<ClientMessage> parse_client_message(std::string_view text) {
  const json j = json::parse(text.begin(), text.end(), nullptr, false);
  if (j.is_discarded()) return bad("not JSON");
  if (!j.is_object()) return bad("not a JSON object");
  const auto version = j.find("version");
  if (version == j.end() || !version->is_number_integer() || version->get<int64_t>() != kVersion)
    return bad("\"version\" must be " + std::to_string(kVersion));
  const auto type = j.find("type");
  if (type == j.end() || !type->is_string()) return bad("\"type\" must be \"ping\" or \"control\"");
  auto number = [&](const char* key, double lo, double hi) -> Result<double> {
    const auto v = j.find(key);
    if (v == j.end() || !v->is_number()) return bad(std::string("\"") + key + "\" must be a number");
    const double d = v->get<double>();
    if (!std::isfinite(d) || d < lo || d > hi)
      return bad(std::string("\"") + key + "\" must be within [" + json(lo).dump() + ", " + json(hi).dump() + "]");
    return d;
  };
  ClientMessage m;
  if (*type == "ping") {
    m.kind = ClientMessage::Kind::Ping;
    IMULAB_TRY_ASSIGN(m.value, number("id", -9.007199254740992e15, 9.007199254740992e15));
    return m;
  }
  if (*type != "control") return bad("\"type\" must be \"ping\" or \"control\"");
  const auto action = j.find("action");
  if (action == j.end() || !action->is_string())
    return bad("\"action\" must be one of \"play\", \"pause\", \"seek\", \"speed\"");
  if (*action == "play") {
    m.kind = ClientMessage::Kind::Play;
  } else if (*action == "pause") {
    m.kind = ClientMessage::Kind::Pause;
  } else if (*action == "seek") {
    m.kind = ClientMessage::Kind::Seek;
    IMULAB_TRY_ASSIGN(m.value, number("position_s", 0.0, 1e9));
  } else if (*action == "speed") {
    m.kind = ClientMessage::Kind::Speed;
    IMULAB_TRY_ASSIGN(m.value, number("speed", kMinSpeed, kMaxSpeed));
  } else {
    return bad("\"action\" must be one of \"play\", \"pause\", \"seek\", \"speed\"");
  }
  return m;
}

std::string pong_json(double id, double server_time_s) {
  json j = base("pong");
  j["id"] = id;
  j["server_time_s"] = server_time_s;
  return dump(j);
}

}  // namespace imulab::serve
