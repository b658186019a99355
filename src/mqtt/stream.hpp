// What `imulab run|record --publish` and `imulab record --subscribe` do with
// the client of client.hpp: the sample and health stream of a loop, and a
// remote stream written into a recording with its losses counted.
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "mqtt/client.hpp"
#include "processing/processor.hpp"

namespace imulab::mqtt {

// The periodic loop's counters (runtime::LiveLoopCounts, LoopSummary).
struct LoopCounts {
  uint64_t cycles = 0, overruns = 0, skipped_periods = 0;
};
// The totals of a run, for the final health message: the loop's summary and
// the acquisition's per-sensor counts (absent: the sensor is not there).
struct RunTotals {
  LoopCounts loop;
  struct Sensor {
    uint64_t samples = 0, dropped = 0, errors = 0;
  };
  std::array<std::optional<Sensor>, 3> sensors;
};

// Fed from the loop's consumer thread (never the acquisition loop): each
// sample goes to TOPIC/samples/<sensor>; with a fusion filter in `fusion`
// (processing::Options::fusion_filter) each update of its orientation to
// TOPIC/orientation; a health message every second of sample time, and a
// final one at finish, to TOPIC/health.
class Stream {
 public:
  static Result<std::unique_ptr<Stream>> start(const std::string& url, const record::Header& header,
                                               bool wait_when_full, std::string command,
                                               std::optional<processing::Processor> fusion = std::nullopt);
  // The loop's live counters, read at each health message (from feed's thread).
  void set_loop_counts(std::function<LoopCounts()> live) { live_loop_ = std::move(live); }
  void feed(const record::SampleRecord& sample);
  // Publishes the final health message (with `totals` when given), then
  // flushes (up to 15 s for a reconnect, the queue and the acknowledgements;
  // what is left then is counted and said), says on stderr what was
  // published, acknowledged and dropped.
  PublisherStats finish(const std::optional<RunTotals>& totals = std::nullopt);

 private:
  HealthMessage health(int64_t t_ns) const;
  std::unique_ptr<Publisher> publisher_;
  Format format_ = Format::Json;
  std::string command_;
  std::optional<processing::Processor> fusion_;
  std::function<LoopCounts()> live_loop_;
  std::array<std::optional<record::SampleRecord>, 3> last_{};
  std::array<uint64_t, 3> ring_dropped_{};  // gaps in acq_seq
  uint64_t orientation_seq_ = 0, health_seq_ = 0;
  uint64_t fusion_errors_ = 0;
  Nanos last_health_{-1};
  bool finished_ = false;
};

struct SubscribeSummary {
  std::array<uint64_t, 3> received{};    // samples written, by sensor (accel, mag, gyro)
  std::array<uint64_t, 3> missing{};     // gaps in seq, and short of the announced count at the end
  std::array<uint64_t, 3> duplicates{};  // QoS 1 redeliveries (seq already written): skipped
  std::array<uint64_t, 3> reordered{};   // came while an earlier seq was missing (held, written in seq order)
  // The orientation and health messages (not in the recording: it holds the
  // samples, and `imulab replay --fusion` recomputes the orientation).
  struct Messages {
    uint64_t received = 0, missing = 0, duplicates = 0;
    std::optional<uint64_t> announced;
  };
  Messages orientation, health;
  std::optional<HealthMessage> final_health;  // the publisher's totals
  std::optional<std::array<uint64_t, 3>> announced;  // the publisher's final counts (clean end)
  uint64_t publisher_dropped = 0;        // as the publisher announced
  uint64_t undecodable = 0;
  uint64_t reconnects = 0;
  bool clean_end = false;     // the publisher said offline after its last sample
  bool publisher_lost = false;// its last will arrived instead
  bool timed_out = false;     // --duration ran out first
  bool interrupted = false;   // Ctrl-C
  bool complete() const;      // clean end, nothing missing, nothing dropped at the publisher
};
std::string to_text(const SubscribeSummary& s, const std::string& prefix);

// Subscribes (persistent session, QoS 1), writes every sample, in seq order
// per sensor, into a recording with the publisher's header; ends on the
// publisher's offline status, `should_stop()`, or `max_wall_s`. The
// orientation and health messages are checked (seq) and, with
// `messages_out`, written there, one JSON object a line ({"kind":
// "orientation"|"health", "message": the JSON form}), each once.
Result<SubscribeSummary> record_subscribed(const std::string& url, const std::string& output, bool overwrite,
                                           std::optional<double> max_wall_s,
                                           const std::function<bool()>& should_stop,
                                           const std::string& messages_out = "");

}  // namespace imulab::mqtt
