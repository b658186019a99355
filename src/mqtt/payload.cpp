#include "mqtt/payload.hpp"

#include <charconv>
#include <cmath>
#include <nlohmann/json.hpp>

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
  const auto& c = v.counters;
  j["counters"] = {{"samples", c.samples},
                   {"bus_errors", c.bus_errors},
                   {"not_ready", c.not_ready},
                   {"saturated", c.saturated},
                   {"overflows", c.overflows},
                   {"config_checks", c.config_checks},
                   {"config_mismatches", c.config_mismatches},
                   {"reconfigurations", c.reconfigurations}};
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
    m.seq = j.at("seq").get<uint64_t>();
    m.sample.sequence = j.value("acq_seq", m.seq);
    auto& v = m.sample.sample;
    v.t = Nanos(j.at("t_ns").get<int64_t>());
    for (int i = 0; i < 3; ++i) {
      v.raw[i] = j.at("raw").at(i).get<int16_t>();
      const auto& x = j.at("value").at(i);
      v.value[i] = x.is_null() ? std::nan("") : x.get<double>();
    }
    v.flags = j.at("flags").get<uint32_t>();
    if (j.contains("temperature_c")) m.sample.temperature_c = j["temperature_c"].get<double>();
    const auto& c = j.at("counters");
    v.counters.samples = c.at("samples").get<uint64_t>();
    v.counters.bus_errors = c.at("bus_errors").get<uint64_t>();
    v.counters.not_ready = c.at("not_ready").get<uint64_t>();
    v.counters.saturated = c.at("saturated").get<uint64_t>();
    v.counters.overflows = c.at("overflows").get<uint64_t>();
    v.counters.config_checks = c.at("config_checks").get<uint64_t>();
    v.counters.config_mismatches = c.at("config_mismatches").get<uint64_t>();
    v.counters.reconfigurations = c.at("reconfigurations").get<uint64_t>();
  } catch (const nlohmann::json::exception& e) {
    return make_error(ErrorKind::Parse, std::string("JSON sample: ") + e.what());
  }
  return m;
}

}  // namespace imulab::mqtt
