// The server of imulab serve (issue 7): only the embedded assets by exact
// name, 404 for anything else (traversal, encoded traversal, unknown), a
// WebSocket stream to 20 clients at once, and a client that never reads
// held to its queue's bound without stalling the others.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "serve/frame_queue.hpp"
#include "serve/protocol.hpp"
#include "serve/server.hpp"
#include "tests/serve/ws_client.hpp"
#include "web/assets.hpp"

namespace imulab::serve {
namespace {

using nlohmann::json;
using testing::http_get;
using testing::WsClient;

std::unique_ptr<Server> start(ServerOptions o = {}, Handlers h = {}) {
  o.port = 0;  // a free port
  if (!h.hello) h.hello = [] { return std::string(R"({"type":"hello","version":1})"); };
  auto s = Server::start(o, std::move(h));
  EXPECT_TRUE(s.ok()) << (s.ok() ? "" : s.error().to_string());
  return s.ok() ? std::move(*s) : nullptr;
}

TEST(ServeRoute, ServesEmbeddedAssetsByExactName) {
  const Route index = route_request("GET", "/");
  EXPECT_EQ(index.status, 200u);
  EXPECT_EQ(index.content_type, "text/html; charset=utf-8");
  EXPECT_NE(index.body.find("serve.js"), std::string_view::npos);
  const Route js = route_request("GET", "/serve.js");
  EXPECT_EQ(js.status, 200u);
  EXPECT_EQ(js.content_type, web::find_asset("serve.js")->content_type);
  EXPECT_EQ(js.content_type.substr(0, 15), "text/javascript");
  EXPECT_EQ(js.body, web::find_asset("serve.js")->bytes);
  EXPECT_EQ(route_request("HEAD", "/serve.css").status, 200u);
}

TEST(ServeRoute, RefusesTraversalEncodedTraversalAndUnknownNames) {
  for (const char* target : {"/../CMakeLists.txt", "/../../../../etc/passwd", "/%2e%2e/%2e%2e/etc/passwd",
                             "/..%2f..%2fetc%2fpasswd", "/%2E%2E%5C..%5Cetc", "//etc/passwd", "/./index.html",
                             "/static/index.html", "/index.html/", "/serve.js?v=1", "/serve.js%00", "/nothing",
                             "index.html", "", "/ws/", "/web/static/index.html"}) {
    const Route r = route_request("GET", target);
    EXPECT_EQ(r.status, 404u) << target;
    EXPECT_EQ(r.body, "not found\n") << target;
  }
  EXPECT_EQ(route_request("POST", "/").status, 405u);
  EXPECT_EQ(route_request("PUT", "/serve.js").status, 405u);
  EXPECT_EQ(route_request("GET", "/ws").status, 426u);
}

TEST(ServeRoute, WebSocketOnlyFromThisServersPages) {
  EXPECT_TRUE(origin_allowed("", "127.0.0.1:8080"));
  EXPECT_TRUE(origin_allowed("http://127.0.0.1:8080", "127.0.0.1:8080"));
  EXPECT_FALSE(origin_allowed("http://evil.example", "127.0.0.1:8080"));
  EXPECT_FALSE(origin_allowed("http://127.0.0.1:8081", "127.0.0.1:8080"));
  EXPECT_FALSE(origin_allowed("https://127.0.0.1:8080", "127.0.0.1:8080"));
  EXPECT_FALSE(origin_allowed("http://", ""));
}

TEST(ServeServer, OverTheSocketOnlyAssetsAnswer) {
  auto server = start();
  ASSERT_TRUE(server);
  const auto index = http_get(server->port(), "/");
  EXPECT_EQ(index.status, 200u);
  EXPECT_EQ(index.body, std::string(web::find_asset("index.html")->bytes));
  for (const char* target : {"/../../../../etc/passwd", "/%2e%2e/%2e%2e/%2e%2e/etc/passwd", "/..%2F..%2Fetc%2Fpasswd",
                             "/nope.js"}) {
    const auto r = http_get(server->port(), target);
    EXPECT_EQ(r.status, 404u) << target;
    EXPECT_EQ(r.body.find("root:"), std::string::npos) << target;
  }
  EXPECT_EQ(http_get(server->port(), "/", testing::http::verb::delete_).status, 405u);
  EXPECT_EQ(server->stats().http_not_found, 4u);
}

TEST(ServeServer, RefusesAWebSocketFromAnotherOrigin) {
  auto server = start();
  ASSERT_TRUE(server);
  EXPECT_ANY_THROW(WsClient(server->port(), "http://evil.example"));
  WsClient ok(server->port(), "http://127.0.0.1:" + std::to_string(server->port()));
  EXPECT_EQ(json::parse(ok.read())["type"], "hello");
}

TEST(ServeFrameQueue, DropsTheOldestWithinFramesAndBytes) {
  FrameQueue q({4, 100});
  for (int i = 0; i < 10; ++i) q.push(std::make_shared<const std::string>(std::to_string(i)));
  EXPECT_EQ(q.size(), 4u);
  EXPECT_EQ(q.dropped(), 6u);
  EXPECT_EQ(*q.pop(), "6");  // the newest four are kept
  q.push(std::make_shared<const std::string>(std::string(60, 'a')));
  q.push(std::make_shared<const std::string>(std::string(60, 'b')));  // 5 frames, 123 bytes: "7" "8" "9" and the a's go
  EXPECT_LE(q.bytes(), 100u);
  EXPECT_EQ(q.pop()->front(), 'b');
  q.push(std::make_shared<const std::string>(std::string(101, 'c')));  // alone over the limit
  EXPECT_TRUE(q.empty());
  EXPECT_EQ(q.dropped(), 6u + 4u + 1u);
}

TEST(ServeProtocol, ClientMessagesAreChecked) {
  auto err = [](const char* text) {
    auto m = parse_client_message(text);
    return m.ok() ? std::string("accepted") : m.error().message;
  };
  EXPECT_EQ(err("{"), "message refused: not JSON");
  EXPECT_EQ(err("[1,2]"), "message refused: not a JSON object");
  EXPECT_EQ(err(R"({"type":"control","action":"play"})"), "message refused: \"version\" must be 1");
  EXPECT_EQ(err(R"({"type":"control","version":2,"action":"play"})"), "message refused: \"version\" must be 1");
  EXPECT_EQ(err(R"({"type":"shell","version":1})"), "message refused: \"type\" must be \"ping\" or \"control\"");
  EXPECT_NE(err(R"({"type":"control","version":1,"action":"rm"})").find("\"action\" must be one of"), std::string::npos);
  EXPECT_EQ(err(R"({"type":"control","version":1,"action":"seek"})"), "message refused: \"position_s\" must be a number");
  EXPECT_EQ(err(R"({"type":"control","version":1,"action":"seek","position_s":"3"})"),
            "message refused: \"position_s\" must be a number");
  EXPECT_EQ(err(R"({"type":"control","version":1,"action":"seek","position_s":-1})"),
            "message refused: \"position_s\" must be within [0.0, 1000000000.0]");
  EXPECT_EQ(err(R"({"type":"control","version":1,"action":"speed","speed":1e400})"), "message refused: not JSON");
  EXPECT_EQ(err(R"({"type":"control","version":1,"action":"speed","speed":50})"),
            "message refused: \"speed\" must be within [0.1, 20.0]");
  auto seek = parse_client_message(R"({"type":"control","version":1,"action":"seek","position_s":2.5})");
  ASSERT_TRUE(seek.ok());
  EXPECT_EQ(seek->kind, ClientMessage::Kind::Seek);
  EXPECT_EQ(seek->value, 2.5);
}

// The clock mapping a page uses for its latency (PROTOCOL.md `hello`):
// realtime_offset_s = CLOCK_REALTIME − the stream's clock. Truth: a
// VirtualClock held at a known time (the offset is then the wall clock
// minus that time, which std::chrono::system_clock reads independently),
// and a MonotonicClock started now (t_s + offset is the wall clock now).
TEST(ServeProtocol, HelloMapsTheStreamClockToTheWallClock) {
  const auto wall_s = [] {
    return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  };
  VirtualClock virtual_clock(from_seconds(1000.0));
  EXPECT_NEAR(realtime_offset_s(virtual_clock), wall_s() - 1000.0, 1e-3);
  virtual_clock.set(from_seconds(3.5e6));
  EXPECT_NEAR(realtime_offset_s(virtual_clock), wall_s() - 3.5e6, 1e-3);

  MonotonicClock live = MonotonicClock::since_now();
  std::this_thread::sleep_for(std::chrono::milliseconds(30));
  const double offset = realtime_offset_s(live);
  const double t_s = to_seconds(live.now());
  EXPECT_GT(t_s, 0.029);
  EXPECT_NEAR(t_s + offset, wall_s(), 1e-3);

  const json with = json::parse(hello_json({}, offset));
  ASSERT_TRUE(with["realtime_offset_s"].is_number());
  EXPECT_NEAR(with["realtime_offset_s"].get<double>(), offset, 1e-6);  // written to the microsecond
  EXPECT_TRUE(json::parse(hello_json({}))["realtime_offset_s"].is_null());  // a replay: no mapping
}

TEST(ServeServer, ABadMessageGetsAnErrorAndTheConnectionGoesOn) {
  Handlers h;
  h.on_message = [](std::string_view text) -> std::optional<std::string> {
    auto m = parse_client_message(text);
    if (!m) return error_json(m.error().message);
    return pong_json(m->value, 0.0);
  };
  auto server = start({}, h);
  ASSERT_TRUE(server);
  WsClient c(server->port());
  EXPECT_EQ(json::parse(c.read())["type"], "hello");
  c.write("not json at all");
  const json e = json::parse(c.read());
  EXPECT_EQ(e["type"], "error");
  EXPECT_EQ(e["message"], "message refused: not JSON");
  // Over max_request_bytes: the server closes this connection (the write
  // itself may already fail, or the read after it).
  EXPECT_ANY_THROW({
    c.write(std::string(100000, '{'));
    c.read();
  });
  WsClient u(server->port());
  u.read();
  EXPECT_ANY_THROW({
    u.write("\xff\xfe not UTF-8");  // a text message must be UTF-8 (RFC 6455 §8.1): closed, 1007
    u.read();
  });
  WsClient d(server->port());  // ... and serves the next
  d.read();
  d.write(R"({"type":"ping","version":1,"id":7})");
  const json p = json::parse(d.read());
  EXPECT_EQ(p["type"], "pong");
  EXPECT_EQ(p["id"], 7.0);
}

// Reads frames "seq N" until it has seen `want` of them (or an error).
struct Reader {
  std::atomic<int> received{0};
  std::atomic<int> last_seq{-1};
  std::atomic<bool> in_order{true};
  std::thread thread;
  void start(uint16_t port, int want) {
    thread = std::thread([this, port, want] {
      try {
        WsClient c(port);
        c.read();  // hello
        while (received < want) {
          const int seq = json::parse(c.read())["seq"].get<int>();
          if (seq <= last_seq) in_order = false;
          last_seq = seq;
          ++received;
        }
        c.close();
      } catch (const std::exception&) {
      }
    });
  }
};

void wait_for_clients(const Server& s, std::size_t n) {
  for (int i = 0; i < 500 && s.stats().clients < n; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
}

TEST(ServeServer, TwentyClientsAllReceiveTheStream) {
  auto server = start();
  ASSERT_TRUE(server);
  constexpr int kClients = 20, kFrames = 200;
  std::vector<Reader> readers(kClients);
  for (auto& r : readers) r.start(server->port(), kFrames);
  wait_for_clients(*server, kClients);
  ASSERT_EQ(server->stats().clients, static_cast<std::size_t>(kClients));
  // 100 frames a second, as the live stream's upper rate, until every client has its 200.
  for (int seq = 0; seq < 2000; ++seq) {
    server->broadcast(json{{"type", "frame"}, {"version", 1}, {"seq", seq}}.dump());
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    bool all = true;
    for (auto& r : readers) all = all && r.received >= kFrames;
    if (all) break;
  }
  for (auto& r : readers) r.thread.join();
  for (auto& r : readers) {
    EXPECT_EQ(r.received, kFrames);
    EXPECT_TRUE(r.in_order);
  }
  EXPECT_EQ(server->stats().frames_dropped, 0u);  // readers that keep up lose nothing
  EXPECT_EQ(server->stats().clients_total, static_cast<uint64_t>(kClients));
}

long rss_kib() {
  std::ifstream f("/proc/self/status");
  std::string key;
  while (f >> key) {
    if (key == "VmRSS:") {
      long v = 0;
      f >> v;
      return v;
    }
    std::getline(f, key);
  }
  return -1;
}

TEST(ServeServer, AClientThatNeverReadsIsBoundedAndStallsNoOne) {
  ServerOptions o;
  o.queue = {64, 512 * 1024};
  auto server = start(o);
  ASSERT_TRUE(server);
  // The stuck client: handshake, then never read; a small receive buffer
  // so the kernel stops taking bytes for it soon.
  WsClient stuck(server->port());
  stuck.socket().set_option(testing::net::socket_base::receive_buffer_size(4096));
  Reader healthy;
  constexpr int kFrames = 3000;
  healthy.start(server->port(), kFrames);
  wait_for_clients(*server, 2);
  const long rss_before = rss_kib();
  // 3000 frames of 16 KiB = 47 MiB offered to each client within ~10 s.
  const std::string pad(16 * 1024, 'x');
  std::vector<double> broadcast_ms;
  for (int seq = 0; seq < kFrames; ++seq) {
    const auto t0 = std::chrono::steady_clock::now();
    server->broadcast(json{{"type", "frame"}, {"version", 1}, {"seq", seq}, {"pad", pad}}.dump());
    broadcast_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    std::this_thread::sleep_for(std::chrono::microseconds(3000));
  }
  for (int i = 0; i < 300 && healthy.received < kFrames; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  const ServerStats s = server->stats();
  const long rss_after = rss_kib();
  // The healthy reader got (nearly) everything, in order, up to the last frame.
  EXPECT_GE(healthy.received, kFrames * 95 / 100);
  EXPECT_EQ(healthy.last_seq, kFrames - 1);
  EXPECT_TRUE(healthy.in_order);
  // The stuck one lost frames, and its queue never held more than its bound.
  EXPECT_GT(s.frames_dropped, 2000u);
  EXPECT_LE(s.max_queued_bytes, o.queue.max_bytes);
  // Memory: the bound is the queue (512 KiB) + one frame in flight + Beast's
  // buffers; 47 MiB went past. Stated bound: RSS grows less than 8 MiB.
  if (IMULAB_MEMORY_IS_MEASURABLE) {
    EXPECT_LT(rss_after - rss_before, 8 * 1024) << "RSS " << rss_before << " -> " << rss_after << " KiB";
  }
  // Never blocked: a broadcast is a copy and a push under a lock. The median
  // is the cost; the worst is this loaded 2-core machine's scheduling (48 ms
  // seen with 4 builds running). Blocked on the stuck client it would never return.
  std::sort(broadcast_ms.begin(), broadcast_ms.end());
  const double median_broadcast_ms = broadcast_ms[broadcast_ms.size() / 2], worst_broadcast_ms = broadcast_ms.back();
  EXPECT_LT(median_broadcast_ms, 2.0);
  EXPECT_LT(worst_broadcast_ms, 500.0);
  std::printf("stuck client: %llu frames dropped, max queue %zu bytes, RSS %+ld KiB, broadcast median %.3f ms, worst %.2f ms\n",
              static_cast<unsigned long long>(s.frames_dropped), s.max_queued_bytes, rss_after - rss_before,
              median_broadcast_ms, worst_broadcast_ms);
  server->stop();
  if (healthy.thread.joinable()) healthy.thread.join();
}

TEST(ServeServer, RefusesClientsBeyondTheLimit) {
  ServerOptions o;
  o.max_clients = 2;
  auto server = start(o);
  ASSERT_TRUE(server);
  WsClient a(server->port()), b(server->port());
  a.read();
  b.read();
  wait_for_clients(*server, 2);
  EXPECT_ANY_THROW(WsClient(server->port()));
  EXPECT_EQ(server->stats().clients_refused, 1u);
}

TEST(ServeServer, APortInUseIsAnErrorNamingIt) {
  auto first = start();
  ASSERT_TRUE(first);
  ServerOptions o;
  o.port = first->port();
  auto second = Server::start(o, {});
  ASSERT_FALSE(second.ok());
  EXPECT_NE(second.error().to_string().find(std::to_string(first->port())), std::string::npos);
  auto bad = Server::start(ServerOptions{"localhost:80"}, {});
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().kind, ErrorKind::InvalidArgument);
}

}  // namespace
}  // namespace imulab::serve
