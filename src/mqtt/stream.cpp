#include "mqtt/stream.hpp"

#include <unistd.h>

#include <cstdio>
#include <nlohmann/json.hpp>

#include "record/codec.hpp"
#include "record/writer.hpp"

namespace imulab::mqtt {
namespace {

constexpr Nanos kHealthPeriod = std::chrono::seconds(1);  // of sample time
// After the publisher's clean offline status: how long samples still in
// flight may take (they come first on one connection, this is a margin).
constexpr auto kEndGrace = std::chrono::seconds(3);
// After a last will: mosquitto also publishes it when the broker itself
// stops (measured, 2.0.11); the publisher reconnects within its 8 s backoff.
constexpr auto kWillGrace = std::chrono::seconds(12);

nlohmann::json counters_json(const devices::DeviceCounters& c) {
  return {{"samples", c.samples},       {"bus_errors", c.bus_errors},
          {"not_ready", c.not_ready},   {"saturated", c.saturated},
          {"overflows", c.overflows},   {"config_checks", c.config_checks},
          {"config_mismatches", c.config_mismatches}, {"reconfigurations", c.reconfigurations}};
}

}  // namespace

Result<std::unique_ptr<Stream>> Stream::start(const std::string& url_text, const record::Header& header,
                                              bool wait_when_full, std::string command) {
  IMULAB_TRY_ASSIGN(Url url, parse_url(url_text));
  PublisherOptions po;
  po.wait_when_full = wait_when_full;
  IMULAB_TRY_ASSIGN(auto publisher, Publisher::start(url, header, po));
  std::unique_ptr<Stream> s(new Stream());
  s->publisher_ = std::move(publisher);
  s->command_ = std::move(command);
  std::fprintf(stderr, "imulab %s: publishing to mqtt://%s:%d/%s (%s, QoS %d)\n", s->command_.c_str(), url.host.c_str(),
               url.port, url.topic.c_str(), url.format == Format::Binary ? "binary" : "JSON", url.qos);
  return s;
}

void Stream::feed(const record::SampleRecord& sample) {
  publisher_->publish_sample(sample);
  last_[devices::sensor_index(sample.sensor)] = sample;
  const Nanos t = sample.sample.t;
  if (last_health_.count() >= 0 && t - last_health_ < kHealthPeriod) return;
  last_health_ = t;
  nlohmann::json h;
  h["t_ns"] = t.count();
  for (auto sensor : devices::kAllSensors) {
    const auto& l = last_[devices::sensor_index(sensor)];
    if (!l) continue;
    auto& j = h["sensors"][devices::sensor_name(sensor)];
    j["counters"] = counters_json(l->sample.counters);
    j["acq_seq"] = l->sequence;
  }
  const auto st = publisher_->stats();
  h["publisher"] = {{"published", st.published},
                    {"acknowledged", st.acknowledged},
                    {"dropped", st.dropped_queue_full + st.dropped_errors},
                    {"reconnects", st.reconnects}};
  publisher_->publish_health(h.dump());
}

PublisherStats Stream::finish() {
  if (finished_) return publisher_->stats();
  finished_ = true;
  const PublisherStats st = publisher_->finish(std::chrono::seconds(5));
  const uint64_t offered = st.offered[0] + st.offered[1] + st.offered[2];
  std::fprintf(stderr,
               "imulab %s: mqtt: %llu samples offered, %llu messages published, %llu acknowledged, %llu dropped "
               "(queue full), %llu refused%s%s, %llu reconnects\n",
               command_.c_str(), static_cast<unsigned long long>(offered),
               static_cast<unsigned long long>(st.published), static_cast<unsigned long long>(st.acknowledged),
               static_cast<unsigned long long>(st.dropped_queue_full), static_cast<unsigned long long>(st.dropped_errors),
               st.last_error.empty() ? "" : " (last: ", st.last_error.empty() ? "" : (st.last_error + ")").c_str(),
               static_cast<unsigned long long>(st.reconnects));
  if (st.acknowledged < st.published)
    std::fprintf(stderr, "imulab %s: mqtt: %llu messages not acknowledged by the broker when it stopped waiting\n",
                 command_.c_str(), static_cast<unsigned long long>(st.published - st.acknowledged));
  return st;
}

bool SubscribeSummary::complete() const {
  if (!clean_end || publisher_dropped != 0 || undecodable != 0) return false;
  for (size_t i = 0; i < 3; ++i)
    if (missing[i] != 0) return false;
  return true;
}

std::string to_text(const SubscribeSummary& s, const std::string& prefix) {
  std::string out;
  for (auto sensor : devices::kAllSensors) {
    const size_t i = devices::sensor_index(sensor);
    out += prefix + ": " + devices::sensor_name(sensor) + ": " + std::to_string(s.received[i]) + " samples, " +
           std::to_string(s.missing[i]) + " missing, " + std::to_string(s.duplicates[i]) + " duplicates skipped" +
           (s.announced ? ", " + std::to_string((*s.announced)[i]) + " announced by the publisher" : "") + "\n";
  }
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
                                           const std::function<bool()>& should_stop) {
  IMULAB_TRY_ASSIGN(Url url, parse_url(url_text));
  const std::string id = "imulab-rec-" + std::to_string(getpid()) + "-" +
                         std::to_string(std::chrono::steady_clock::now().time_since_epoch().count());
  IMULAB_TRY_ASSIGN(auto sub, Subscriber::start(url, id));
  std::fprintf(stderr, "imulab record: subscribed to mqtt://%s:%d/%s as %s\n", url.host.c_str(), url.port,
               url.topic.c_str(), id.c_str());
  SubscribeSummary sum;
  std::array<uint64_t, 3> next{};
  std::array<bool, 3> seen{};
  std::optional<record::Header> header;
  std::unique_ptr<record::RecordingWriter> writer;
  std::vector<SampleMessage> early;  // samples before any header (none on one connection; kept in case)
  const auto started = std::chrono::steady_clock::now();
  std::optional<std::chrono::steady_clock::time_point> end_by;

  auto write = [&](const SampleMessage& m) -> Status {
    const size_t i = devices::sensor_index(m.sample.sensor);
    if (seen[i] && m.seq < next[i]) {
      ++sum.duplicates[i];
      return {};
    }
    // The first message of a sensor must be seq 0: a subscriber that joined
    // late has missed the ones before.
    if (m.seq > next[i]) sum.missing[i] += m.seq - next[i];
    seen[i] = true;
    next[i] = m.seq + 1;
    ++sum.received[i];
    return writer->append(m.sample);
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
          } else {
            sum.publisher_lost = true;  // or a broker restart: more samples cancel it
          }
          end_by = std::chrono::steady_clock::now() + (sum.publisher_lost ? kWillGrace : kEndGrace);
          break;
        }
        case Received::Kind::Health: break;
      }
    }
  }
  if (!writer) IMULAB_TRY(open_writer());  // an empty recording says nothing came
  for (const auto& e : early) IMULAB_TRY(write(e));
  if (sum.announced)
    for (size_t i = 0; i < 3; ++i)
      if ((*sum.announced)[i] > next[i]) sum.missing[i] += (*sum.announced)[i] - next[i];
  sum.reconnects = sub->reconnects();
  IMULAB_TRY(writer->close());
  return sum;
}

}  // namespace imulab::mqtt
