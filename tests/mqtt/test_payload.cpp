// PAYLOAD.md's sample encodings: both forms decode to the very sample that
// was encoded (record::identical: bit-exact values, NaN axes, temperature,
// every counter), and the URL parser accepts and refuses what it says.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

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

}  // namespace
}  // namespace imulab::mqtt
