// The control server: a UNIX stream socket speaking the JSON-lines protocol of protocol.h, one
// epoll loop on its own thread. It validates requests, checks peer credentials for commands that
// change anything, answers version/config/watch itself and forwards the rest to the controller.
// Thread-bound to the control thread, except wake(), which any thread may call.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <sys/types.h>

#include "common/error.h"
#include "common/result.h"
#include "config/config.h"
#include "control/messages.h"
#include "control/unique_fd.h"
#include "engine/counters.h"
#include "output/live_stream.h"
#include "runtime/queues.h"

namespace saccade::daemon {

class Worker;

struct Listener {
  int fd = -1;
  bool from_systemd = false;
};

// The listening socket: from systemd (sd_listen_fds) when socket-activated, else bound at
// config.socket with config.socket_mode and group gid (-1: leave the group).
saccade::Result<Listener, saccade::Error> openListener(const ControlConfig& config, gid_t gid);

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
  // The live stream `live` subscribes to (control_live.cpp); call before the thread starts.
  void setLive(LiveStream* live) { live_ = live; }

 private:
  // One reply owed to a client, in the order of its requests: replies are sent only from the
  // front, so they come out in order however the controller and the server answer them.
  struct Slot {
    std::uint64_t seq = 0;  // 0: answered by the server itself
    bool ready = false;
    std::string line;
    std::chrono::steady_clock::time_point deadline;
    nlohmann::json id;  // the request's id, for a timeout reply
  };
  struct Client {
    int fd = -1;
    std::uint64_t id = 0;
    uid_t uid = 0;
    gid_t gid = 0;
    pid_t pid = 0;
    std::vector<gid_t> groups;  // supplementary groups (SO_PEERGROUPS)
    bool privileged = false;
    bool watching = false;
    bool read_closed = false;
    bool read_paused = false;  // its quota of requests is in flight; lines wait in the socket
    bool processing = false;   // in processInput()
    bool hung_up = false;      // the peer closed both ways; out of the poll set
    bool dead = false;
    bool closing = false;  // dropped for not reading: its last line says why, then it is closed
    std::chrono::steady_clock::time_point closing_deadline;
    bool out_full = false;                          // outboxFull() at the last flush
    std::chrono::steady_clock::time_point full_at;  // since then full, and nothing of it taken
    std::string in;
    std::string out;
    std::size_t out_off = 0;
    bool want_write = false;
    std::chrono::steady_clock::time_point last;
    std::deque<Slot> slots;
    std::deque<UniqueFd> fds;  // descriptors received (SCM_RIGHTS), claimed by "fd": true requests
    struct Live {              // `live` (control_live.cpp)
      bool on = false;
      std::chrono::steady_clock::duration period{};
      std::chrono::steady_clock::time_point next{};
      std::uint64_t seq = 0;  // the last frame sent or dropped
      std::uint64_t sent = 0, dropped = 0;
    } live;
  };
  struct Bucket {  // new connections of one uid: a token bucket
    double tokens = 0;
    std::chrono::steady_clock::time_point at;
  };

  void accept();
  // accept() failed for want of descriptors (issue 27): refuses one waiting client with the reserve
  // descriptor, takes the listener out of the poll set for a while, logs once per interval.
  void descriptorsExhausted(int err);
  void resumeAccepting();  // the listener back in the poll set once the back-off is over
  // Half of control.max_output_bytes unsent: its requests wait in the socket (back-pressure).
  bool outboxFull(const Client& c) const;
  // A client that does not read (unsent output past control.max_output_bytes, or half of it
  // untaken for control.unread_timeout_s): the reply being sent is finished, the rest discarded,
  // a last slow_reader line says why (`why`), nothing more is read from it, and it is closed once
  // that line is out or after control.drop_grace_s.
  void dropUnread(Client& c, const std::string& why);
  void readFrom(Client& c);
  void processInput(Client& c);
  void handleLine(Client& c, std::string_view line);
  void answer(Client& c, std::string line);
  void release(Client& c);
  void send(Client& c, const std::string& line);
  void flush(Client& c);
  void updateEvents(Client& c);
  void finishIfDone(Client& c);
  void drop(std::uint64_t id, const char* why);
  void drainOutbox();
  void subscribeLive(Client& c, const protocol::Request& req);
  void drainLive();
  void housekeeping();
  bool privileged(const Client& c) const;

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
  std::map<uid_t, Bucket> buckets_;
  std::deque<std::uint64_t> doomed_;
  LiveStream* live_ = nullptr;
  int reserve_fd_ = -1;  // /dev/null, closed to accept and refuse a client when descriptors run out
  bool accept_paused_ = false;
  std::chrono::steady_clock::time_point accept_resume_at_{};
  std::chrono::steady_clock::time_point exhausted_logged_at_{};
  std::uint64_t exhausted_unlogged_ = 0;  // exhaustions since the last log line
};

}  // namespace saccade::daemon
