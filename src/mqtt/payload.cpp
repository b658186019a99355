#include "mqtt/payload.hpp"

#include <bit>
#include <charconv>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <nlohmann/json.hpp>

#include "fusion/filter.hpp"
#include "record/codec.hpp"

namespace imulab::mqtt {
namespace {

Error parse_error(const std::string& url, std::string what) {
  Error e = make_error(ErrorKind::Parse, std::move(what));
  e.device = url;
  return e;
}

constexpr uint8_t kMagic[4] = {'I', 'M', 'Q', 0x01};  // version 1 of PAYLOAD.md's binary sample

const char* value_unit(devices::SensorId s) {
  switch (s) {
    case devices::SensorId::Accel: return "m/s^2";
    case devices::SensorId::Mag: return "uT";
    case devices::SensorId::Gyro: return "rad/s";
  }
  return "?";
}

Result<devices::SensorId> sensor_from_name(const std::string& name) {
  for (auto s : devices::kAllSensors)
    if (name == devices::sensor_name(s)) return s;
  return make_error(ErrorKind::Parse, "unknown sensor \"" + name + "\"");
}

constexpr uint8_t kOrientationMagic[4] = {'I', 'M', 'O', 0x01};
constexpr uint8_t kHealthMagic[4] = {'I', 'M', 'H', 0x01};
constexpr uint64_t kUnknown = std::numeric_limits<uint64_t>::max();  // binary: an absent count

void put_u64(std::vector<uint8_t>& out, uint64_t v) {
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
void put_f64(std::vector<uint8_t>& out, double v) { put_u64(out, std::bit_cast<uint64_t>(v)); }

// Little-endian fields read in order; `ok` false once a read ran past the end.
struct Reader {
  std::span<const uint8_t> in;
  size_t at = 0;
  bool ok = true;
  uint64_t u(int bytes) {
    if (at + static_cast<size_t>(bytes) > in.size()) {
      ok = false;
      return 0;
    }
    uint64_t v = 0;
    for (int i = 0; i < bytes; ++i) v |= static_cast<uint64_t>(in[at + static_cast<size_t>(i)]) << (8 * i);
    at += static_cast<size_t>(bytes);
    return v;
  }
  double f64() { return std::bit_cast<double>(u(8)); }
};

// A JSON integer of PAYLOAD.md as T. nlohmann's get<T>() converts with a
// plain cast, which for a float beyond T's range (or a negative number into
// an unsigned T) is undefined behaviour (found by fuzz_mqtt_payload), so the
// number must be an integer and fit.
template <typename T>
T integer(const nlohmann::json& v) {
  if (v.is_number_unsigned()) {
    const auto u = v.get<uint64_t>();
    if (u <= static_cast<uint64_t>(std::numeric_limits<T>::max())) return static_cast<T>(u);
  } else if (v.is_number_integer()) {
    const auto i = v.get<int64_t>();
    if (std::cmp_greater_equal(i, std::numeric_limits<T>::min()) && std::cmp_less_equal(i, std::numeric_limits<T>::max()))
      return static_cast<T>(i);
  }
  throw nlohmann::json::other_error::create(
      501, v.dump() + " is not an integer within " + std::to_string(std::numeric_limits<T>::min()) + ".." +
               std::to_string(std::numeric_limits<T>::max()),
      nullptr);
}

nlohmann::json counters_json(const devices::DeviceCounters& c) {
  return {{"samples", c.samples},       {"bus_errors", c.bus_errors},
          {"not_ready", c.not_ready},   {"saturated", c.saturated},
          {"overflows", c.overflows},   {"config_checks", c.config_checks},
          {"config_mismatches", c.config_mismatches}, {"reconfigurations", c.reconfigurations}};
}
devices::DeviceCounters counters_from_json(const nlohmann::json& c) {
  devices::DeviceCounters d;
  d.samples = integer<uint64_t>(c.at("samples"));
  d.bus_errors = integer<uint64_t>(c.at("bus_errors"));
  d.not_ready = integer<uint64_t>(c.at("not_ready"));
  d.saturated = integer<uint64_t>(c.at("saturated"));
  d.overflows = integer<uint64_t>(c.at("overflows"));
  d.config_checks = integer<uint64_t>(c.at("config_checks"));
  d.config_mismatches = integer<uint64_t>(c.at("config_mismatches"));
  d.reconfigurations = integer<uint64_t>(c.at("reconfigurations"));
  return d;
}
// The counters in a fixed order (binary health).
std::array<uint64_t*, 8> counter_fields(devices::DeviceCounters& c) {
  return {&c.samples, &c.bus_errors, &c.not_ready, &c.saturated, &c.overflows, &c.config_checks,
          &c.config_mismatches, &c.reconfigurations};
}
std::array<uint64_t*, 6> publisher_fields(PublisherHealth& p) {
  return {&p.queued, &p.published, &p.acknowledged, &p.dropped, &p.refused, &p.reconnects};
}

bool has_magic(std::span<const uint8_t> payload, const uint8_t (&magic)[4]) {
  return payload.size() >= 4 && std::equal(magic, magic + 4, payload.begin());
}

}  // namespace

Result<Url> parse_url(const std::string& text) {
  const std::string scheme = "mqtt://";
  if (text.rfind(scheme, 0) != 0) return parse_error(text, "not an mqtt:// URL (mqtt://HOST[:PORT]/TOPIC)");
  std::string rest = text.substr(scheme.size());
  std::string query;
  if (auto q = rest.find('?'); q != std::string::npos) {
    query = rest.substr(q + 1);
    rest = rest.substr(0, q);
  }
  const auto slash = rest.find('/');
  if (slash == std::string::npos) return parse_error(text, "no topic (mqtt://HOST[:PORT]/TOPIC)");
  std::string authority = rest.substr(0, slash);
  Url u;
  u.topic = rest.substr(slash + 1);
  while (!u.topic.empty() && u.topic.back() == '/') u.topic.pop_back();
  if (u.topic.empty()) return parse_error(text, "empty topic");
  if (u.topic.find_first_of("+#") != std::string::npos)
    return parse_error(text, "the topic may not hold the wildcards + or #");
  if (auto colon = authority.rfind(':'); colon != std::string::npos) {
    const std::string port = authority.substr(colon + 1);
    int p = 0;
    auto [ptr, ec] = std::from_chars(port.data(), port.data() + port.size(), p);
    if (ec != std::errc() || ptr != port.data() + port.size() || p < 1 || p > 65535)
      return parse_error(text, "bad port \"" + port + "\" (1..65535)");
    u.port = p;
    authority = authority.substr(0, colon);
  }
  if (authority.empty()) return parse_error(text, "empty host");
  u.host = authority;
  size_t start = 0;
  while (start < query.size()) {
    auto end = query.find('&', start);
    if (end == std::string::npos) end = query.size();
    const std::string kv = query.substr(start, end - start);
    start = end + 1;
    const auto eq = kv.find('=');
    const std::string key = kv.substr(0, eq);
    const std::string value = eq == std::string::npos ? "" : kv.substr(eq + 1);
    if (key == "format") {
      if (value == "json") u.format = Format::Json;
      else if (value == "binary") u.format = Format::Binary;
      else return parse_error(text, "format=" + value + ": json or binary");
    } else if (key == "qos") {
      if (value == "0" || value == "1" || value == "2") u.qos = value[0] - '0';
      else return parse_error(text, "qos=" + value + ": 0, 1 or 2");
    } else {
      return parse_error(text, "unknown query key \"" + key + "\" (format, qos)");
    }
  }
  return u;
}

std::string sample_topic(const std::string& prefix, devices::SensorId sensor) {
  return prefix + "/samples/" + devices::sensor_name(sensor);
}

std::vector<uint8_t> encode_binary(const SampleMessage& m) {
  std::vector<uint8_t> out(kMagic, kMagic + 4);
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<uint8_t>(m.seq >> (8 * i)));
  record::codec::SampleBatchEncoder enc;  // one record, counters in full (FORMAT.md sample batch)
  enc.add(m.sample);
  auto p = enc.payload();
  out.insert(out.end(), p.begin(), p.end());
  return out;
}

std::string encode_json(const SampleMessage& m) {
  const auto& v = m.sample.sample;
  nlohmann::json j;
  j["sensor"] = devices::sensor_name(m.sample.sensor);
  j["seq"] = m.seq;
  j["acq_seq"] = m.sample.sequence;
  j["t_ns"] = v.t.count();
  j["raw"] = {v.raw[0], v.raw[1], v.raw[2]};
  nlohmann::json value = nlohmann::json::array();
  for (int i = 0; i < 3; ++i) value.push_back(std::isnan(v.value[i]) ? nlohmann::json(nullptr) : nlohmann::json(v.value[i]));
  j["value"] = value;
  j["unit"] = value_unit(m.sample.sensor);
  j["flags"] = v.flags;
  if (m.sample.temperature_c) j["temperature_c"] = *m.sample.temperature_c;
  j["counters"] = counters_json(v.counters);
  return j.dump();
}

Result<SampleMessage> decode_sample(std::span<const uint8_t> payload) {
  SampleMessage m;
  if (!payload.empty() && payload[0] == 'I') {
    if (payload.size() < 12 || !std::equal(kMagic, kMagic + 4, payload.begin()))
      return make_error(ErrorKind::Parse, "binary sample: bad magic or version (want \"IMQ\" 0x01)");
    for (int i = 0; i < 8; ++i) m.seq |= static_cast<uint64_t>(payload[4 + i]) << (8 * i);
    std::vector<record::SampleRecord> out;
    IMULAB_TRY(record::codec::decode_samples(payload.subspan(12), out));
    if (out.size() != 1)
      return make_error(ErrorKind::Parse, "binary sample: " + std::to_string(out.size()) + " records (want 1)");
    m.sample = out[0];
    // The recording's record does not carry the acquisition sequence; the
    // publisher's seq stands in (PAYLOAD.md).
    m.sample.sequence = m.seq;
    return m;
  }
  try {
    const auto j = nlohmann::json::parse(payload.begin(), payload.end());
    IMULAB_TRY_ASSIGN(m.sample.sensor, sensor_from_name(j.at("sensor").get<std::string>()));
    m.seq = integer<uint64_t>(j.at("seq"));
    m.sample.sequence = j.value("acq_seq", m.seq);
    auto& v = m.sample.sample;
    v.t = Nanos(integer<int64_t>(j.at("t_ns")));
    for (int i = 0; i < 3; ++i) {
      v.raw[i] = integer<int16_t>(j.at("raw").at(i));
      const auto& x = j.at("value").at(i);
      v.value[i] = x.is_null() ? std::nan("") : x.get<double>();
    }
    v.flags = integer<uint32_t>(j.at("flags"));
    if (j.contains("temperature_c")) m.sample.temperature_c = j["temperature_c"].get<double>();
    v.counters = counters_from_json(j.at("counters"));
  } catch (const nlohmann::json::exception& e) {
    return make_error(ErrorKind::Parse, std::string("JSON sample: ") + e.what());
  }
  return m;
}

std::vector<uint8_t> encode_binary(const OrientationMessage& m) {
  std::vector<uint8_t> out(kOrientationMagic, kOrientationMagic + 4);
  put_u64(out, m.seq);
  put_u64(out, static_cast<uint64_t>(m.t_ns));
  for (double q : m.q_wxyz) put_f64(out, q);
  for (double b : m.gyro_bias_rad_s) put_f64(out, b);
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<uint8_t>(m.flags >> (8 * i)));
  return out;  // 80 bytes
}

std::string encode_json(const OrientationMessage& m) {
  nlohmann::json j;
  j["seq"] = m.seq;
  j["t_ns"] = m.t_ns;
  if (!m.filter.empty()) j["filter"] = m.filter;  // absent when decoded from binary
  j["frame"] = "ENU";  // board -> ENU (x east, y north, z up), REP-103
  j["q_wxyz"] = m.q_wxyz;
  j["gyro_bias_rad_s"] = m.gyro_bias_rad_s;
  j["flags"] = m.flags;
  j["flag_names"] = fusion::flag_names(m.flags);
  if (m.roll_pitch_heading_deg) {
    j["roll_deg"] = (*m.roll_pitch_heading_deg)[0];
    j["pitch_deg"] = (*m.roll_pitch_heading_deg)[1];
    j["heading_deg"] = (*m.roll_pitch_heading_deg)[2];
  }
  return j.dump();
}

Result<OrientationMessage> decode_orientation(std::span<const uint8_t> payload) {
  OrientationMessage m;
  if (!payload.empty() && payload[0] == 'I') {
    if (!has_magic(payload, kOrientationMagic))
      return make_error(ErrorKind::Parse, "binary orientation: bad magic or version (want \"IMO\" 0x01)");
    Reader r{payload, 4};
    m.seq = r.u(8);
    m.t_ns = static_cast<int64_t>(r.u(8));
    for (double& q : m.q_wxyz) q = r.f64();
    for (double& b : m.gyro_bias_rad_s) b = r.f64();
    m.flags = static_cast<uint32_t>(r.u(4));
    if (!r.ok || r.at != payload.size())
      return make_error(ErrorKind::Parse, "binary orientation: " + std::to_string(payload.size()) + " bytes (want 80)");
    // The filter's estimate is never NaN or infinite, and the JSON form
    // could not carry it (PAYLOAD.md): refused here as there (found by
    // fuzz_mqtt_payload).
    for (size_t i = 0; i < m.q_wxyz.size(); ++i)
      if (!std::isfinite(m.q_wxyz[i]))
        return make_error(ErrorKind::Parse, "binary orientation: q_wxyz[" + std::to_string(i) + "] is not finite");
    for (size_t i = 0; i < m.gyro_bias_rad_s.size(); ++i)
      if (!std::isfinite(m.gyro_bias_rad_s[i]))
        return make_error(ErrorKind::Parse,
                          "binary orientation: gyro_bias_rad_s[" + std::to_string(i) + "] is not finite");
    return m;
  }
  try {
    const auto j = nlohmann::json::parse(payload.begin(), payload.end());
    m.seq = integer<uint64_t>(j.at("seq"));
    m.t_ns = integer<int64_t>(j.at("t_ns"));
    m.filter = j.value("filter", "");
    if (j.value("frame", "") != "ENU") return make_error(ErrorKind::Parse, "JSON orientation: frame is not \"ENU\"");
    m.q_wxyz = j.at("q_wxyz").get<std::array<double, 4>>();
    m.gyro_bias_rad_s = j.at("gyro_bias_rad_s").get<std::array<double, 3>>();
    m.flags = integer<uint32_t>(j.at("flags"));
    if (j.contains("roll_deg"))
      m.roll_pitch_heading_deg = std::array<double, 3>{j.at("roll_deg").get<double>(), j.at("pitch_deg").get<double>(),
                                                       j.at("heading_deg").get<double>()};
  } catch (const nlohmann::json::exception& e) {
    return make_error(ErrorKind::Parse, std::string("JSON orientation: ") + e.what());
  }
  return m;
}

std::vector<uint8_t> encode_binary(const HealthMessage& m) {
  std::vector<uint8_t> out(kHealthMagic, kHealthMagic + 4);
  put_u64(out, m.seq);
  put_u64(out, static_cast<uint64_t>(m.t_ns));
  out.push_back(m.final ? 1 : 0);
  put_u64(out, m.cycles);
  put_u64(out, m.overruns);
  put_u64(out, m.skipped_periods);
  for (const auto& s : m.sensors) {
    out.push_back(s ? 1 : 0);
    if (!s) continue;
    put_u64(out, s->samples);
    put_u64(out, s->dropped);
    put_u64(out, s->errors.value_or(kUnknown));
    put_u64(out, s->acq_seq);
    devices::DeviceCounters c = s->counters;
    for (uint64_t* f : counter_fields(c)) put_u64(out, *f);
  }
  PublisherHealth p = m.publisher;
  for (uint64_t* f : publisher_fields(p)) put_u64(out, *f);
  return out;
}

std::string encode_json(const HealthMessage& m) {
  nlohmann::json j;
  j["seq"] = m.seq;
  j["t_ns"] = m.t_ns;
  j["final"] = m.final;
  j["loop"] = {{"cycles", m.cycles}, {"overruns", m.overruns}, {"skipped_periods", m.skipped_periods}};
  j["sensors"] = nlohmann::json::object();
  for (auto sensor : devices::kAllSensors) {
    const auto& s = m.sensors[devices::sensor_index(sensor)];
    if (!s) continue;
    j["sensors"][devices::sensor_name(sensor)] = {
        {"samples", s->samples},
        {"dropped", s->dropped},
        {"errors", s->errors ? nlohmann::json(*s->errors) : nlohmann::json(nullptr)},
        {"acq_seq", s->acq_seq},
        {"counters", counters_json(s->counters)}};
  }
  const auto& p = m.publisher;
  j["publisher"] = {{"queued", p.queued},   {"published", p.published}, {"acknowledged", p.acknowledged},
                    {"dropped", p.dropped}, {"refused", p.refused},     {"reconnects", p.reconnects}};
  return j.dump();
}

Result<HealthMessage> decode_health(std::span<const uint8_t> payload) {
  HealthMessage m;
  if (!payload.empty() && payload[0] == 'I') {
    if (!has_magic(payload, kHealthMagic))
      return make_error(ErrorKind::Parse, "binary health: bad magic or version (want \"IMH\" 0x01)");
    Reader r{payload, 4};
    m.seq = r.u(8);
    m.t_ns = static_cast<int64_t>(r.u(8));
    m.final = r.u(1) != 0;
    m.cycles = r.u(8);
    m.overruns = r.u(8);
    m.skipped_periods = r.u(8);
    for (auto& s : m.sensors) {
      if (r.u(1) == 0) continue;
      SensorHealth h;
      h.samples = r.u(8);
      h.dropped = r.u(8);
      if (const uint64_t e = r.u(8); e != kUnknown) h.errors = e;
      h.acq_seq = r.u(8);
      for (uint64_t* f : counter_fields(h.counters)) *f = r.u(8);
      s = h;
    }
    for (uint64_t* f : publisher_fields(m.publisher)) *f = r.u(8);
    if (!r.ok || r.at != payload.size())
      return make_error(ErrorKind::Parse, "binary health: " + std::to_string(payload.size()) + " bytes, not a whole message");
    return m;
  }
  try {
    const auto j = nlohmann::json::parse(payload.begin(), payload.end());
    m.seq = integer<uint64_t>(j.at("seq"));
    m.t_ns = integer<int64_t>(j.at("t_ns"));
    m.final = j.at("final").get<bool>();
    m.cycles = integer<uint64_t>(j.at("loop").at("cycles"));
    m.overruns = integer<uint64_t>(j.at("loop").at("overruns"));
    m.skipped_periods = integer<uint64_t>(j.at("loop").at("skipped_periods"));
    for (const auto& [name, v] : j.at("sensors").items()) {
      IMULAB_TRY_ASSIGN(const auto sensor, sensor_from_name(name));
      SensorHealth h;
      h.samples = integer<uint64_t>(v.at("samples"));
      h.dropped = integer<uint64_t>(v.at("dropped"));
      if (!v.at("errors").is_null()) h.errors = integer<uint64_t>(v.at("errors"));
      h.acq_seq = integer<uint64_t>(v.at("acq_seq"));
      h.counters = counters_from_json(v.at("counters"));
      m.sensors[devices::sensor_index(sensor)] = h;
    }
    const auto& p = j.at("publisher");
    m.publisher.queued = integer<uint64_t>(p.at("queued"));
    m.publisher.published = integer<uint64_t>(p.at("published"));
    m.publisher.acknowledged = integer<uint64_t>(p.at("acknowledged"));
    m.publisher.dropped = integer<uint64_t>(p.at("dropped"));
    m.publisher.refused = integer<uint64_t>(p.at("refused"));
    m.publisher.reconnects = integer<uint64_t>(p.at("reconnects"));
  } catch (const nlohmann::json::exception& e) {
    return make_error(ErrorKind::Parse, std::string("JSON health: ") + e.what());
  }
  return m;
}

}  // namespace imulab::mqtt
