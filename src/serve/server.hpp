// The HTTP + WebSocket server of `imulab serve` (issue 7), on Boost.Beast.
//  - GET /           → the embedded index.html
//  - GET /NAME       → the embedded asset of exactly that name
//                      (web::find_asset): nothing is decoded, nothing is
//                      looked up on disk, so no path can lead outside the set;
//  - GET /ws         → the WebSocket stream (PROTOCOL.md);
//  - anything else   → 404; a method other than GET/HEAD → 405.
// Every client has its own bounded FrameQueue; broadcast() never blocks and
// never waits for a client (a slow one loses its oldest frames). One I/O
// thread serves every connection; broadcast() may be called from any thread.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "core/result.hpp"
#include "serve/frame_queue.hpp"

namespace imulab::serve {

struct ServerOptions {
  std::string bind = "127.0.0.1";  // loopback by default: the stream is not for the network unless asked
  uint16_t port = 8080;            // 0: any free port (see Server::port)
  std::size_t max_clients = 32;    // WebSocket clients; more are refused with 503
  QueueLimits queue;
  std::size_t max_request_bytes = 8 * 1024;  // an HTTP request or a client message larger than this is refused
};

struct Handlers {
  // The first frame each new WebSocket client receives.
  std::function<std::string()> hello;
  // A text message from a client; the returned frame (an answer or an
  // error) goes to that client only. Called on the I/O thread.
  std::function<std::optional<std::string>(std::string_view)> on_message;
};

struct ServerStats {
  std::size_t clients = 0;           // WebSocket clients connected now
  uint64_t clients_total = 0;        // ever accepted
  uint64_t clients_refused = 0;      // over max_clients
  uint64_t frames_broadcast = 0;
  uint64_t frames_dropped = 0;       // summed over every client, past ones included
  std::size_t queued_bytes = 0;      // held in every client's queue now
  std::size_t max_queued_bytes = 0;  // the most one client's queue has held
  uint64_t http_requests = 0;
  uint64_t http_not_found = 0;
};

// What the server answers to an HTTP request that is not a WebSocket
// upgrade (a pure function, tested alone): "/" is index.html, "/NAME" the
// asset NAME exactly, "/ws" without an upgrade 426, else 404; methods other
// than GET and HEAD 405.
struct Route {
  unsigned status = 404;
  std::string_view content_type = "text/plain; charset=utf-8";
  std::string_view body;
};
Route route_request(std::string_view method, std::string_view target);

// A WebSocket upgrade is accepted from a page of this server only: no
// Origin (a program, not a browser) or an Origin of http://HOST with the
// request's own Host. A page of another site open in the same browser
// could otherwise read the stream and drive the replay (cross-site
// WebSocket hijacking).
bool origin_allowed(std::string_view origin, std::string_view host);

class Server {
 public:
  // Binds and starts the I/O thread. Errors: the address does not parse,
  // the port is taken or not allowed (with the system's reason).
  static Result<std::unique_ptr<Server>> start(const ServerOptions& options, Handlers handlers);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  uint16_t port() const;
  const std::string& address() const;
  // Queues the frame for every connected client.
  void broadcast(std::string frame);
  ServerStats stats() const;
  // Closes every connection and joins the I/O thread (also on destruction).
  void stop();

  struct Impl;

 private:
  explicit Server(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace imulab::serve
