// PAYLOAD.md's sample encodings: both forms decode to the very sample that
// was encoded (record::identical: bit-exact values, NaN axes, temperature,
// every counter), and the URL parser accepts and refuses what it says.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <tuple>
#include <nlohmann/json.hpp>

#include "fusion/filter.hpp"
#include "mqtt/payload.hpp"

namespace imulab::mqtt {
namespace {

record::SampleRecord gyro_sample() {
  record::SampleRecord s;
  s.sensor = devices::SensorId::Gyro;
  s.sample.t = Nanos(1234567890123);
  s.sample.raw = {-32768, 12, 32767};
  s.sample.value = Vec3(0.1 + 0.2, -1.0 / 3.0, 5e-300);  // not short in decimal: round trip must be exact
  s.sample.flags = devices::kSaturatedX | devices::kSaturatedZ;
  s.sample.counters.samples = 99;
  s.sample.counters.bus_errors = 3;
  s.sample.counters.not_ready = 1ull << 40;
  s.sample.counters.reconfigurations = 7;
  s.temperature_c = 31.4159;
  return s;
}

record::SampleRecord overflowed_mag() {
  record::SampleRecord s;
  s.sensor = devices::SensorId::Mag;
  s.sample.t = Nanos(42);
  s.sample.raw = {-4096, 100, -200};
  s.sample.value = Vec3(std::nan(""), 9.5, -18.25);
  s.sample.flags = devices::kOverflow | devices::kSaturatedX;
  return s;
}

TEST(MqttPayload, BinaryRoundTripIsExact) {
  for (const auto& s : {gyro_sample(), overflowed_mag()}) {
    const SampleMessage m{s, 123456789012ull};
    auto d = decode_sample(encode_binary(m));
    ASSERT_TRUE(d) << d.error().to_string();
    EXPECT_EQ(d->seq, m.seq);
    EXPECT_TRUE(record::identical(d->sample, s));
    EXPECT_EQ(d->sample.temperature_c.has_value(), s.temperature_c.has_value());
  }
}

TEST(MqttPayload, JsonRoundTripIsExact) {
  for (const auto& s : {gyro_sample(), overflowed_mag()}) {
    const SampleMessage m{s, 77};
    const std::string text = encode_json(m);
    auto d = decode_sample(std::span(reinterpret_cast<const uint8_t*>(text.data()), text.size()));
    ASSERT_TRUE(d) << d.error().to_string();
    EXPECT_EQ(d->seq, 77u);
    EXPECT_TRUE(record::identical(d->sample, s)) << text;
  }
}

TEST(MqttPayload, JsonFieldsAreTheDocumentedOnes) {
  const auto j = nlohmann::json::parse(encode_json({overflowed_mag(), 5}));
  EXPECT_EQ(j["sensor"], "magnetometer");
  EXPECT_EQ(j["unit"], "uT");
  EXPECT_TRUE(j["value"][0].is_null());  // the overflowed axis
  EXPECT_EQ(j["value"][2].get<double>(), -18.25);
  EXPECT_EQ(j["raw"][0].get<int>(), -4096);
  EXPECT_EQ(j["t_ns"].get<int64_t>(), 42);
  EXPECT_FALSE(j.contains("temperature_c"));
}

TEST(MqttPayload, BinaryIsCompact) {
  // 4 magic + 8 seq + 4 count + 46 fixed + counter fields: well under the JSON.
  const SampleMessage m{gyro_sample(), 1};
  EXPECT_LT(encode_binary(m).size(), encode_json(m).size() / 2);
}

TEST(MqttPayload, DamagedPayloadsAreErrors) {
  auto b = encode_binary({gyro_sample(), 1});
  b[3] = 2;  // another version
  EXPECT_FALSE(decode_sample(b));
  b = encode_binary({gyro_sample(), 1});
  b.resize(b.size() - 5);
  EXPECT_FALSE(decode_sample(b));
  const std::string bad = R"({"sensor":"barometer","seq":1})";
  EXPECT_FALSE(decode_sample(std::span(reinterpret_cast<const uint8_t*>(bad.data()), bad.size())));
}

TEST(MqttUrl, ParsesHostPortTopicAndQuery) {
  auto u = parse_url("mqtt://broker.local:1884/lab/stick7/?format=binary&qos=0");
  ASSERT_TRUE(u) << u.error().to_string();
  EXPECT_EQ(u->host, "broker.local");
  EXPECT_EQ(u->port, 1884);
  EXPECT_EQ(u->topic, "lab/stick7");
  EXPECT_EQ(u->format, Format::Binary);
  EXPECT_EQ(u->qos, 0);
  auto d = parse_url("mqtt://localhost/imu");
  ASSERT_TRUE(d);
  EXPECT_EQ(d->port, 1883);
  EXPECT_EQ(d->format, Format::Json);
  EXPECT_EQ(d->qos, 1);
  EXPECT_EQ(sample_topic(d->topic, devices::SensorId::Accel), "imu/samples/accelerometer");
}

TEST(MqttUrl, RefusesWhatItCannotUse) {
  for (const char* bad : {"http://h/t", "mqtt://h", "mqtt:///t", "mqtt://h:0/t", "mqtt://h:99999/t", "mqtt://h:x/t",
                          "mqtt://h/", "mqtt://h/a/#", "mqtt://h/t?format=xml", "mqtt://h/t?qos=3", "mqtt://h/t?retain=1"})
    EXPECT_FALSE(parse_url(bad)) << bad;
}

// An orientation whose numbers are not short in decimal, and flags set.
OrientationMessage orientation() {
  OrientationMessage m;
  m.seq = 4242;
  m.t_ns = 7'008'000'000;
  const double h = std::sqrt(0.5);  // 90 deg about z: q = (cos 45, 0, 0, sin 45)
  m.q_wxyz = {h, 1e-17, -1.0 / 3.0 * 1e-9, h};
  m.gyro_bias_rad_s = {0.1 + 0.2, -5e-300, 1.0 / 7.0};
  m.flags = fusion::kAtRest | fusion::kMagUnavailable;
  m.filter = "vqf";
  m.roll_pitch_heading_deg = std::array<double, 3>{0.5, -1.25, 90.0};
  return m;
}

HealthMessage health() {
  HealthMessage m;
  m.seq = 7;
  m.t_ns = 9'000'000'001;
  m.final = true;
  m.cycles = 3600;
  m.overruns = 2;
  m.skipped_periods = 5;
  SensorHealth g;
  g.samples = 1125;
  g.dropped = 3;
  g.errors = 1;
  g.acq_seq = 1127;
  g.counters.samples = 1128;
  g.counters.bus_errors = 1;
  g.counters.saturated = 400;
  g.counters.reconfigurations = 1ull << 50;
  m.sensors[devices::sensor_index(devices::SensorId::Gyro)] = g;
  SensorHealth a;  // a live one: errors unknown
  a.samples = 900;
  a.counters.not_ready = 17;
  m.sensors[devices::sensor_index(devices::SensorId::Accel)] = a;
  m.publisher = {1, 2030, 2029, 4, 5, 6};
  return m;
}

void expect_same(const HealthMessage& a, const HealthMessage& b) {
  // Both forms carry every field: compare their JSON text (exact numbers).
  EXPECT_EQ(encode_json(a), encode_json(b));
  EXPECT_EQ(a.final, b.final);
  EXPECT_FALSE(b.sensors[devices::sensor_index(devices::SensorId::Mag)].has_value());
  ASSERT_TRUE(b.sensors[devices::sensor_index(devices::SensorId::Accel)].has_value());
  EXPECT_FALSE(b.sensors[devices::sensor_index(devices::SensorId::Accel)]->errors.has_value());
  EXPECT_EQ(b.sensors[devices::sensor_index(devices::SensorId::Gyro)]->counters.reconfigurations, 1ull << 50);
}

TEST(MqttPayload, OrientationRoundTripsExactlyInBothForms) {
  const OrientationMessage m = orientation();
  const auto bin = encode_binary(m);
  EXPECT_EQ(bin.size(), 80u);
  for (const auto& payload : {bin, [&] {
         const std::string j = encode_json(m);
         return std::vector<uint8_t>(j.begin(), j.end());
       }()}) {
    auto d = decode_orientation(payload);
    ASSERT_TRUE(d) << d.error().to_string();
    EXPECT_EQ(d->seq, m.seq);
    EXPECT_EQ(d->t_ns, m.t_ns);
    EXPECT_EQ(d->q_wxyz, m.q_wxyz);  // bit for bit
    EXPECT_EQ(d->gyro_bias_rad_s, m.gyro_bias_rad_s);
    EXPECT_EQ(d->flags, m.flags);
  }
  // JSON only: the filter, the frame and the angles.
  const auto j = nlohmann::json::parse(encode_json(m));
  EXPECT_EQ(j.at("frame"), "ENU");
  EXPECT_EQ(j.at("filter"), "vqf");
  EXPECT_EQ(j.at("flag_names"), nlohmann::json::array({"at rest", "mag unavailable"}));
  EXPECT_EQ(j.at("heading_deg").get<double>(), 90.0);
}

TEST(MqttPayload, HealthRoundTripsExactlyInBothForms) {
  const HealthMessage m = health();
  auto b = decode_health(encode_binary(m));
  ASSERT_TRUE(b) << b.error().to_string();
  expect_same(m, *b);
  const std::string text = encode_json(m);
  auto j = decode_health(std::vector<uint8_t>(text.begin(), text.end()));
  ASSERT_TRUE(j) << j.error().to_string();
  expect_same(m, *j);
  const auto parsed = nlohmann::json::parse(text);
  EXPECT_EQ(parsed["loop"]["overruns"], 2);
  EXPECT_EQ(parsed["sensors"]["gyroscope"]["counters"]["saturated"], 400);
  EXPECT_TRUE(parsed["sensors"]["accelerometer"]["errors"].is_null());
}

TEST(MqttPayload, CutOrForeignOrientationAndHealthAreErrors) {
  auto bin = encode_binary(orientation());
  bin.pop_back();
  auto o = decode_orientation(bin);
  ASSERT_FALSE(o);
  EXPECT_NE(o.error().to_string().find("80"), std::string::npos) << o.error().to_string();
  auto h = encode_binary(health());
  h.resize(h.size() - 8);
  EXPECT_FALSE(decode_health(h));
  EXPECT_FALSE(decode_health(encode_binary(orientation())));  // the other magic
  const std::string wrong_frame = R"({"seq":0,"t_ns":0,"frame":"NED","q_wxyz":[1,0,0,0],"gyro_bias_rad_s":[0,0,0],"flags":0})";
  auto f = decode_orientation(std::vector<uint8_t>(wrong_frame.begin(), wrong_frame.end()));
  ASSERT_FALSE(f);
  EXPECT_NE(f.error().to_string().find("ENU"), std::string::npos);
}

// fuzz.mqtt_payload, crash-0ef39afe: a binary orientation holding a NaN
// (which no filter publishes and JSON could not carry) was accepted.
TEST(MqttPayload, ABinaryOrientationWithANonFiniteNumberIsRefusedNamingIt) {
  OrientationMessage m = orientation();
  m.q_wxyz[2] = std::numeric_limits<double>::quiet_NaN();
  auto q = decode_orientation(encode_binary(m));
  ASSERT_FALSE(q);
  EXPECT_NE(q.error().to_string().find("q_wxyz[2] is not finite"), std::string::npos) << q.error().to_string();
  m = orientation();
  m.gyro_bias_rad_s[0] = -std::numeric_limits<double>::infinity();
  auto b = decode_orientation(encode_binary(m));
  ASSERT_FALSE(b);
  EXPECT_NE(b.error().to_string().find("gyro_bias_rad_s[0] is not finite"), std::string::npos) << b.error().to_string();
}

// fuzz.mqtt_payload, crash-82ce3e16: a raw count of 1.2e112 went through
// nlohmann's get<int16_t>(), a cast with undefined behaviour; every
// integer of PAYLOAD.md must now be an integer within its type.
TEST(MqttPayload, AJsonIntegerOutOfItsTypeOrNotAnIntegerIsRefused) {
  const std::string good = encode_json(SampleMessage{gyro_sample(), 77});
  ASSERT_TRUE(decode_sample(std::vector<uint8_t>(good.begin(), good.end())));
  for (const auto& [field, value, what] :
       {std::tuple{"raw", "[1.2e112, 0, 0]", "1.2e+112 is not an integer within -32768..32767"},
        std::tuple{"raw", "[40000, 0, 0]", "40000 is not an integer within -32768..32767"},
        std::tuple{"raw", "[2.5, 0, 0]", "2.5 is not an integer"},
        std::tuple{"seq", "-1", "-1 is not an integer within 0..18446744073709551615"},
        std::tuple{"flags", "4294967296", "4294967296 is not an integer within 0..4294967295"}}) {
    auto j = nlohmann::json::parse(good);
    j[field] = nlohmann::json::parse(value);
    const std::string text = j.dump();
    auto r = decode_sample(std::vector<uint8_t>(text.begin(), text.end()));
    ASSERT_FALSE(r) << field << " = " << value;
    EXPECT_NE(r.error().to_string().find(what), std::string::npos) << r.error().to_string();
  }
}

}  // namespace
}  // namespace imulab::mqtt
