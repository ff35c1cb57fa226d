// saccade-foxglove's WebSocket server (server.h).
#include "server.h"

#include <chrono>
#include <deque>
#include <iostream>
#include <utility>

#include <boost/asio/dispatch.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

namespace saccade::foxglove {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using nlohmann::json;

constexpr const char* kSubprotocol = "foxglove.websocket.v1";

std::string messageData(std::uint32_t subscription, std::uint64_t stamp_ns, const std::string& payload) {
  std::string out;
  out.reserve(13 + payload.size());
  out += static_cast<char>(0x01);
  for (int i = 0; i < 4; ++i) out += static_cast<char>((subscription >> (8 * i)) & 0xff);
  for (int i = 0; i < 8; ++i) out += static_cast<char>((stamp_ns >> (8 * i)) & 0xff);
  out += payload;
  return out;
}

namespace {

// True when the comma-separated Sec-WebSocket-Protocol list offers the subprotocol.
bool offers(beast::string_view header) {
  std::string list(header);
  std::size_t start = 0;
  while (start <= list.size()) {
    std::size_t end = list.find(',', start);
    if (end == std::string::npos) end = list.size();
    std::string item = list.substr(start, end - start);
    const auto a = item.find_first_not_of(" \t"), b = item.find_last_not_of(" \t");
    if (a != std::string::npos && item.substr(a, b - a + 1) == kSubprotocol) return true;
    start = end + 1;
  }
  return false;
}

}  // namespace

struct Server::Session : std::enable_shared_from_this<Server::Session> {
  struct Out {
    std::shared_ptr<const std::string> data;
    bool binary = false;
  };

  Session(Server& owner, std::uint64_t number, tcp::socket socket) : server(owner), id(number), ws(std::move(socket)) {}

  Server& server;
  std::uint64_t id;
  websocket::stream<beast::tcp_stream> ws;
  beast::flat_buffer buffer;
  http::request<http::string_body> request;
  bool open = false, closing = false, writing = false;
  std::deque<Out> queue;
  std::size_t queued_bytes = 0, queued_control = 0;
  std::uint64_t sent = 0, dropped = 0;
  std::map<std::uint32_t, std::uint32_t> subscriptions;  // subscription id -> channel

  void start() {
    beast::get_lowest_layer(ws).expires_after(std::chrono::seconds(10));
    http::async_read(beast::get_lowest_layer(ws), buffer, request,
                     [self = shared_from_this()](beast::error_code ec, std::size_t) { self->onRequest(ec); });
  }

  void refuseHttp(http::status status, const std::string& why) {
    auto res = std::make_shared<http::response<http::string_body>>(status, request.version());
    res->set(http::field::server, server.options_.name);
    res->set(http::field::content_type, "text/plain");
    res->body() = why + "\n";
    res->prepare_payload();
    res->keep_alive(false);
    http::async_write(beast::get_lowest_layer(ws), *res,
                      [self = shared_from_this(), res](beast::error_code, std::size_t) {
                        beast::error_code ignored;
                        beast::get_lowest_layer(self->ws).socket().shutdown(tcp::socket::shutdown_both, ignored);
                        self->server.remove(self->id);
                      });
  }

  void onRequest(beast::error_code ec) {
    if (ec) return server.remove(id);
    if (!websocket::is_upgrade(request))
      return refuseHttp(http::status::bad_request, "saccade-foxglove speaks the Foxglove WebSocket protocol only");
    if (!offers(request[http::field::sec_websocket_protocol]))
      return refuseHttp(http::status::bad_request, std::string("the WebSocket subprotocol must be ") + kSubprotocol);
    if (server.sessions_.size() > server.options_.max_clients)
      return refuseHttp(http::status::service_unavailable, "too many viewers; try again later");
    beast::get_lowest_layer(ws).expires_never();
    ws.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws.set_option(websocket::stream_base::decorator([name = server.options_.name](websocket::response_type& res) {
      res.set(http::field::server, name);
      res.set(http::field::sec_websocket_protocol, kSubprotocol);
    }));
    ws.read_message_max(server.options_.max_client_message);
    ws.async_accept(request, [self = shared_from_this()](beast::error_code e) { self->onAccept(e); });
  }

  void onAccept(beast::error_code ec) {
    if (ec) return server.remove(id);
    open = true;
    sendText(json{{"op", "serverInfo"},
                  {"name", server.options_.name},
                  {"capabilities", json::array()},
                  {"supportedEncodings", json::array()},
                  {"metadata", {{"source", "saccaded"}}},
                  {"sessionId", server.session_id_}}
                 .dump());
    sendText(advertise().dump());
    read();
  }

  void read() {
    ws.async_read(buffer, [self = shared_from_this()](beast::error_code ec, std::size_t) { self->onRead(ec); });
  }

  void status(int level, const std::string& message) {
    sendText(json{{"op", "status"}, {"level", level}, {"message", message}}.dump(-1, ' ', false,
                                                                                 json::error_handler_t::replace));
  }

  void onRead(beast::error_code ec) {
    if (ec) return server.remove(id);
    if (!ws.got_text()) {
      status(2, "binary messages from a client are not supported (no clientPublish capability)");
    } else {
      const auto text = beast::buffers_to_string(buffer.data());
      handle(json::parse(text, nullptr, false));
    }
    buffer.consume(buffer.size());
    if (!closing) read();
  }

  void handle(const json& j) {
    if (j.is_discarded() || !j.is_object() || !j.contains("op") || !j["op"].is_string())
      return status(2, "not a JSON object with an \"op\"");
    const std::string op = j["op"].get<std::string>();
    if (op == "subscribe") return subscribe(j);
    if (op == "unsubscribe") return unsubscribe(j);
    status(1, "unsupported operation \"" + op.substr(0, 64) + "\"");
  }

  void subscribe(const json& j) {
    if (!j.contains("subscriptions") || !j["subscriptions"].is_array())
      return status(2, "subscribe needs \"subscriptions\": [{\"id\", \"channelId\"}]");
    std::size_t bad = 0, duplicate = 0, unknown = 0, over = 0;
    for (const auto& s : j["subscriptions"]) {
      if (!s.is_object() || !s.contains("id") || !s["id"].is_number_unsigned() || !s.contains("channelId") ||
          !s["channelId"].is_number_unsigned() || s["id"].get<std::uint64_t>() > 0xffffffffu) {
        ++bad;
        continue;
      }
      const auto sid = static_cast<std::uint32_t>(s["id"].get<std::uint64_t>());
      const auto channel = s["channelId"].get<std::uint64_t>();
      if (channel > 0xffffffffu || !findChannel(static_cast<std::uint32_t>(channel))) {
        ++unknown;
        continue;
      }
      if (subscriptions.count(sid)) {
        ++duplicate;
        continue;
      }
      if (subscriptions.size() >= server.options_.max_subscriptions) {
        ++over;
        continue;
      }
      subscriptions[sid] = static_cast<std::uint32_t>(channel);
    }
    // One status per request, however many it refused.
    std::string why;
    const auto add = [&](std::size_t n, const std::string& what) {
      if (n) why += (why.empty() ? "" : "; ") + std::to_string(n) + " " + what;
    };
    add(bad, "malformed (need unsigned \"id\" and \"channelId\")");
    add(unknown, "for unknown channels");
    add(duplicate, "with an id already subscribed");
    add(over, "over the limit of " + std::to_string(server.options_.max_subscriptions) + " per client");
    if (!why.empty()) status(2, "subscriptions refused: " + why);
    if (!subscriptions.empty() && server.options_.on_subscribe) server.options_.on_subscribe();
  }

  void unsubscribe(const json& j) {
    if (!j.contains("subscriptionIds") || !j["subscriptionIds"].is_array())
      return status(2, "unsubscribe needs \"subscriptionIds\": [...]");
    std::size_t unknown = 0;
    for (const auto& s : j["subscriptionIds"]) {
      if (!s.is_number_unsigned() || subscriptions.erase(static_cast<std::uint32_t>(s.get<std::uint64_t>())) == 0)
        ++unknown;
    }
    if (unknown) status(1, std::to_string(unknown) + " unknown subscription ids in unsubscribe");
  }

  void sendText(std::string text) {
    if (!open || closing) return;
    if (queued_control >= server.options_.max_queued_control) {
      // It reads nothing, not even what it asked for: let it go.
      closing = true;
      beast::error_code ignored;
      beast::get_lowest_layer(ws).socket().close(ignored);
      return;
    }
    ++queued_control;
    queued_bytes += text.size();
    queue.push_back({std::make_shared<const std::string>(std::move(text)), false});
    write();
  }

  void sendData(const std::shared_ptr<const std::string>& frame) {
    if (!open || closing) return;
    if (queued_bytes + frame->size() > server.options_.max_queued_bytes) {
      ++dropped;
      return;
    }
    queued_bytes += frame->size();
    queue.push_back({frame, true});
    write();
  }

  void write() {
    if (writing || queue.empty() || closing) return;
    writing = true;
    ws.binary(queue.front().binary);
    ws.async_write(asio::buffer(*queue.front().data), [self = shared_from_this()](beast::error_code ec, std::size_t) {
      self->writing = false;
      if (ec) return self->server.remove(self->id);
      const Out& o = self->queue.front();
      self->queued_bytes -= o.data->size();
      if (o.binary)
        ++self->sent;
      else
        --self->queued_control;
      self->queue.pop_front();
      self->write();
    });
  }
};

Server::Server(asio::io_context& io, const tcp::endpoint& endpoint, ServerOptions options)
    : io_(io), acceptor_(io), options_(std::move(options)) {
  acceptor_.open(endpoint.protocol());
  acceptor_.set_option(asio::socket_base::reuse_address(true));
  acceptor_.bind(endpoint);
  acceptor_.listen(asio::socket_base::max_listen_connections);
  session_id_ = std::to_string(std::chrono::system_clock::now().time_since_epoch().count());
  accept();
}

Server::~Server() {
  beast::error_code ignored;
  acceptor_.close(ignored);
  for (auto& [id, s] : sessions_) beast::get_lowest_layer(s->ws).socket().close(ignored);
}

unsigned short Server::port() const { return acceptor_.local_endpoint().port(); }

void Server::accept() {
  acceptor_.async_accept(asio::make_strand(io_), [this](beast::error_code ec, tcp::socket socket) {
    if (ec == asio::error::operation_aborted) return;
    if (!ec && sessions_.size() >= 4 * options_.max_clients) {
      // Connections that have not finished their handshake hold a slot for at most 10 s.
      beast::error_code ignored;
      socket.close(ignored);
    } else if (!ec) {
      auto s = std::make_shared<Session>(*this, next_id_++, std::move(socket));
      sessions_.emplace(s->id, s);
      s->start();
    }
    accept();
  });
}

void Server::remove(std::uint64_t id) {
  auto it = sessions_.find(id);
  if (it == sessions_.end()) return;
  auto keep = it->second;  // alive until its handler returns
  keep->closing = true;
  beast::error_code ignored;
  beast::get_lowest_layer(keep->ws).socket().close(ignored);
  sessions_.erase(it);
}

void Server::publish(const Message& m) {
  for (auto& [id, s] : sessions_) {
    for (const auto& [sid, channel] : s->subscriptions) {
      if (channel != m.channel) continue;
      s->sendData(
          std::make_shared<const std::string>(messageData(sid, static_cast<std::uint64_t>(m.stamp_ns), m.json)));
    }
  }
}

void Server::statusAll(int level, const std::string& message) {
  for (auto& [id, s] : sessions_) s->status(level, message);
}

json Server::clientStats() const {
  json a = json::array();
  for (const auto& [id, s] : sessions_) {
    if (!s->open) continue;
    a.push_back({{"id", id},
                 {"subscriptions", s->subscriptions.size()},
                 {"sent", s->sent},
                 {"dropped", s->dropped},
                 {"queued_bytes", s->queued_bytes}});
  }
  return a;
}

std::size_t Server::clients() const { return sessions_.size(); }

}  // namespace saccade::foxglove
