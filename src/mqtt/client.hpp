// A publisher and a subscriber over libmosquitto (PAYLOAD.md: topics, QoS,
// reconnect). The publisher never blocks its caller: samples go into a
// bounded queue drained by its own thread; a full queue drops and counts.
#pragma once

#include <array>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "core/result.hpp"
#include "mqtt/payload.hpp"
#include "record/recording.hpp"

struct mosquitto;
struct mosquitto_message;

namespace imulab::mqtt {

struct PublisherOptions {
  // Messages waiting for the MQTT thread. At ~230 samples/s (100 + 125 + 3
  // Hz, SPEC §1) 16384 is over a minute of broker outage.
  size_t queue_capacity = 16384;
  // Messages handed to libmosquitto and not yet acknowledged (PUBACK at QoS
  // 1). libmosquitto itself queues without a bound while disconnected; this
  // keeps its queue bounded too, the rest waits in ours.
  size_t max_unacknowledged = 4096;
  // Virtual time (the emulator) outruns any network: wait for room instead
  // of dropping. Never on a real-time loop.
  bool wait_when_full = false;
  std::string client_id;  // "" = "imulab-pub-<pid>"
};

struct PublisherStats {
  std::array<uint64_t, 3> offered{};   // samples handed to publish_sample, by sensor
  uint64_t offered_orientation = 0;    // messages handed to publish_orientation
  uint64_t offered_health = 0;         // ... to publish_health
  uint64_t queued = 0;                 // in our queue now (stats() only)
  uint64_t published = 0;              // messages handed to libmosquitto
  uint64_t acknowledged = 0;           // ... that it confirmed (PUBACK / sent at QoS 0)
  uint64_t dropped_queue_full = 0;     // never sent: the queue was full
  uint64_t dropped_errors = 0;         // never sent: libmosquitto refused (counted, error kept)
  uint64_t reconnects = 0;
  // finish() gave up (its timeout passed) with messages still in our queue
  // (counted in dropped_queue_full too) or handed over and unacknowledged.
  bool gave_up = false;
  uint64_t left_queued = 0;            // never handed to libmosquitto
  uint64_t left_unacknowledged = 0;    // handed over, no PUBACK (may or may not have reached the broker)
  std::string last_error;
};

class Publisher {
 public:
  // Connects (an error names the broker when it does not answer), publishes
  // the retained header and status "online", sets the last will (status
  // "offline", retained).
  static Result<std::unique_ptr<Publisher>> start(const Url& url, const record::Header& header,
                                                  PublisherOptions options = {});
  ~Publisher();
  // Non-blocking (unless wait_when_full): encodes and queues one sample.
  void publish_sample(const record::SampleRecord& sample);
  // An encoded OrientationMessage on TOPIC/orientation (the URL's QoS), an
  // encoded HealthMessage on TOPIC/health (QoS 1); neither retained. Counted
  // and announced in the final status.
  void publish_orientation(std::vector<uint8_t> payload);
  void publish_health(std::vector<uint8_t> payload);
  // Drains the queue, publishes status "offline" with the per-sensor counts,
  // waits up to `timeout` (in all: for a reconnect, the queue and every
  // acknowledgement) and disconnects; what is left then is counted
  // (gave_up, left_queued, left_unacknowledged).
  PublisherStats finish(std::chrono::milliseconds timeout);
  PublisherStats stats() const;

 private:
  struct Item { std::string topic; std::vector<uint8_t> payload; int qos; bool retain; };
  Publisher() = default;
  void push(Item item);
  void thread_main();
  static void on_publish(mosquitto*, void* self, int mid);
  static void on_connect(mosquitto*, void* self, int rc);
  static void on_disconnect(mosquitto*, void* self, int rc);
  bool all_acknowledged() const { return stats_.acknowledged >= stats_.published; }
  // Never wraps (an unsigned difference that did once stalled the queue).
  uint64_t unacknowledged() const { return all_acknowledged() ? 0 : stats_.published - stats_.acknowledged; }
  Url url_;
  PublisherOptions options_;
  mosquitto* mosq_ = nullptr;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Item> queue_;
  std::array<uint64_t, 3> next_seq_{};
  bool stopping_ = false;
  std::chrono::steady_clock::time_point stop_deadline_;
  uint64_t connects_ = 0;
  // Set by on_connect, cleared by on_disconnect: nothing new is handed to
  // libmosquitto between a connection loss and the next CONNACK.
  bool connected_ = false;
  // After a reconnect, until every message handed over before it is
  // acknowledged: libmosquitto resends those only after on_connect returns
  // (handle__connack -> message__retry_check), and a new publish made from
  // on_connect's wake-up would go out ahead of them (a seq gap at the
  // subscriber, then the resends as "duplicates").
  bool resuming_ = false;
  PublisherStats stats_;
  std::thread thread_;
};

// What a subscriber hands out, in arrival order.
struct Received {
  enum class Kind { Header, Sample, Status, Health, Orientation } kind = Kind::Sample;
  std::vector<uint8_t> payload;
  std::string topic;
  bool retained = false;
};

class Subscriber {
 public:
  // A persistent session (clean session off, a fixed client id) at QoS 1, so
  // a broker restart with persistence keeps what was queued for it.
  static Result<std::unique_ptr<Subscriber>> start(const Url& url, std::string client_id);
  ~Subscriber();
  // Waits up to `timeout` for messages; returns what arrived (maybe none).
  std::vector<Received> take(std::chrono::milliseconds timeout);
  uint64_t reconnects() const;

 private:
  Subscriber() = default;
  static void on_message(mosquitto*, void* self, const mosquitto_message* m);
  static void on_connect(mosquitto*, void* self, int rc);
  Url url_;
  mosquitto* mosq_ = nullptr;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<Received> inbox_;
  uint64_t connects_ = 0;
};

}  // namespace imulab::mqtt
