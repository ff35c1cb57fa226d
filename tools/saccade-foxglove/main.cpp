// saccade-foxglove: the live view of a search for Foxglove (docs/live-view.md). Connects to
// saccaded's control socket with its caller's rights, subscribes to the live stream (`live`,
// docs/protocol.md) and serves it as the Foxglove WebSocket protocol on 127.0.0.1:8765; with
// --replay BAG it plays a recorded search instead, at recorded speed.
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <ctime>
#include <iostream>
#include <memory>
#include <string>

#include <boost/asio/io_context.hpp>
#include <boost/asio/local/stream_protocol.hpp>
#include <boost/asio/read_until.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/streambuf.hpp>
#include <boost/asio/write.hpp>
#include <sysexits.h>

#include <CLI/CLI.hpp>

#include "channels.h"
#include "recording/bag_io.h"
#include "replay.h"
#include "server.h"

#ifndef SACCADE_VERSION
#define SACCADE_VERSION "0"
#endif

namespace {

namespace asio = boost::asio;
using saccade::foxglove::json;
namespace fg = saccade::foxglove;

std::int64_t realtimeNs() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

struct Options {
  std::string socket = "/run/saccade/control.sock";
  unsigned port = 8765;
  std::string bind = "127.0.0.1";
  std::string replay;
  double rate_hz = 10;
  double speed = 1;  // --replay: bag seconds per second
};

// The control socket: `live`, then every line it sends, translated and published. Reconnects
// every second while the daemon is away.
class DaemonLink {
 public:
  DaemonLink(asio::io_context& io, fg::Server& server, const Options& o)
      : io_(io), server_(server), o_(o), socket_(io), timer_(io), buffer_(16u << 20) {}

  void start() { connect(); }
  int exitCode() const { return exit_code_; }
  bool connected() const { return connected_; }
  const fg::Translator& translator() const { return translator_; }

 private:
  void connect() {
    boost::system::error_code ec;
    socket_.close(ec);
    socket_ = asio::local::stream_protocol::socket(io_);
    socket_.async_connect(asio::local::stream_protocol::endpoint(o_.socket), [this](boost::system::error_code e) {
      if (e) {
        if (!warned_)
          std::cerr << "saccade-foxglove: cannot connect to " << o_.socket << ": " << e.message()
                    << " (is saccaded running? --socket); trying again every second\n";
        warned_ = true;
        return retry();
      }
      warned_ = false;
      request_ = json{{"v", 1}, {"cmd", "live"}, {"id", "saccade-foxglove"}, {"rate_hz", o_.rate_hz}}.dump() + "\n";
      asio::async_write(socket_, asio::buffer(request_), [this](boost::system::error_code we, std::size_t) {
        if (we) return retry();
        read();
      });
    });
  }

  void retry() {
    if (connected_) server_.statusAll(1, "saccaded closed the control connection; reconnecting");
    connected_ = false;
    timer_.expires_after(std::chrono::seconds(1));
    timer_.async_wait([this](boost::system::error_code e) {
      if (!e) connect();
    });
  }

  void read() {
    asio::async_read_until(socket_, buffer_, '\n', [this](boost::system::error_code ec, std::size_t n) {
      if (ec) {
        std::cerr << "saccade-foxglove: control socket: " << ec.message() << "\n";
        return retry();
      }
      std::string line(asio::buffers_begin(buffer_.data()), asio::buffers_begin(buffer_.data()) + n);
      buffer_.consume(n);
      handle(json::parse(line, nullptr, false));
      if (exit_code_ >= 0) {
        io_.stop();
        return;
      }
      read();
    });
  }

  void handle(const json& j) {
    if (!j.is_object()) return;
    if (j.contains("ok") && j.value("id", json()) == "saccade-foxglove") {
      if (j.value("ok", false)) {
        connected_ = true;
        std::cerr << "saccade-foxglove: subscribed to " << o_.socket << " at " << o_.rate_hz << " Hz\n";
        return;
      }
      const json err = j.value("error", json::object());
      const std::string code = err.value("code", "");
      std::cerr << "saccade-foxglove: saccaded refused the live stream: " << err.value("message", "") << " (" << code
                << ")\n";
      exit_code_ = code == "permission_denied" ? EX_NOPERM : EX_PROTOCOL;
      return;
    }
    for (const auto& m : translator_.translate(j, realtimeNs())) server_.publish(m);
  }

  asio::io_context& io_;
  fg::Server& server_;
  const Options& o_;
  asio::local::stream_protocol::socket socket_;
  asio::steady_timer timer_;
  asio::streambuf buffer_;
  std::string request_;
  fg::Translator translator_;
  bool connected_ = false, warned_ = false;
  int exit_code_ = -1;
};

// --replay: the bag's messages at their recorded times, from the first subscription on.
class Replay {
 public:
  Replay(asio::io_context& io, fg::Server& server, std::vector<saccade::bag::Message> messages, double speed)
      : server_(server), timer_(io), messages_(std::move(messages)), speed_(speed) {}

  void start() {
    if (started_ || messages_.empty()) return;
    started_ = true;
    t0_ = messages_.front().t;
    start_ = std::chrono::steady_clock::now();
    start_ns_ = realtimeNs();
    next();
  }
  std::size_t sent() const { return index_; }

 private:
  void next() {
    if (index_ >= messages_.size()) {
      std::cerr << "saccade-foxglove: replay finished (" << messages_.size() << " messages)\n";
      server_.statusAll(0, "replay finished");
      return;
    }
    const double offset = (messages_[index_].t - t0_) / speed_;
    timer_.expires_at(start_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                   std::chrono::duration<double>(offset)));
    timer_.async_wait([this, offset](boost::system::error_code e) {
      if (e) return;
      const auto ns = start_ns_ + static_cast<std::int64_t>(offset * 1e9);
      for (const auto& m : fg::replayMessages(messages_[index_], ns)) server_.publish(m);
      ++index_;
      next();
    });
  }

  fg::Server& server_;
  asio::steady_timer timer_;
  std::vector<saccade::bag::Message> messages_;
  double speed_ = 1;
  bool started_ = false;
  double t0_ = 0;
  std::chrono::steady_clock::time_point start_;
  std::int64_t start_ns_ = 0;
  std::size_t index_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  Options o;
  if (const char* env = std::getenv("SACCADE_SOCKET")) o.socket = env;
  CLI::App app{"saccade-foxglove: the live view of saccaded's search for Foxglove (WebSocket, foxglove.websocket.v1)"};
  app.set_version_flag("--version", std::string("saccade-foxglove ") + SACCADE_VERSION);
  app.add_option("-s,--socket", o.socket, "saccaded's control socket (env SACCADE_SOCKET)");
  app.add_option("-p,--port", o.port, "TCP port to serve on (0: any free one, printed)")->check(CLI::Range(0, 65535));
  app.add_option("-b,--bind", o.bind, "address to serve on (default 127.0.0.1: loopback only)");
  app.add_option("--replay", o.replay, "play this recorded bag (saccadectl record) instead of the daemon's search")
      ->check(CLI::ExistingFile);
  app.add_option("--speed", o.speed, "--replay: how much faster than recorded (1: at recorded speed)")
      ->check(CLI::Range(0.01, 1000.0));
  app.add_option("--rate", o.rate_hz, "frames a second asked of the daemon")->check(CLI::Range(0.1, 10.0));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : EX_USAGE;
  }

  std::vector<saccade::bag::Message> bag;
  if (!o.replay.empty()) {
    const std::string err = saccade::bag::readAll(o.replay, bag, fg::replayWants);
    if (!err.empty()) {
      std::cerr << "saccade-foxglove: " << o.replay << ": " << err << "\n";
      return EX_DATAERR;
    }
  }

  asio::io_context io;
  boost::system::error_code ec;
  const auto address = asio::ip::make_address(o.bind, ec);
  if (ec) {
    std::cerr << "saccade-foxglove: --bind " << o.bind << ": not an IP address\n";
    return EX_USAGE;
  }
  std::unique_ptr<Replay> replay;
  fg::ServerOptions so;
  so.on_subscribe = [&replay] {
    if (replay) replay->start();
  };
  std::unique_ptr<fg::Server> server;
  try {
    server =
        std::make_unique<fg::Server>(io, asio::ip::tcp::endpoint(address, static_cast<unsigned short>(o.port)), so);
  } catch (const boost::system::system_error& e) {
    std::cerr << "saccade-foxglove: cannot listen on " << o.bind << ":" << o.port << ": " << e.code().message() << "\n";
    return EX_UNAVAILABLE;
  }
  std::cerr << "saccade-foxglove: serving foxglove.websocket.v1 on ws://" << o.bind << ":" << server->port()
            << (o.replay.empty() ? " from " + o.socket : " replaying " + o.replay) << std::endl;

  std::unique_ptr<DaemonLink> link;
  if (o.replay.empty()) {
    link = std::make_unique<DaemonLink>(io, *server, o);
    link->start();
  } else {
    replay = std::make_unique<Replay>(io, *server, std::move(bag), o.speed);
  }

  // The viewers' own numbers, once a second, on /saccade_foxglove/stats.
  asio::steady_timer stats(io);
  std::function<void()> tick = [&] {
    stats.expires_after(std::chrono::seconds(1));
    stats.async_wait([&](boost::system::error_code e) {
      if (e) return;
      const auto ns = realtimeNs();
      json s = {{"timestamp", fg::stamp(ns)},
                {"clients", server->clientStats()},
                {"daemon_frames", link     ? link->translator().frames()
                                  : replay ? replay->sent()
                                           : 0},
                {"daemon_dropped", link ? link->translator().daemonDropped() : 0},
                {"connected", link ? link->connected() : true}};
      server->publish(fg::Message{fg::kViewerStats, ns, s.dump()});
      tick();
    });
  };
  tick();

  asio::signal_set signals(io, SIGINT, SIGTERM);
  signals.async_wait([&](boost::system::error_code, int) { io.stop(); });
  std::signal(SIGPIPE, SIG_IGN);
  io.run();
  if (link && link->exitCode() >= 0) return link->exitCode();
  return 0;
}
