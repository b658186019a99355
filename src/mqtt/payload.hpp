// The MQTT payloads of PAYLOAD.md: a sample as JSON or as a compact binary
// message, and the mqtt://HOST[:PORT]/TOPIC[?format=json|binary&qos=0|1|2]
// URL that names the broker and the topic prefix.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/result.hpp"
#include "record/recording.hpp"

namespace imulab::mqtt {

enum class Format { Json, Binary };

struct Url {
  std::string host;
  int port = 1883;       // IANA's MQTT port
  std::string topic;     // prefix, without a trailing '/'
  Format format = Format::Json;
  int qos = 1;           // samples; status, header and health are always QoS 1
};
// Errors (Parse) name what is wrong: scheme, empty host, bad port, empty
// topic, a wildcard in the topic, an unknown query key or value.
Result<Url> parse_url(const std::string& text);

// One published sample: the sample as a recording stores it, plus the
// publisher's per-sensor message number (0, 1, 2, ... of the samples handed
// to the publisher; a gap at the subscriber is a message lost after that).
struct SampleMessage {
  record::SampleRecord sample;
  uint64_t seq = 0;
};

// "accelerometer" | "magnetometer" | "gyroscope" -> TOPIC/samples/<name>.
std::string sample_topic(const std::string& prefix, devices::SensorId sensor);

// Binary: "IMQ" 0x01, u64 seq (little-endian), then a recording sample batch
// payload holding this one record (src/record/FORMAT.md).
std::vector<uint8_t> encode_binary(const SampleMessage& m);
// JSON object, numbers round-trip exact, a NaN (overflowed) axis as null.
std::string encode_json(const SampleMessage& m);
// Either form (told apart by the first byte: '{' or 'I').
Result<SampleMessage> decode_sample(std::span<const uint8_t> payload);

}  // namespace imulab::mqtt
