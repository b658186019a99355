// The MQTT payloads of PAYLOAD.md: a sample as JSON or as a compact binary
// message, and the mqtt://HOST[:PORT]/TOPIC[?format=json|binary&qos=0|1|2]
// URL that names the broker and the topic prefix.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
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

// TOPIC/orientation: one message per update of the fusion filter (every
// good gyroscope sample once an accelerometer sample is known,
// processing::Processor), exactly the Processor's fused estimate.
struct OrientationMessage {
  uint64_t seq = 0;                      // 0, 1, 2, ... of the orientation messages
  int64_t t_ns = 0;                      // time of the gyroscope sample that updated it
  std::array<double, 4> q_wxyz{1, 0, 0, 0};  // board -> ENU (REP-103), scalar first
  std::array<double, 3> gyro_bias_rad_s{};   // the filter's bias estimate, board axes
  uint32_t flags = 0;                    // fusion::FusionFlag bits
  // JSON only (absent when decoded from binary): the filter's name and its
  // roll, pitch (aerospace) and heading (declination added), degrees.
  std::string filter;
  std::optional<std::array<double, 3>> roll_pitch_heading_deg;
};

// TOPIC/health: the loop's and the acquisition's counters.
struct SensorHealth {
  uint64_t samples = 0;    // live: handed to the publisher; final: the acquisition's count
  uint64_t dropped = 0;    // lost by the acquisition ring (live: gaps in acq_seq; final: its count)
  std::optional<uint64_t> errors;  // failed reads and re-checks (final only: the acquisition's count)
  uint64_t acq_seq = 0;    // the last sample's acquisition sequence
  devices::DeviceCounters counters;  // the driver's, as carried by the last sample
};
struct PublisherHealth {
  uint64_t queued = 0, published = 0, acknowledged = 0, dropped = 0, refused = 0, reconnects = 0;
};
struct HealthMessage {
  uint64_t seq = 0;        // 0, 1, 2, ... of the health messages
  int64_t t_ns = 0;        // sample time it was made at (the last sample's)
  bool final = false;      // the last one, after the loop ended: totals of the run
  uint64_t cycles = 0, overruns = 0, skipped_periods = 0;  // the periodic loop's
  std::array<std::optional<SensorHealth>, 3> sensors;      // accel, mag, gyro (absent: no sample yet)
  PublisherHealth publisher;
};

// Binary: "IMO" 0x01 / "IMH" 0x01, then fixed little-endian fields
// (PAYLOAD.md). JSON: objects with the names of PAYLOAD.md.
std::vector<uint8_t> encode_binary(const OrientationMessage& m);
std::string encode_json(const OrientationMessage& m);
Result<OrientationMessage> decode_orientation(std::span<const uint8_t> payload);
std::vector<uint8_t> encode_binary(const HealthMessage& m);
std::string encode_json(const HealthMessage& m);
Result<HealthMessage> decode_health(std::span<const uint8_t> payload);

}  // namespace imulab::mqtt
