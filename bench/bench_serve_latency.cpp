// Sample-to-client latency of imulab serve (issue 7: "a benchmark of the
// latency from sample to browser at 100 Hz; goal: under 50 ms at the 99th
// percentile on the emulated stick"). The live path of `imulab serve`
// (src/serve run_live: the emulated stick in real time, the 100 Hz
// ADXL345 and 125 Hz ITG-3200 through the ring and the Processor with the
// EKF, frames every 20 ms) streams to a WebSocket client over loopback; for
// every sample the client receives, latency = the clock at receipt − the
// sample's acquisition stamp (the same CLOCK_MONOTONIC clock). The browser
// is measured by bench_serve_browser.mjs (the page's own recorder), with
// this program's --connect mode below as its baseline.
//
// Baseline, measured in the same run: the loopback WebSocket round trip of
// a ping message to the same server (what the transport alone costs), so
// the ratio says how much the frame schedule and the processing add.
//   bench_serve_latency [--seconds 20] [--clients 1]
//
// With --connect PORT it starts nothing and is one client of a running
// `imulab serve` instead: the C++ baseline of bench_serve_browser.mjs, in the
// same run as the browser. Its clock is then the wall clock mapped as the
// page maps it (hello's realtime_offset_s, PROTOCOL.md): latency =
// CLOCK_REALTIME at receipt − (t_s + offset). It prints one JSON line.
//   bench_serve_latency --connect PORT [--seconds 20]
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <nlohmann/json.hpp>
#include <thread>
#include <vector>

#include "devices/probe/probe.hpp"
#include "devices/stick/sensor_stick.hpp"
#include "serve/motion.hpp"
#include "serve/protocol.hpp"
#include "serve/server.hpp"
#include "serve/stream.hpp"
#include "sim/stick.hpp"
#include "tests/serve/ws_client.hpp"

using namespace imulab;
using nlohmann::json;

namespace {

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t i = std::min(v.size() - 1, static_cast<std::size_t>(p / 100.0 * static_cast<double>(v.size())));
  return v[i];
}

json summary(const std::vector<double>& v) {
  return {{"n", v.size()},
          {"p50_ms", percentile(v, 50)},
          {"p90_ms", percentile(v, 90)},
          {"p99_ms", percentile(v, 99)},
          {"max_ms", percentile(v, 100)}};
}

// One client of a running server for `seconds`, on the wall clock.
int connect_mode(uint16_t port, double seconds) {
  const auto wall_s = [] {
    return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  };
  try {
    serve::testing::WsClient c(port);
    const json hello = json::parse(c.read());
    if (!hello.contains("realtime_offset_s") || !hello["realtime_offset_s"].is_number()) {
      std::fprintf(stderr, "bench_serve_latency: the hello has no realtime_offset_s (a replay, or an older server)\n");
      return 2;
    }
    const double offset_s = hello["realtime_offset_s"].get<double>();
    std::vector<double> accel_ms, gyro_ms;
    const double end = wall_s() + seconds;
    while (wall_s() < end) {
      const std::string text = c.read();
      const double now_s = wall_s();
      const json f = json::parse(text);
      if (f["type"] != "frame") continue;
      for (const auto& s : f["accel"]) accel_ms.push_back((now_s - (s[0].get<double>() + offset_s)) * 1e3);
      for (const auto& s : f["gyro"]) gyro_ms.push_back((now_s - (s[0].get<double>() + offset_s)) * 1e3);
    }
    c.close();
    const json out = {{"client", "c++ beast"}, {"seconds", seconds}, {"accel", summary(accel_ms)}, {"gyro", summary(gyro_ms)}};
    std::printf("%s\n", out.dump().c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_serve_latency: client of port %u: %s\n", static_cast<unsigned>(port), e.what());
    return 3;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 20.0;
  int clients = 1;
  int connect_port = -1;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (std::strcmp(argv[i], "--seconds") == 0) seconds = std::atof(argv[i + 1]);
    else if (std::strcmp(argv[i], "--clients") == 0) clients = std::atoi(argv[i + 1]);
    else if (std::strcmp(argv[i], "--connect") == 0) connect_port = std::atoi(argv[i + 1]);
  }
  if (connect_port > 0 && connect_port < 65536) return connect_mode(static_cast<uint16_t>(connect_port), seconds);
  MonotonicClock clock = MonotonicClock::since_now();
  sim::StickConfig sc;
  sim::EmulatedStick emulated(sc, clock);
  emulated.physics().set_motion(std::make_shared<serve::SlowTumble>());
  const auto probe = devices::probe_sensor_stick(emulated.bus());
  std::vector<std::string> notes;
  auto stick = devices::SensorStick::open(emulated.bus(), clock, probe, devices::StickConfig{}, notes);
  if (!stick) {
    std::fprintf(stderr, "%s\n", stick.error().to_string().c_str());
    return 3;
  }
  auto& st = **stick;
  processing::Options po;
  po.gyro_period_s = to_seconds(st.gyro()->config().sample_period());
  po.fusion_filter = "ekf";
  auto processor = processing::Processor::create(po);
  if (!processor) {
    std::fprintf(stderr, "%s\n", processor.error().to_string().c_str());
    return 2;
  }
  serve::Handlers h;
  h.hello = [] { return serve::hello_json({}); };
  h.on_message = [&clock](std::string_view text) -> std::optional<std::string> {
    auto m = serve::parse_client_message(text);
    if (!m) return serve::error_json(m.error().message);
    return serve::pong_json(m->value, to_seconds(clock.now()));
  };
  serve::ServerOptions so;
  so.port = 0;
  auto server = serve::Server::start(so, h);
  if (!server) {
    std::fprintf(stderr, "%s\n", server.error().to_string().c_str());
    return 3;
  }
  const uint16_t port = (*server)->port();

  // Baseline: 2000 ping round trips on an idle server.
  std::vector<double> rtt_ms;
  {
    serve::testing::WsClient c(port);
    c.read();  // hello
    for (int i = 0; i < 2000; ++i) {
      const Nanos t0 = clock.now();
      c.write(R"({"type":"ping","version":1,"id":)" + std::to_string(i) + "}");
      c.read();
      rtt_ms.push_back(to_seconds(clock.now() - t0) * 1e3);
    }
    c.close();
  }

  // The live stream, `clients` readers; latency over every accelerometer
  // (100 Hz) and gyroscope sample the first reader receives.
  std::vector<double> accel_ms, gyro_ms;
  std::atomic<bool> done{false};
  std::vector<std::thread> readers;
  for (int k = 0; k < clients; ++k)
    readers.emplace_back([&, k] {
      try {
        serve::testing::WsClient c(port);
        c.read();
        while (!done) {
          const std::string text = c.read();
          const double now_s = to_seconds(clock.now());
          if (k != 0) continue;
          const json f = json::parse(text);
          if (f["type"] != "frame") continue;
          for (const auto& s : f["accel"]) accel_ms.push_back((now_s - s[0].get<double>()) * 1e3);
          for (const auto& s : f["gyro"]) gyro_ms.push_back((now_s - s[0].get<double>()) * 1e3);
        }
      } catch (const std::exception&) {
      }
    });
  for (int i = 0; i < 200 && (*server)->stats().clients < static_cast<std::size_t>(clients); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  serve::LiveOptions lo;
  lo.duration = from_seconds(seconds);
  serve::Server* srv = server->get();
  auto r = serve::run_live(
      clock, {st.accel(), st.gyro(), st.hmc5883l(), st.qmc5883l()}, std::move(*processor), "ekf", lo,
      [srv](std::string f) { srv->broadcast(std::move(f)); }, {});
  done = true;
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  srv->stop();
  for (auto& t : readers) t.join();
  if (!r) {
    std::fprintf(stderr, "%s\n", r.error().to_string().c_str());
    return 3;
  }
  const double rtt50 = percentile(rtt_ms, 50), rtt99 = percentile(rtt_ms, 99);
  std::printf("bench_serve_latency: %.0f s of the emulated stick in real time, %d client(s), frames every 20 ms\n",
              seconds, clients);
  std::printf("  baseline: loopback WebSocket ping round trip  p50 %7.3f ms  p99 %7.3f ms  (%zu)\n", rtt50, rtt99,
              rtt_ms.size());
  for (const auto& [name, v] : {std::pair{"accelerometer 100 Hz", &accel_ms}, std::pair{"gyroscope 125 Hz", &gyro_ms}}) {
    const double p50 = percentile(*v, 50), p99 = percentile(*v, 99), mx = percentile(*v, 100);
    std::printf("  sample to client, %-20s p50 %7.3f ms  p99 %7.3f ms  max %7.3f ms  (%zu samples)  "
                "ratio to baseline p50 %.1f x, p99 %.1f x  goal p99 < 50 ms: %s\n",
                name, p50, p99, mx, v->size(), p50 / rtt50, p99 / rtt99, p99 < 50.0 ? "met" : "NOT met");
  }
  std::printf("  server: %llu frames, %llu dropped\n", static_cast<unsigned long long>(r->frames),
              static_cast<unsigned long long>(srv->stats().frames_dropped));
  return 0;
}
