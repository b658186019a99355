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

namespace imulab::mqtt {

// Fed from the loop's consumer thread (never the acquisition loop): each
// sample goes to TOPIC/samples/<sensor>, a health message every second of
// sample time to TOPIC/health.
class Stream {
 public:
  static Result<std::unique_ptr<Stream>> start(const std::string& url, const record::Header& header,
                                               bool wait_when_full, std::string command);
  void feed(const record::SampleRecord& sample);
  // Flushes (up to 5 s for the acknowledgements), says on stderr what was
  // published, acknowledged and dropped.
  PublisherStats finish();

 private:
  std::unique_ptr<Publisher> publisher_;
  std::string command_;
  std::array<std::optional<record::SampleRecord>, 3> last_{};
  Nanos last_health_{-1};
  bool finished_ = false;
};

struct SubscribeSummary {
  std::array<uint64_t, 3> received{};    // samples written, by sensor (accel, mag, gyro)
  std::array<uint64_t, 3> missing{};     // gaps in seq, and short of the announced count at the end
  std::array<uint64_t, 3> duplicates{};  // QoS 1 redeliveries (seq already written): skipped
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
// publisher's offline status, `should_stop()`, or `max_wall_s`.
Result<SubscribeSummary> record_subscribed(const std::string& url, const std::string& output, bool overwrite,
                                           std::optional<double> max_wall_s,
                                           const std::function<bool()>& should_stop);

}  // namespace imulab::mqtt
