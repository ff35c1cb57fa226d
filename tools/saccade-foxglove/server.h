// saccade-foxglove's WebSocket server: the Foxglove WebSocket protocol (subprotocol
// foxglove.websocket.v1) on Boost.Beast, one asio thread. Every client gets serverInfo and the
// advertise of channels.h; it subscribes and unsubscribes; message data goes out as binary frames
// (opcode 1, subscription id, timestamp, JSON payload). A client is never waited for: its queue
// of message data is bounded and what does not fit is dropped and counted (per client, in the
// stats channel). Thread-bound to the io_context's thread.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>

#include <nlohmann/json.hpp>

#include "channels.h"

namespace saccade::foxglove {

struct ServerOptions {
  std::size_t max_clients = 16;
  std::size_t max_subscriptions = 256;        // per client
  std::size_t max_queued_bytes = 1u << 20;    // message data waiting for one client
  std::size_t max_queued_control = 1024;      // text messages waiting; past it the client is closed
  std::size_t max_client_message = 1u << 20;  // a client's largest message
  std::string name = "saccade-foxglove";
  std::function<void()> on_subscribe;  // after a client's subscribe added a subscription
};

class Server {
 public:
  // Listens on endpoint; throws boost::system::system_error when it cannot bind.
  Server(boost::asio::io_context& io, const boost::asio::ip::tcp::endpoint& endpoint, ServerOptions options);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  unsigned short port() const;
  // Sends m to every subscription of its channel.
  void publish(const Message& m);
  // A status message (level 0 info, 1 warning, 2 error) to every client.
  void statusAll(int level, const std::string& message);
  // Per client: id, subscriptions, sent, dropped, queued_bytes.
  nlohmann::json clientStats() const;
  std::size_t clients() const;

  struct Session;

 private:
  friend struct Session;
  void accept();
  void remove(std::uint64_t id);

  boost::asio::io_context& io_;
  boost::asio::ip::tcp::acceptor acceptor_;
  ServerOptions options_;
  std::uint64_t next_id_ = 1;
  std::map<std::uint64_t, std::shared_ptr<Session>> sessions_;
  std::string session_id_;
};

// The binary message data frame: opcode 1, subscription id (u32 LE), timestamp (u64 LE, ns),
// payload.
std::string messageData(std::uint32_t subscription, std::uint64_t stamp_ns, const std::string& payload);

}  // namespace saccade::foxglove
