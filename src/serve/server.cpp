#include "serve/server.hpp"

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <mutex>
#include <thread>
#include <vector>

#include "web/assets.hpp"

namespace imulab::serve {

namespace net = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = net::ip::tcp;

Route route_request(std::string_view method, std::string_view target) {
  Route r;
  if (method != "GET" && method != "HEAD") {
    r.status = 405;
    r.body = "only GET and HEAD\n";
    return r;
  }
  if (target == "/ws") {
    r.status = 426;
    r.body = "a WebSocket upgrade is expected here\n";
    return r;
  }
  // The name is taken as it is: no percent-decoding, no normalisation, no
  // query string, so "/../x", "/%2e%2e/x" and "/serve.js?v=1" all name
  // nothing (find_asset knows only its own exact names).
  const std::string_view name = target == "/" ? std::string_view("index.html")
                                : target.size() > 1 && target[0] == '/' ? target.substr(1)
                                                                        : std::string_view();
  if (!name.empty())
    if (auto a = web::find_asset(name)) {
      r.status = 200;
      r.content_type = a->content_type;
      r.body = a->bytes;
      return r;
    }
  r.status = 404;
  r.body = "not found\n";
  return r;
}

bool origin_allowed(std::string_view origin, std::string_view host) {
  if (origin.empty()) return true;
  constexpr std::string_view scheme = "http://";
  return origin.size() == scheme.size() + host.size() && origin.substr(0, scheme.size()) == scheme &&
         origin.substr(scheme.size()) == host && !host.empty();
}

class WsSession;

struct Server::Impl {
  ServerOptions options;
  Handlers handlers;
  net::io_context ioc{1};
  tcp::acceptor acceptor{ioc};
  std::thread thread;
  std::string address;
  uint16_t port = 0;
  mutable std::mutex mutex;  // guards everything below and each session's queue and flags
  std::vector<std::shared_ptr<WsSession>> sessions;
  ServerStats counters;
  uint64_t dropped_by_closed = 0;
  bool stopped = false;

  void do_accept();
  void add(const std::shared_ptr<WsSession>& s);
  void remove(const WsSession* s);
  void enqueue(const std::shared_ptr<WsSession>& s, Frame f);
};

// One WebSocket client: a read loop (control messages) and a write loop
// draining its FrameQueue one frame at a time.
class WsSession : public std::enable_shared_from_this<WsSession> {
 public:
  WsSession(tcp::socket socket, Server::Impl& server) : ws_(std::move(socket)), server_(server), queue_(server.options.queue) {}

  void run(http::request<http::string_body> req) {
    beast::get_lowest_layer(ws_).expires_never();
    // Handshake 30 s; a client silent for 300 s (not even a pong) is closed.
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.read_message_max(server_.options.max_request_bytes);
    ws_.text(true);
    ws_.async_accept(req, [self = shared_from_this()](beast::error_code ec) { self->on_accept(ec); });
  }

  void close_socket() {
    beast::error_code ec;
    beast::get_lowest_layer(ws_).socket().shutdown(tcp::socket::shutdown_both, ec);
    beast::get_lowest_layer(ws_).socket().close(ec);
  }

  FrameQueue& queue() { return queue_; }  // under server.mutex
  bool writing = false;                   // under server.mutex
  bool closed = false;                    // under server.mutex

  void write_next() {
    {
      std::lock_guard lock(server_.mutex);
      current_ = closed ? nullptr : queue_.pop();
      if (!current_) {
        writing = false;
        return;
      }
    }
    ws_.async_write(net::buffer(*current_), [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) return self->finish();
      self->write_next();
    });
  }

 private:
  void on_accept(beast::error_code ec) {
    if (ec) return;
    auto self = shared_from_this();
    server_.add(self);
    if (server_.handlers.hello) server_.enqueue(self, std::make_shared<const std::string>(server_.handlers.hello()));
    do_read();
  }

  void do_read() {
    ws_.async_read(buffer_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) return self->finish();
      self->on_message();
    });
  }

  void on_message() {
    const std::string text = beast::buffers_to_string(buffer_.data());
    buffer_.consume(buffer_.size());
    if (server_.handlers.on_message)
      if (auto reply = server_.handlers.on_message(text))
        server_.enqueue(shared_from_this(), std::make_shared<const std::string>(std::move(*reply)));
    do_read();
  }

  void finish() {
    server_.remove(this);
    close_socket();
  }

  websocket::stream<beast::tcp_stream> ws_;
  beast::flat_buffer buffer_;
  Server::Impl& server_;
  FrameQueue queue_;
  Frame current_;  // the frame being written (kept alive until the write completes)
};

// One HTTP connection (keep-alive): an asset per request, or the hand-over
// to a WebSocket session.
class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket socket, Server::Impl& server) : stream_(std::move(socket)), server_(server) {}
  void run() { do_read(); }

 private:
  void do_read() {
    parser_.emplace();
    parser_->header_limit(static_cast<uint32_t>(server_.options.max_request_bytes));
    parser_->body_limit(server_.options.max_request_bytes);
    stream_.expires_after(std::chrono::seconds(30));
    http::async_read(stream_, buffer_, *parser_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      self->on_read(ec);
    });
  }

  void on_read(beast::error_code ec) {
    if (ec) {  // end of stream, timeout, or a request over the limits: close
      beast::error_code ignored;
      stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
      return;
    }
    http::request<http::string_body> req = parser_->release();
    {
      std::lock_guard lock(server_.mutex);
      ++server_.counters.http_requests;
    }
    if (websocket::is_upgrade(req) && req.target() == "/ws") {
      const auto origin = req[http::field::origin];
      const auto host = req[http::field::host];
      if (!origin_allowed(std::string_view(origin.data(), origin.size()), std::string_view(host.data(), host.size())))
        return reply(req, 403, "text/plain; charset=utf-8", "WebSocket from another origin refused\n");
      {
        std::lock_guard lock(server_.mutex);
        if (server_.sessions.size() >= server_.options.max_clients) {
          ++server_.counters.clients_refused;
          return reply(req, 503, "text/plain; charset=utf-8", "too many clients\n");
        }
      }
      stream_.expires_never();
      std::make_shared<WsSession>(stream_.release_socket(), server_)->run(std::move(req));
      return;
    }
    const auto method = req.method_string();
    const auto target = req.target();
    const Route r = route_request(std::string_view(method.data(), method.size()),
                                  std::string_view(target.data(), target.size()));
    if (r.status == 404) {
      std::lock_guard lock(server_.mutex);
      ++server_.counters.http_not_found;
    }
    reply(req, r.status, r.content_type, r.body);
  }

  void reply(const http::request<http::string_body>& req, unsigned status, std::string_view type,
             std::string_view body) {
    auto res = std::make_shared<http::response<http::string_body>>(static_cast<http::status>(status), req.version());
    res->set(http::field::server, "imulab serve");
    res->set(http::field::content_type, beast::string_view(type.data(), type.size()));
    res->set(http::field::cache_control, "no-store");
    res->set("X-Content-Type-Options", "nosniff");
    res->keep_alive(req.keep_alive());
    if (req.method() == http::verb::head) {
      res->content_length(body.size());
    } else {
      res->body().assign(body.data(), body.size());
      res->prepare_payload();
    }
    http::async_write(stream_, *res, [self = shared_from_this(), res](beast::error_code ec, std::size_t) {
      if (ec) return;
      if (res->need_eof()) {
        beast::error_code ignored;
        self->stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
        return;
      }
      self->do_read();
    });
  }

  beast::tcp_stream stream_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  Server::Impl& server_;
};

void Server::Impl::do_accept() {
  acceptor.async_accept(ioc, [this](beast::error_code ec, tcp::socket socket) {
    if (!ec) std::make_shared<HttpSession>(std::move(socket), *this)->run();
    if (acceptor.is_open()) do_accept();
  });
}

void Server::Impl::add(const std::shared_ptr<WsSession>& s) {
  std::lock_guard lock(mutex);
  sessions.push_back(s);
  ++counters.clients_total;
}

void Server::Impl::remove(const WsSession* s) {
  std::lock_guard lock(mutex);
  for (auto it = sessions.begin(); it != sessions.end(); ++it)
    if (it->get() == s) {
      (*it)->closed = true;
      dropped_by_closed += (*it)->queue().dropped();
      sessions.erase(it);
      return;
    }
}

void Server::Impl::enqueue(const std::shared_ptr<WsSession>& s, Frame f) {
  {
    std::lock_guard lock(mutex);
    if (s->closed) return;
    s->queue().push(std::move(f));
    counters.max_queued_bytes = std::max(counters.max_queued_bytes, s->queue().bytes());
    if (s->writing) return;
    s->writing = true;
  }
  net::post(ioc, [s] { s->write_next(); });
}

Server::Server(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

Server::~Server() { stop(); }

Result<std::unique_ptr<Server>> Server::start(const ServerOptions& options, Handlers handlers) {
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  impl->handlers = std::move(handlers);
  beast::error_code ec;
  const auto addr = net::ip::make_address(options.bind, ec);
  if (ec) return make_error(ErrorKind::InvalidArgument, "--bind '" + options.bind + "' is not an IP address");
  const tcp::endpoint endpoint{addr, options.port};
  auto fail = [&](const char* what) {
    Error e = make_error(ErrorKind::Io, std::string(what) + ": " + ec.message());
    e.device = options.bind + ":" + std::to_string(options.port);
    return e;
  };
  impl->acceptor.open(endpoint.protocol(), ec);
  if (ec) return fail("cannot open a socket");
  impl->acceptor.set_option(net::socket_base::reuse_address(true), ec);
  impl->acceptor.bind(endpoint, ec);
  if (ec) return fail("cannot bind");
  impl->acceptor.listen(net::socket_base::max_listen_connections, ec);
  if (ec) return fail("cannot listen");
  impl->port = impl->acceptor.local_endpoint().port();
  impl->address = addr.to_string();
  impl->do_accept();
  Impl* raw = impl.get();
  impl->thread = std::thread([raw] { raw->ioc.run(); });
  return std::unique_ptr<Server>(new Server(std::move(impl)));
}

uint16_t Server::port() const { return impl_->port; }
const std::string& Server::address() const { return impl_->address; }

void Server::broadcast(std::string frame) {
  auto f = std::make_shared<const std::string>(std::move(frame));
  std::vector<std::shared_ptr<WsSession>> sessions;
  {
    std::lock_guard lock(impl_->mutex);
    if (impl_->stopped) return;
    ++impl_->counters.frames_broadcast;
    sessions = impl_->sessions;
  }
  for (auto& s : sessions) impl_->enqueue(s, f);
}

ServerStats Server::stats() const {
  std::lock_guard lock(impl_->mutex);
  ServerStats s = impl_->counters;
  s.clients = impl_->sessions.size();
  s.frames_dropped = impl_->dropped_by_closed;
  s.queued_bytes = 0;
  for (const auto& c : impl_->sessions) {
    s.frames_dropped += c->queue().dropped();
    s.queued_bytes += c->queue().bytes();
  }
  return s;
}

void Server::stop() {
  if (!impl_) return;
  {
    std::lock_guard lock(impl_->mutex);
    if (impl_->stopped) return;
    impl_->stopped = true;
  }
  Impl* impl = impl_.get();
  net::post(impl->ioc, [impl] {
    beast::error_code ec;
    impl->acceptor.close(ec);
    std::vector<std::shared_ptr<WsSession>> sessions;
    {
      std::lock_guard lock(impl->mutex);
      sessions = impl->sessions;
    }
    for (auto& s : sessions) s->close_socket();
    impl->ioc.stop();
  });
  if (impl->thread.joinable()) impl->thread.join();
  std::lock_guard lock(impl->mutex);
  impl->sessions.clear();
}

}  // namespace imulab::serve
