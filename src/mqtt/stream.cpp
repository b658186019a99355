#include "mqtt/stream.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <nlohmann/json.hpp>

#include "record/codec.hpp"
#include "record/writer.hpp"

namespace imulab::mqtt {
namespace {

constexpr Nanos kHealthPeriod = std::chrono::seconds(1);  // of sample time
// At the end of a run: how long the publisher may wait for a reconnect, its
// queue and every acknowledgement (plus 1 s for the final status). Covers a
// broker restart of ~10 s at the 2 s reconnect interval (client.cpp).
constexpr std::chrono::seconds kFinishTimeout{15};
// After the publisher's clean offline status: how long samples still in
// flight may take (they come first on one connection, this is a margin).
constexpr auto kEndGrace = std::chrono::seconds(3);
// After a last will: mosquitto also publishes it when the broker itself
// stops (measured, 2.0.11); the publisher reconnects within its 8 s backoff.
constexpr auto kWillGrace = std::chrono::seconds(12);
// Messages of one sensor held ahead of a gap before the gap is declared lost
// (about 16 s of the 125 Hz gyroscope): QoS 1 redelivers after a reconnect,
// and those can come after newer ones.
constexpr size_t kReorderWindow = 2048;

// The seqs seen of one stream: all below `below`, and the ones above it.
class SeqSet {
 public:
  // False if `seq` was seen already.
  bool insert(uint64_t seq) {
    if (seq < below_ || !above_.insert(seq).second) return false;
    while (!above_.empty() && *above_.begin() == below_) {
      above_.erase(above_.begin());
      ++below_;
    }
    return true;
  }

 private:
  uint64_t below_ = 0;
  std::set<uint64_t> above_;
};

}  // namespace

Result<std::unique_ptr<Stream>> Stream::start(const std::string& url_text, const record::Header& header,
                                              bool wait_when_full, std::string command,
                                              std::optional<processing::Processor> fusion) {
  IMULAB_TRY_ASSIGN(Url url, parse_url(url_text));
  PublisherOptions po;
  po.wait_when_full = wait_when_full;
  IMULAB_TRY_ASSIGN(auto publisher, Publisher::start(url, header, po));
  std::unique_ptr<Stream> s(new Stream());
  s->publisher_ = std::move(publisher);
  s->format_ = url.format;
  s->command_ = std::move(command);
  if (fusion && !fusion->options().fusion_filter.empty()) s->fusion_ = std::move(fusion);
  std::fprintf(stderr, "imulab %s: publishing to mqtt://%s:%d/%s (%s, QoS %d)%s%s\n", s->command_.c_str(),
               url.host.c_str(), url.port, url.topic.c_str(), url.format == Format::Binary ? "binary" : "JSON", url.qos,
               s->fusion_ ? ", orientation of " : "", s->fusion_ ? s->fusion_->options().fusion_filter.c_str() : "");
  return s;
}

HealthMessage Stream::health(int64_t t_ns) const {
  HealthMessage h;
  h.seq = health_seq_;
  h.t_ns = t_ns;
  if (live_loop_) {
    const LoopCounts l = live_loop_();
    h.cycles = l.cycles;
    h.overruns = l.overruns;
    h.skipped_periods = l.skipped_periods;
  }
  const PublisherStats st = publisher_->stats();
  for (auto sensor : devices::kAllSensors) {
    const size_t i = devices::sensor_index(sensor);
    const auto& l = last_[i];
    if (!l) continue;
    SensorHealth sh;
    sh.samples = st.offered[i];
    sh.dropped = ring_dropped_[i];
    sh.acq_seq = l->sequence;
    sh.counters = l->sample.counters;
    h.sensors[i] = sh;
  }
  h.publisher = {st.queued, st.published, st.acknowledged, st.dropped_queue_full, st.dropped_errors, st.reconnects};
  return h;
}

void Stream::feed(const record::SampleRecord& sample) {
  publisher_->publish_sample(sample);
  const size_t i = devices::sensor_index(sample.sensor);
  // The acquisition numbers every sample it makes; one the ring refused is
  // a gap here (runtime::Acquisition).
  if (last_[i] && sample.sequence > last_[i]->sequence + 1) ring_dropped_[i] += sample.sequence - last_[i]->sequence - 1;
  last_[i] = sample;
  if (fusion_) {
    const Status fed = fusion_->feed(sample);
    const auto& e = fusion_->estimate();
    // The filter updates at every good gyroscope sample once an
    // accelerometer sample is known (processing::Processor).
    if (fed && sample.sensor == devices::SensorId::Gyro && e.fused) {
      OrientationMessage m;
      m.seq = orientation_seq_++;
      m.t_ns = sample.sample.t.count();
      const Quat& q = e.fused->earth_from_sensor;
      m.q_wxyz = {q.w(), q.x(), q.y(), q.z()};
      m.gyro_bias_rad_s = {e.fused->gyro_bias_rad_s.x(), e.fused->gyro_bias_rad_s.y(), e.fused->gyro_bias_rad_s.z()};
      m.flags = e.fused->flags;
      m.filter = fusion_->options().fusion_filter;
      if (e.fused_euler_deg)
        m.roll_pitch_heading_deg = std::array<double, 3>{e.fused_euler_deg->roll_deg, e.fused_euler_deg->pitch_deg,
                                                         e.fused_euler_deg->heading_deg};
      if (format_ == Format::Binary) {
        publisher_->publish_orientation(encode_binary(m));
      } else {
        const std::string text = encode_json(m);
        publisher_->publish_orientation({text.begin(), text.end()});
      }
    } else if (!fed) {
      ++fusion_errors_;
    }
  }
  const Nanos t = sample.sample.t;
  if (last_health_.count() >= 0 && t - last_health_ < kHealthPeriod) return;
  last_health_ = t;
  const HealthMessage h = health(t.count());
  ++health_seq_;
  if (format_ == Format::Binary) {
    publisher_->publish_health(encode_binary(h));
  } else {
    const std::string text = encode_json(h);
    publisher_->publish_health({text.begin(), text.end()});
  }
}

PublisherStats Stream::finish(const std::optional<RunTotals>& totals) {
  if (finished_) return publisher_->stats();
  finished_ = true;
  {
    int64_t t_ns = 0;
    for (const auto& l : last_)
      if (l) t_ns = std::max<int64_t>(t_ns, l->sample.t.count());
    HealthMessage h = health(t_ns);
    h.final = true;
    if (totals) {
      h.cycles = totals->loop.cycles;
      h.overruns = totals->loop.overruns;
      h.skipped_periods = totals->loop.skipped_periods;
      for (size_t i = 0; i < 3; ++i) {
        const auto& ts = totals->sensors[i];
        if (!ts) continue;
        if (!h.sensors[i]) h.sensors[i] = SensorHealth{};
        h.sensors[i]->samples = ts->samples;
        h.sensors[i]->dropped = ts->dropped;
        h.sensors[i]->errors = ts->errors;
      }
    }
    ++health_seq_;
    if (format_ == Format::Binary) {
      publisher_->publish_health(encode_binary(h));
    } else {
      const std::string text = encode_json(h);
      publisher_->publish_health({text.begin(), text.end()});
    }
  }
  const PublisherStats st = publisher_->finish(kFinishTimeout);
  const uint64_t offered = st.offered[0] + st.offered[1] + st.offered[2];
  std::fprintf(stderr,
               "imulab %s: mqtt: %llu samples offered, %llu messages published, %llu acknowledged, %llu dropped "
               "(queue full), %llu refused%s%s, %llu reconnects\n",
               command_.c_str(), static_cast<unsigned long long>(offered),
               static_cast<unsigned long long>(st.published), static_cast<unsigned long long>(st.acknowledged),
               static_cast<unsigned long long>(st.dropped_queue_full), static_cast<unsigned long long>(st.dropped_errors),
               st.last_error.empty() ? "" : " (last: ", st.last_error.empty() ? "" : (st.last_error + ")").c_str(),
               static_cast<unsigned long long>(st.reconnects));
  std::fprintf(stderr, "imulab %s: mqtt: %llu orientation messages%s, %llu health messages\n", command_.c_str(),
               static_cast<unsigned long long>(st.offered_orientation),
               fusion_ ? (" (" + fusion_->options().fusion_filter + ", " + std::to_string(fusion_errors_) +
                          " samples the processing refused)").c_str()
                       : " (no --fusion)",
               static_cast<unsigned long long>(st.offered_health));
  if (st.gave_up)
    std::fprintf(stderr,
                 "imulab %s: mqtt: gave up after %lld s: %llu messages never handed to the broker (counted dropped), "
                 "%llu handed over and not acknowledged\n",
                 command_.c_str(), static_cast<long long>(kFinishTimeout.count()),
                 static_cast<unsigned long long>(st.left_queued), static_cast<unsigned long long>(st.left_unacknowledged));
  return st;
}

bool SubscribeSummary::complete() const {
  if (!clean_end || publisher_dropped != 0 || undecodable != 0) return false;
  for (size_t i = 0; i < 3; ++i)
    if (missing[i] != 0) return false;
  return orientation.missing == 0 && health.missing == 0;
}

std::string to_text(const SubscribeSummary& s, const std::string& prefix) {
  std::string out;
  for (auto sensor : devices::kAllSensors) {
    const size_t i = devices::sensor_index(sensor);
    out += prefix + ": " + devices::sensor_name(sensor) + ": " + std::to_string(s.received[i]) + " samples, " +
           std::to_string(s.missing[i]) + " missing, " + std::to_string(s.duplicates[i]) + " duplicates skipped, " +
           std::to_string(s.reordered[i]) + " out of order" +
           (s.announced ? ", " + std::to_string((*s.announced)[i]) + " announced by the publisher" : "") + "\n";
  }
  for (const auto& [name, m] : {std::pair<const char*, const SubscribeSummary::Messages&>{"orientation", s.orientation},
                                {"health", s.health}})
    out += prefix + ": " + name + ": " + std::to_string(m.received) + " messages, " + std::to_string(m.missing) +
           " missing, " + std::to_string(m.duplicates) + " duplicates skipped" +
           (m.announced ? ", " + std::to_string(*m.announced) + " announced by the publisher" : "") + "\n";
  out += prefix + ": stream " +
         (s.clean_end        ? std::string("ended cleanly")
          : s.publisher_lost ? std::string("ended by the publisher's last will (it vanished)")
          : s.interrupted    ? std::string("interrupted")
          : s.timed_out      ? std::string("still running at --duration")
                             : std::string("ended")) +
         ", " + std::to_string(s.reconnects) + " reconnects, " + std::to_string(s.publisher_dropped) +
         " dropped at the publisher, " + std::to_string(s.undecodable) + " undecodable\n";
  return out;
}

Result<SubscribeSummary> record_subscribed(const std::string& url_text, const std::string& output, bool overwrite,
                                           std::optional<double> max_wall_s,
                                           const std::function<bool()>& should_stop,
                                           const std::string& messages_out) {
  IMULAB_TRY_ASSIGN(Url url, parse_url(url_text));
  std::ofstream messages_file;
  if (!messages_out.empty()) {
    if (!overwrite && std::filesystem::exists(messages_out)) {
      Error e = make_error(ErrorKind::Io, "exists (--overwrite replaces it)");
      e.device = messages_out;
      return e;
    }
    messages_file.open(messages_out, std::ios::trunc);
    if (!messages_file) {
      Error e = make_error(ErrorKind::Io, "cannot create the file", errno);
      e.device = messages_out;
      return e;
    }
  }
  const std::string id = "imulab-rec-" + std::to_string(getpid()) + "-" +
                         std::to_string(std::chrono::steady_clock::now().time_since_epoch().count());
  IMULAB_TRY_ASSIGN(auto sub, Subscriber::start(url, id));
  std::fprintf(stderr, "imulab record: subscribed to mqtt://%s:%d/%s as %s\n", url.host.c_str(), url.port,
               url.topic.c_str(), id.c_str());
  SubscribeSummary sum;
  // Per sensor: the next seq to write, and the messages that came ahead of
  // it, held until the gap fills (a redelivery) or is declared lost.
  std::array<uint64_t, 3> next{};
  std::array<std::map<uint64_t, SampleMessage>, 3> ahead;
  std::optional<record::Header> header;
  std::unique_ptr<record::RecordingWriter> writer;
  std::vector<SampleMessage> early;  // samples before any header (none on one connection; kept in case)
  const auto started = std::chrono::steady_clock::now();
  std::optional<std::chrono::steady_clock::time_point> end_by;

  // Writes what is contiguous from next[i]; with `force` (the end) or more
  // than kReorderWindow held, a gap is declared missing and skipped.
  auto drain = [&](size_t i, bool force) -> Status {
    auto& held = ahead[i];
    while (!held.empty()) {
      auto it = held.begin();
      if (it->first > next[i]) {
        if (!force && held.size() <= kReorderWindow) break;
        sum.missing[i] += it->first - next[i];
      }
      next[i] = it->first + 1;
      ++sum.received[i];
      IMULAB_TRY(writer->append(it->second.sample));
      held.erase(it);
    }
    return {};
  };
  auto write = [&](const SampleMessage& m) -> Status {
    const size_t i = devices::sensor_index(m.sample.sensor);
    // The first message of a sensor must be seq 0: a subscriber that joined
    // late has missed the ones before (declared missing at the end).
    if (m.seq < next[i] || ahead[i].count(m.seq) != 0) {
      ++sum.duplicates[i];
      return {};
    }
    if (m.seq > next[i]) ++sum.reordered[i];
    ahead[i].emplace(m.seq, m);
    return drain(i, false);
  };
  // Orientation and health: each seq once (a QoS 1 redelivery is skipped);
  // the missing ones are counted at the end against the announced count.
  SeqSet orientation_seen, health_seen;
  auto side_message = [&](SubscribeSummary::Messages& count, SeqSet& seen, const char* kind,
                          uint64_t seq, const std::string& json) {
    if (!seen.insert(seq)) {
      ++count.duplicates;
      return;
    }
    ++count.received;
    if (messages_file.is_open()) messages_file << R"({"kind":")" << kind << R"(","message":)" << json << "}\n";
  };

  auto open_writer = [&]() -> Status {
    record::Header h = header ? *header : record::header_for_now();
    h.extra.emplace_back("mqtt_source", url_text);
    record::WriterOptions wo;
    wo.overwrite = overwrite;
    IMULAB_TRY_ASSIGN(writer, record::RecordingWriter::create(output, h, wo));
    return {};
  };

  for (;;) {
    const auto now = std::chrono::steady_clock::now();
    if (should_stop && should_stop()) {
      sum.interrupted = true;
      break;
    }
    if (max_wall_s && now - started >= std::chrono::duration<double>(*max_wall_s)) {
      sum.timed_out = true;
      break;
    }
    if (end_by) {
      bool all = sum.announced.has_value();
      for (size_t i = 0; all && i < 3; ++i) all = next[i] >= (*sum.announced)[i];
      all = all && sum.orientation.received >= sum.orientation.announced.value_or(0) &&
            sum.health.received >= sum.health.announced.value_or(0);
      if (all || now >= *end_by) break;
    }
    for (auto& r : sub->take(std::chrono::milliseconds(100))) {
      switch (r.kind) {
        case Received::Kind::Header: {
          if (writer) break;  // the one in force; a re-sent retained copy changes nothing
          auto h = record::codec::decode_header(r.payload);
          if (!h) return std::move(h.error()).with_device(r.topic);
          header = std::move(*h);
          break;
        }
        case Received::Kind::Sample: {
          auto m = decode_sample(r.payload);
          if (!m) {
            ++sum.undecodable;
            break;
          }
          if (!writer && !header) {
            early.push_back(std::move(*m));
            break;
          }
          if (!writer) {
            IMULAB_TRY(open_writer());
            for (const auto& e : early) IMULAB_TRY(write(e));
            early.clear();
          }
          IMULAB_TRY(write(*m));
          if (sum.publisher_lost) {  // the will of a broker restart: the publisher is still there
            sum.publisher_lost = false;
            end_by.reset();
          }
          break;
        }
        case Received::Kind::Status: {
          if (r.retained) break;  // a previous run's, or a re-sent copy
          nlohmann::json j = nlohmann::json::parse(r.payload.begin(), r.payload.end(), nullptr, false);
          if (j.is_discarded() || j.value("state", "") != "offline") break;
          if (j.value("clean", false)) {
            sum.clean_end = true;
            std::array<uint64_t, 3> a{};
            for (auto sensor : devices::kAllSensors)
              a[devices::sensor_index(sensor)] = j["samples"].value(devices::sensor_name(sensor), uint64_t{0});
            sum.announced = a;
            sum.publisher_dropped = j.value("dropped", uint64_t{0});
            if (j.contains("orientation")) sum.orientation.announced = j["orientation"].get<uint64_t>();
            if (j.contains("health")) sum.health.announced = j["health"].get<uint64_t>();
          } else {
            sum.publisher_lost = true;  // or a broker restart: more samples cancel it
          }
          end_by = std::chrono::steady_clock::now() + (sum.publisher_lost ? kWillGrace : kEndGrace);
          break;
        }
        case Received::Kind::Orientation: {
          auto m = decode_orientation(r.payload);
          if (!m) {
            ++sum.undecodable;
            break;
          }
          side_message(sum.orientation, orientation_seen, "orientation", m->seq, encode_json(*m));
          break;
        }
        case Received::Kind::Health: {
          auto m = decode_health(r.payload);
          if (!m) {
            ++sum.undecodable;
            break;
          }
          if (m->final) sum.final_health = *m;
          side_message(sum.health, health_seen, "health", m->seq, encode_json(*m));
          break;
        }
      }
    }
  }
  if (!writer) IMULAB_TRY(open_writer());  // an empty recording says nothing came
  for (const auto& e : early) IMULAB_TRY(write(e));
  for (size_t i = 0; i < 3; ++i) IMULAB_TRY(drain(i, true));
  if (sum.announced)
    for (size_t i = 0; i < 3; ++i)
      if ((*sum.announced)[i] > next[i]) sum.missing[i] += (*sum.announced)[i] - next[i];
  for (auto* m : {&sum.orientation, &sum.health})
    if (m->announced && *m->announced > m->received) m->missing = *m->announced - m->received;
  sum.reconnects = sub->reconnects();
  IMULAB_TRY(writer->close());
  if (messages_file.is_open()) {
    messages_file.close();
    if (!messages_file) {
      Error e = make_error(ErrorKind::Io, "cannot write the file", errno);
      e.device = messages_out;
      return e;
    }
  }
  return sum;
}

}  // namespace imulab::mqtt
