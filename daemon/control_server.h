// The control server: a UNIX stream socket speaking the JSON-lines protocol of protocol.h, one
// epoll loop on its own thread. It validates requests, checks peer credentials for commands that
// change anything, answers version/config/watch itself and forwards the rest to the controller.
// Thread-bound to the control thread, except wake(), which any thread may call.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <string>

#include "common/result.h"
#include "config.h"
#include "counters.h"
#include "messages.h"
#include "queues.h"

namespace saccade::daemon {

class Worker;

struct Listener {
  int fd = -1;
  bool from_systemd = false;
};

// The listening socket: from systemd (sd_listen_fds) when socket-activated, else bound at
// config.socket with config.socket_mode and group gid (-1: leave the group).
saccade::Result<Listener, std::string> openListener(const ControlConfig& config, gid_t gid);

class ControlServer {
 public:
  ControlServer(const ControlConfig& config, Listener listener, gid_t group, Counters& counters,
                MpscInbox<ControllerEvent>& controller, SpscQueue<ServerMessage>& outbox,
                std::function<nlohmann::json()> effective_config);
  ~ControlServer();
  ControlServer(const ControlServer&) = delete;
  ControlServer& operator=(const ControlServer&) = delete;

  // Thread body: runs until w.stopping().
  void run(Worker& w);
  // Wakes the loop (after pushing to the outbox). Thread-safe.
  void wake();

 private:
  struct Client {
    int fd = -1;
    std::uint64_t id = 0;
    uid_t uid = 0;
    gid_t gid = 0;
    pid_t pid = 0;
    bool privileged = false;
    bool watching = false;
    bool read_closed = false;
    bool dead = false;
    std::string in;
    std::string out;
    std::size_t out_off = 0;
    bool want_write = false;
    std::chrono::steady_clock::time_point last;
    std::map<std::uint64_t, std::chrono::steady_clock::time_point> pending;  // seq -> deadline
  };

  void accept();
  void readFrom(Client& c);
  void handleLine(Client& c, std::string_view line);
  void send(Client& c, const std::string& line);
  void flush(Client& c);
  void drop(std::uint64_t id, const char* why);
  void drainOutbox();
  void housekeeping();
  bool privileged(int fd, uid_t uid, gid_t gid) const;

  ControlConfig config_;
  Listener listener_;
  gid_t group_;
  Counters& counters_;
  MpscInbox<ControllerEvent>& controller_;
  SpscQueue<ServerMessage>& outbox_;
  std::function<nlohmann::json()> effective_config_;
  int epoll_fd_ = -1;
  int wake_fd_ = -1;
  std::uint64_t next_client_ = 1;
  std::uint64_t next_seq_ = 1;
  std::map<std::uint64_t, std::unique_ptr<Client>> clients_;
  std::map<std::uint64_t, nlohmann::json> timeout_ids_;  // seq -> request id, for timeout replies
  std::deque<std::uint64_t> doomed_;
};

}  // namespace saccade::daemon
