// The JSON messages of `imulab serve`'s WebSocket stream (PROTOCOL.md is the
// reference for other clients; this is the one place that writes them).
// Every message is one JSON object with "type" and "version" (kVersion).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/result.hpp"
#include "core/time.hpp"
#include "devices/sample.hpp"
#include "processing/processor.hpp"

namespace imulab::serve {

inline constexpr int kVersion = 1;

// What the hello message tells a new client about the stream.
struct StreamInfo {
  std::string source;       // "emulator" | "hardware" | "replay"
  std::string description;  // the bus or the recording, as the program said it on stderr
  std::string method;       // processing method: "thesis" | "product"
  std::string filter;       // fusion filter name, "" = none
  bool calibrated = false;  // a calibration file is applied
  double frame_period_s = 0.02;
  std::array<bool, devices::kSensorCount> sensors{};  // present, by sensor_index
  std::optional<double> replay_duration_s;            // replay only
};
// `realtime_offset_s`: CLOCK_REALTIME − the stream's clock, in seconds, when
// the hello is made (realtime_offset_s() below), so a client on the same
// machine maps a sample's t_s to the wall clock: t_s + offset. A browser's
// performance.timeOrigin + performance.now() is that wall clock, so the page
// measures sample-to-browser latency (PROTOCOL.md, bench/README.md).
// nullopt (a replay: its times are the recording's) writes null.
std::string hello_json(const StreamInfo& info, std::optional<double> realtime_offset_s = std::nullopt);

// CLOCK_REALTIME − clock.now() in seconds: the realtime clock read just
// before and just after `clock`, their midpoint taken (the error is half the
// bracket, ~100 ns). Meaningful for a clock that runs in real time (a
// MonotonicClock, as `imulab serve` uses live), not for a VirtualClock.
double realtime_offset_s(const Clock& clock);

// Per-sensor health as the processing thread sees the samples.
struct SensorHealth {
  uint64_t samples = 0;
  uint64_t gaps = 0;           // samples missing from the sequence (dropped by a full ring)
  uint64_t saturated = 0;      // samples with an axis flagged clipped
  uint64_t processing_errors = 0;
  devices::DeviceCounters device;  // the driver's counters with the latest sample
};

// The loop's timing since the start (live only).
struct LoopHealthSnapshot {
  Nanos period{0};
  Nanos bin_width{0};
  std::vector<uint64_t> lateness_bins;  // bin i: lateness in [i·w, (i+1)·w); last: beyond
  uint64_t cycles = 0;
  uint64_t overruns = 0;
  uint64_t skipped_periods = 0;
  Nanos max_lateness{0};
};

struct ServerCounts {
  std::size_t clients = 0;
  uint64_t frames_dropped = 0;
};

std::string health_json(const std::array<SensorHealth, devices::kSensorCount>& sensors,
                        const std::optional<LoopHealthSnapshot>& loop, const ServerCounts& server);

struct ReplayState {
  bool playing = false;
  double speed = 1.0;
  double position_s = 0.0;  // from the first sample
  double duration_s = 0.0;
  bool at_end = false;
};
std::string replay_json(const ReplayState& s);

std::string error_json(std::string_view message);

// Samples of one frame and the estimate after the last of them.
struct FrameBatch {
  // Per sample: t_s then the calibrated value (x, y, z); magnetometer
  // samples then the measured (uncalibrated) value too.
  std::vector<std::array<double, 4>> accel, gyro;
  std::vector<std::array<double, 7>> mag;
  std::optional<processing::Estimate> estimate;
};
std::string frame_json(uint64_t seq, const FrameBatch& batch, processing::Method method, const std::string& filter);

// A message from a client, checked. Kinds: ping (with any number id, for
// round-trip measurement), and the replay controls play, pause,
// seek (position_s), speed (speed).
struct ClientMessage {
  enum class Kind { Ping, Play, Pause, Seek, Speed } kind = Kind::Ping;
  double value = 0.0;  // ping: id; seek: position_s; speed: factor
};
inline constexpr double kMinSpeed = 0.1;
inline constexpr double kMaxSpeed = 20.0;
// InvalidArgument naming what is wrong: not JSON, not an object, another
// version, an unknown type or action, a missing or non-finite or
// out-of-range number.
Result<ClientMessage> parse_client_message(std::string_view text);
std::string pong_json(double id, double server_time_s);

}  // namespace imulab::serve
