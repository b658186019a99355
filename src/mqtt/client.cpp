#include "mqtt/client.hpp"

#include <mosquitto.h>
#include <unistd.h>

#include <algorithm>
#include <mutex>
#include <nlohmann/json.hpp>

#include "record/codec.hpp"

namespace imulab::mqtt {
namespace {

// Seconds between keep-alive PINGREQs: a dead broker is noticed within 1.5x
// this (MQTT 3.1.1 §3.1.2.10).
constexpr int kKeepAliveS = 5;
// libmosquitto's own reconnect (mosquitto_loop_forever): the n-th attempt
// after a connection loss waits kReconnectDelayS * n, at most
// kReconnectDelayMaxS (linear, no exponential backoff): 1 s, then every 2 s.
// A broker restart costs at most ~2 s of delay beyond its own downtime, and
// a board retrying every 2 s is no load on a broker.
constexpr unsigned kReconnectDelayS = 1, kReconnectDelayMaxS = 2;

void library_init() {
  static std::once_flag once;
  std::call_once(once, [] { mosquitto_lib_init(); });
}

Error mosquitto_error(const Url& url, const std::string& what, int rc) {
  Error e = make_error(ErrorKind::Io, what + ": " + (rc == MOSQ_ERR_ERRNO ? std::string("system error") : mosquitto_strerror(rc)),
                       rc == MOSQ_ERR_ERRNO ? errno : 0);
  e.device = "mqtt://" + url.host + ":" + std::to_string(url.port);
  return e;
}

std::vector<uint8_t> bytes(const std::string& s) { return {s.begin(), s.end()}; }

}  // namespace

Result<std::unique_ptr<Publisher>> Publisher::start(const Url& url, const record::Header& header,
                                                    PublisherOptions options) {
  library_init();
  std::unique_ptr<Publisher> p(new Publisher());
  p->url_ = url;
  p->options_ = options;
  const std::string id = options.client_id.empty() ? "imulab-pub-" + std::to_string(getpid()) : options.client_id;
  p->mosq_ = mosquitto_new(id.c_str(), true, p.get());
  if (p->mosq_ == nullptr) return mosquitto_error(url, "mosquitto_new", MOSQ_ERR_NOMEM);
  const std::string status = url.topic + "/status";
  const std::string will = R"({"state":"offline","clean":false})";
  if (int rc = mosquitto_will_set(p->mosq_, status.c_str(), static_cast<int>(will.size()), will.data(), 1, true); rc)
    return mosquitto_error(url, "last will", rc);
  mosquitto_reconnect_delay_set(p->mosq_, kReconnectDelayS, kReconnectDelayMaxS, false);
  mosquitto_max_inflight_messages_set(p->mosq_, 200);
  mosquitto_connect_callback_set(p->mosq_, &Publisher::on_connect);
  mosquitto_disconnect_callback_set(p->mosq_, &Publisher::on_disconnect);
  mosquitto_publish_callback_set(p->mosq_, &Publisher::on_publish);
  if (int rc = mosquitto_connect(p->mosq_, url.host.c_str(), url.port, kKeepAliveS); rc)
    return mosquitto_error(url, "cannot connect to the broker", rc);
  if (int rc = mosquitto_loop_start(p->mosq_); rc) return mosquitto_error(url, "network thread", rc);
  IMULAB_TRY_ASSIGN(auto h, record::codec::encode_header(header));
  p->push({url.topic + "/header", std::move(h), 1, true});
  p->push({status, bytes(R"({"state":"online"})"), 1, true});
  p->thread_ = std::thread([raw = p.get()] { raw->thread_main(); });
  return p;
}

Publisher::~Publisher() {
  if (thread_.joinable()) finish(std::chrono::milliseconds(1000));
  if (mosq_ != nullptr) mosquitto_destroy(mosq_);
}

void Publisher::on_connect(mosquitto*, void* self, int rc) {
  auto* p = static_cast<Publisher*>(self);
  if (rc != 0) return;  // CONNACK refused: libmosquitto tries again
  std::lock_guard lock(p->mutex_);
  p->connected_ = true;
  if (++p->connects_ > 1) {
    ++p->stats_.reconnects;
    // What was unacknowledged at the loss is resent by libmosquitto right
    // after this callback returns; new messages wait until it is all acked.
    p->resuming_ = !p->all_acknowledged();
  }
  p->cv_.notify_all();
}

void Publisher::on_disconnect(mosquitto*, void* self, int) {
  auto* p = static_cast<Publisher*>(self);
  std::lock_guard lock(p->mutex_);
  p->connected_ = false;
}

void Publisher::on_publish(mosquitto*, void* self, int) {
  auto* p = static_cast<Publisher*>(self);
  {
    std::lock_guard lock(p->mutex_);
    ++p->stats_.acknowledged;
    if (p->resuming_ && p->all_acknowledged()) p->resuming_ = false;
  }
  p->cv_.notify_all();
}

void Publisher::push(Item item) {
  std::unique_lock lock(mutex_);
  if (queue_.size() >= options_.queue_capacity) {
    if (!options_.wait_when_full || stopping_) {
      ++stats_.dropped_queue_full;
      return;
    }
    cv_.wait(lock, [&] { return queue_.size() < options_.queue_capacity || stopping_; });
  }
  queue_.push_back(std::move(item));
  lock.unlock();
  cv_.notify_all();
}

void Publisher::publish_sample(const record::SampleRecord& sample) {
  SampleMessage m{sample, 0};
  {
    std::lock_guard lock(mutex_);
    const size_t i = devices::sensor_index(sample.sensor);
    m.seq = next_seq_[i]++;
    ++stats_.offered[i];
  }
  std::vector<uint8_t> payload = url_.format == Format::Binary ? encode_binary(m) : bytes(encode_json(m));
  push({sample_topic(url_.topic, sample.sensor), std::move(payload), url_.qos, false});
}

void Publisher::publish_orientation(std::vector<uint8_t> payload) {
  {
    std::lock_guard lock(mutex_);
    ++stats_.offered_orientation;
  }
  push({url_.topic + "/orientation", std::move(payload), url_.qos, false});
}

void Publisher::publish_health(std::vector<uint8_t> payload) {
  {
    std::lock_guard lock(mutex_);
    ++stats_.offered_health;
  }
  push({url_.topic + "/health", std::move(payload), 1, false});
}

void Publisher::thread_main() {
  std::unique_lock lock(mutex_);
  for (;;) {
    // Hand a message over only on a live connection that has caught up:
    // libmosquitto keeps every QoS >= 1 message it accepted, in order, and
    // resends the unacknowledged ones at a reconnect, so order (and with it
    // the subscriber's seq check) only survives if nothing overtakes them.
    const auto can_send = [&] {
      return !queue_.empty() && connected_ && !resuming_ &&
             unacknowledged() < options_.max_unacknowledged;
    };
    // At finish: the queue is empty and the connection caught up (so the
    // final status follows every sample), or the deadline passed.
    const auto done = [&] { return stopping_ && queue_.empty() && connected_ && !resuming_; };
    if (stopping_) cv_.wait_until(lock, stop_deadline_, [&] { return can_send() || done(); });
    else cv_.wait(lock, [&] { return can_send() || stopping_; });
    if (done()) return;
    if (stopping_ && std::chrono::steady_clock::now() >= stop_deadline_) {
      stats_.left_queued = queue_.size();
      stats_.dropped_queue_full += queue_.size();  // never handed over: counted as dropped
      if (!queue_.empty() || !connected_ || resuming_) stats_.gave_up = true;
      queue_.clear();
      return;
    }
    if (!can_send()) continue;
    Item item = std::move(queue_.front());
    queue_.pop_front();
    ++stats_.published;  // before the call: its acknowledgement may come first
    const uint64_t connects_before = connects_;
    lock.unlock();
    cv_.notify_all();  // room in the queue
    int mid = 0;
    const int rc = mosquitto_publish(mosq_, &mid, item.topic.c_str(), static_cast<int>(item.payload.size()),
                                     item.payload.data(), item.qos, item.retain);
    lock.lock();
    if (rc == MOSQ_ERR_NO_CONN && item.qos > 0) {
      // libmosquitto 2.0.11 answers NO_CONN while disconnected, but has
      // queued the message all the same (message__queue before the send
      // fails; measured: its PUBACK arrives after the reconnect). It is
      // handed over: counting it again or re-publishing it would duplicate
      // it out of order. Stop handing over until the next CONNACK (unless
      // that came already).
      if (connects_ == connects_before) connected_ = false;
      continue;
    }
    if (rc != MOSQ_ERR_SUCCESS) {
      --stats_.published;
      ++stats_.dropped_errors;
      stats_.last_error = mosquitto_strerror(rc);
    }
  }
}

PublisherStats Publisher::finish(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
    stop_deadline_ = deadline;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
  nlohmann::json s;
  PublisherStats snapshot = stats();
  s["state"] = "offline";
  s["clean"] = true;
  for (auto sensor : devices::kAllSensors) s["samples"][devices::sensor_name(sensor)] = snapshot.offered[devices::sensor_index(sensor)];
  s["orientation"] = snapshot.offered_orientation;
  s["health"] = snapshot.offered_health;
  s["dropped"] = snapshot.dropped_queue_full + snapshot.dropped_errors;
  const std::string text = s.dump();
  const std::string status = url_.topic + "/status";
  {
    std::lock_guard lock(mutex_);
    ++stats_.published;
  }
  int mid = 0;
  const int rc = mosquitto_publish(mosq_, &mid, status.c_str(), static_cast<int>(text.size()), text.data(), 1, true);
  if (rc != MOSQ_ERR_SUCCESS && rc != MOSQ_ERR_NO_CONN) {  // NO_CONN: queued all the same (above)
    std::lock_guard lock(mutex_);
    --stats_.published;
    ++stats_.dropped_errors;
    stats_.last_error = mosquitto_strerror(rc);
  }
  {
    // The status's own PUBACK gets a second past the deadline (the thread
    // may have used all of it waiting for a reconnect).
    std::unique_lock lock(mutex_);
    cv_.wait_until(lock, std::max(deadline, std::chrono::steady_clock::now()) + std::chrono::seconds(1),
                   [&] { return all_acknowledged(); });
    if (!all_acknowledged()) {
      stats_.gave_up = true;
      stats_.left_unacknowledged = unacknowledged();
    }
  }
  mosquitto_disconnect(mosq_);
  mosquitto_loop_stop(mosq_, false);
  return stats();
}

PublisherStats Publisher::stats() const {
  std::lock_guard lock(mutex_);
  PublisherStats out = stats_;
  out.queued = queue_.size();
  return out;
}

Result<std::unique_ptr<Subscriber>> Subscriber::start(const Url& url, std::string client_id) {
  library_init();
  std::unique_ptr<Subscriber> s(new Subscriber());
  s->url_ = url;
  s->mosq_ = mosquitto_new(client_id.c_str(), false, s.get());  // persistent session (clean session off)
  if (s->mosq_ == nullptr) return mosquitto_error(url, "mosquitto_new", MOSQ_ERR_NOMEM);
  mosquitto_reconnect_delay_set(s->mosq_, kReconnectDelayS, kReconnectDelayMaxS, false);
  mosquitto_connect_callback_set(s->mosq_, &Subscriber::on_connect);
  mosquitto_message_callback_set(s->mosq_, &Subscriber::on_message);
  if (int rc = mosquitto_connect(s->mosq_, url.host.c_str(), url.port, kKeepAliveS); rc)
    return mosquitto_error(url, "cannot connect to the broker", rc);
  if (int rc = mosquitto_loop_start(s->mosq_); rc) return mosquitto_error(url, "network thread", rc);
  return s;
}

Subscriber::~Subscriber() {
  if (mosq_ == nullptr) return;
  mosquitto_disconnect(mosq_);
  mosquitto_loop_stop(mosq_, false);
  mosquitto_destroy(mosq_);
}

void Subscriber::on_connect(mosquitto* m, void* self, int rc) {
  auto* s = static_cast<Subscriber*>(self);
  if (rc != 0) return;
  {
    std::lock_guard lock(s->mutex_);
    ++s->connects_;
  }
  // Subscribing again on a resumed session is harmless (the broker replaces
  // the subscription); it re-sends the retained messages, flagged retained.
  for (const char* sub : {"/header", "/samples/+", "/status", "/health", "/orientation"})
    mosquitto_subscribe(m, nullptr, (s->url_.topic + sub).c_str(), 1);
}

void Subscriber::on_message(mosquitto*, void* self, const mosquitto_message* m) {
  auto* s = static_cast<Subscriber*>(self);
  Received r;
  r.topic = m->topic;
  r.retained = m->retain;
  const auto* p = static_cast<const uint8_t*>(m->payload);
  r.payload.assign(p, p + m->payloadlen);
  const std::string rest = r.topic.substr(std::min(r.topic.size(), s->url_.topic.size()));
  if (rest == "/header") r.kind = Received::Kind::Header;
  else if (rest == "/status") r.kind = Received::Kind::Status;
  else if (rest == "/health") r.kind = Received::Kind::Health;
  else if (rest == "/orientation") r.kind = Received::Kind::Orientation;
  else r.kind = Received::Kind::Sample;
  {
    std::lock_guard lock(s->mutex_);
    s->inbox_.push_back(std::move(r));
  }
  s->cv_.notify_all();
}

std::vector<Received> Subscriber::take(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  cv_.wait_for(lock, timeout, [&] { return !inbox_.empty(); });
  std::vector<Received> out;
  out.swap(inbox_);
  return out;
}

uint64_t Subscriber::reconnects() const {
  std::lock_guard lock(mutex_);
  return connects_ > 0 ? connects_ - 1 : 0;
}

}  // namespace imulab::mqtt
