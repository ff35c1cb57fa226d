// The control server's epoll loop.
#include "control/control_server.h"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <vector>

#include <fcntl.h>
#include <grp.h>
#include <pwd.h>
#include <sys/epoll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <spdlog/spdlog.h>
#include <systemd/sd-daemon.h>

#include "runtime/workers.h"

#ifndef SACCADE_VERSION
#define SACCADE_VERSION "0"
#endif

namespace saccade::daemon {

namespace {

using Clock = std::chrono::steady_clock;
using protocol::ErrorCode;
using protocol::json;

constexpr std::uint64_t kListenerTag = 0;
constexpr std::uint64_t kWakeTag = ~std::uint64_t{0};

std::string errnoText(const char* what, int err) { return std::string(what) + ": " + std::strerror(err); }

std::string fmtSeconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g s", s);
  return buf;
}

// Best effort for a client about to be closed: one non-blocking write, no buffering.
void writeNow(int fd, const std::string& line) {
  [[maybe_unused]] ssize_t n = ::send(fd, line.data(), line.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
}

}  // namespace

saccade::Result<Listener, saccade::Error> openListener(const ControlConfig& config, gid_t gid) {
  const int n = sd_listen_fds(1);
  if (n < 0) return fail(ErrorCode::IoError, errnoText("sd_listen_fds", -n));
  if (n >= 1) {
    const int fd = SD_LISTEN_FDS_START;
    if (sd_is_socket_unix(fd, SOCK_STREAM, 1, nullptr, 0) <= 0)
      return fail(ErrorCode::IoError, "systemd passed a socket that is not a listening UNIX stream socket");
    const int fl = fcntl(fd, F_GETFL);
    if (fl < 0 || fcntl(fd, F_SETFL, fl | O_NONBLOCK) < 0) return fail(ErrorCode::IoError, errnoText("fcntl", errno));
    return Listener{fd, true};
  }

  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (config.socket.size() >= sizeof(addr.sun_path))
    return fail(ErrorCode::IoError, "control.socket: path too long for a UNIX socket: " + config.socket);
  std::memcpy(addr.sun_path, config.socket.c_str(), config.socket.size() + 1);

  std::error_code ec;
  const auto parent = std::filesystem::path(config.socket).parent_path();
  if (!parent.empty() && !std::filesystem::exists(parent, ec)) {
    std::filesystem::create_directories(parent, ec);
    if (ec) return fail(ErrorCode::IoError, "cannot create " + parent.string() + ": " + ec.message());
  }

  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) return fail(ErrorCode::IoError, errnoText("socket", errno));
  struct stat st {};
  if (::lstat(config.socket.c_str(), &st) == 0) {
    if (!S_ISSOCK(st.st_mode)) {
      ::close(fd);
      return fail(ErrorCode::IoError, config.socket + " exists and is not a socket");
    }
    // A live daemon's socket takes a connect; a stale socket file refuses it and is replaced. The
    // probe never waits: a daemon that is stopped (SIGSTOP) with a full backlog made a blocking
    // connect wait for minutes, deaf to SIGTERM (issue 18). EAGAIN is a full backlog: live.
    const int probe = ::socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    bool live = false;
    if (probe >= 0) {
      live = ::connect(probe, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0 || errno == EAGAIN ||
             errno == EINPROGRESS;
      ::close(probe);
    }
    if (live) {
      ::close(fd);
      return fail(ErrorCode::IoError, config.socket + " is in use by another running daemon");
    }
    ::unlink(config.socket.c_str());
  }
  // Created with no access for others from the start; the mode is set exactly below.
  const mode_t old = ::umask(0177);
  const int rc = ::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr));
  const int bind_errno = errno;
  ::umask(old);
  if (rc < 0) {
    ::close(fd);
    return fail(ErrorCode::IoError, errnoText(("bind " + config.socket).c_str(), bind_errno));
  }
  if (gid != static_cast<gid_t>(-1) && ::chown(config.socket.c_str(), static_cast<uid_t>(-1), gid) < 0)
    spdlog::warn("control socket {}: cannot give it to group {} ({}); only its owner and root can connect",
                 config.socket, gid, std::strerror(errno));
  if (::chmod(config.socket.c_str(), static_cast<mode_t>(config.socket_mode)) < 0) {
    ::close(fd);
    return fail(ErrorCode::IoError, errnoText(("chmod " + config.socket).c_str(), errno));
  }
  if (::listen(fd, 128) < 0) {
    ::close(fd);
    return fail(ErrorCode::IoError, errnoText("listen", errno));
  }
  return Listener{fd, false};
}

ControlServer::ControlServer(const ControlConfig& config, Listener listener, gid_t group, Counters& counters,
                             MpscInbox<ControllerEvent>& controller, SpscQueue<ServerMessage>& outbox,
                             std::function<json()> effective_config)
    : config_(config),
      listener_(listener),
      group_(group),
      counters_(counters),
      controller_(controller),
      outbox_(outbox),
      effective_config_(std::move(effective_config)) {
  epoll_fd_ = epoll_create1(EPOLL_CLOEXEC);
  wake_fd_ = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  epoll_event ev{};
  ev.events = EPOLLIN;
  ev.data.u64 = kListenerTag;
  epoll_ctl(epoll_fd_, EPOLL_CTL_ADD, listener_.fd, &ev);
  ev.data.u64 = kWakeTag;
  epoll_ctl(epoll_fd_, EPOLL_CTL_ADD, wake_fd_, &ev);
  reserve_fd_ = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
}

ControlServer::~ControlServer() {
  for (auto& [id, c] : clients_) ::close(c->fd);
  if (listener_.fd >= 0) ::close(listener_.fd);
  if (!listener_.from_systemd && !config_.socket.empty()) ::unlink(config_.socket.c_str());
  if (wake_fd_ >= 0) ::close(wake_fd_);
  if (epoll_fd_ >= 0) ::close(epoll_fd_);
  if (reserve_fd_ >= 0) ::close(reserve_fd_);
}

void ControlServer::wake() {
  const std::uint64_t one = 1;
  [[maybe_unused]] ssize_t n = ::write(wake_fd_, &one, sizeof(one));
}

namespace {

// The peer's supplementary groups as the kernel has them (SO_PEERGROUPS, Linux 4.13); the NSS
// group database only where the kernel cannot say.
std::vector<gid_t> peerGroups(int fd, uid_t uid, gid_t gid) {
  std::vector<gid_t> groups(64);
  socklen_t len = static_cast<socklen_t>(groups.size() * sizeof(gid_t));
  int rc = getsockopt(fd, SOL_SOCKET, SO_PEERGROUPS, groups.data(), &len);
  if (rc < 0 && errno == ERANGE) {
    groups.resize(len / sizeof(gid_t) + 1);
    len = static_cast<socklen_t>(groups.size() * sizeof(gid_t));
    rc = getsockopt(fd, SOL_SOCKET, SO_PEERGROUPS, groups.data(), &len);
  }
  if (rc == 0) {
    groups.resize(len / sizeof(gid_t));
    return groups;
  }
  std::vector<char> buf(16384);
  passwd pw{};
  passwd* found = nullptr;
  if (getpwuid_r(uid, &pw, buf.data(), buf.size(), &found) != 0 || !found) return {};
  int n = static_cast<int>(groups.size());
  if (getgrouplist(pw.pw_name, gid, groups.data(), &n) < 0) {
    groups.resize(static_cast<std::size_t>(n));
    if (getgrouplist(pw.pw_name, gid, groups.data(), &n) < 0) return {};
  }
  groups.resize(static_cast<std::size_t>(n));
  return groups;
}

constexpr std::size_t kMaxPendingFds = 4;  // descriptors a client may send ahead of its requests

}  // namespace

bool ControlServer::privileged(const Client& c) const {
  if (c.uid == 0 || c.uid == ::geteuid()) return true;
  if (group_ == static_cast<gid_t>(-1)) return false;
  return c.gid == group_ || std::find(c.groups.begin(), c.groups.end(), group_) != c.groups.end();
}

void ControlServer::run(Worker& w) {
  std::vector<epoll_event> events(64);
  while (!w.stopping()) {
    w.beat();
    const int n = epoll_wait(epoll_fd_, events.data(), static_cast<int>(events.size()), 100);
    if (n < 0 && errno != EINTR) {
      spdlog::error("control: epoll_wait: {}", std::strerror(errno));
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    for (int i = 0; i < n; ++i) {
      const auto tag = events[static_cast<std::size_t>(i)].data.u64;
      const auto what = events[static_cast<std::size_t>(i)].events;
      if (tag == kListenerTag) {
        accept();
      } else if (tag == kWakeTag) {
        std::uint64_t v = 0;
        [[maybe_unused]] ssize_t r = ::read(wake_fd_, &v, sizeof(v));
      } else if (auto it = clients_.find(tag); it != clients_.end() && !it->second->dead) {
        Client& c = *it->second;
        if (what & (EPOLLHUP | EPOLLERR)) {
          // Gone both ways: what it sent is still handled, but it is taken out of the poll set
          // (EPOLLHUP cannot be masked, and a paused client would spin the loop).
          if (!c.read_paused && !c.read_closed) readFrom(c);
          if (!c.dead) {
            c.hung_up = true;
            c.read_closed = true;
            epoll_ctl(epoll_fd_, EPOLL_CTL_DEL, c.fd, nullptr);
            finishIfDone(c);
          }
          continue;
        }
        if (what & EPOLLIN) readFrom(c);
        if (!c.dead && (what & EPOLLOUT)) flush(c);
      }
    }
    drainOutbox();
    drainLive();
    housekeeping();
    resumeAccepting();
  }
}

void ControlServer::accept() {
  for (;;) {
    const int fd = ::accept4(listener_.fd, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd < 0) {
      if (errno == EMFILE || errno == ENFILE || errno == ENOBUFS || errno == ENOMEM)
        descriptorsExhausted(errno);
      else if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR && errno != ECONNABORTED)
        spdlog::warn("control: accept: {}", std::strerror(errno));
      return;
    }
    ucred cred{};
    socklen_t len = sizeof(cred);
    if (getsockopt(fd, SOL_SOCKET, SO_PEERCRED, &cred, &len) < 0) {
      spdlog::warn("control: SO_PEERCRED: {}", std::strerror(errno));
      ::close(fd);
      continue;
    }
    // Connection churn from one uid must not lock out the others (issue 18): each uid has a rate
    // of new connections, and when every slot is taken, a newcomer takes the slot of the idlest
    // connection of the uid that holds the most, where that uid holds more than the newcomer's.
    const auto refuse = [&](const std::string& why) {
      bump(counters_.clients_rejected);
      writeNow(fd, protocol::errorReply(nullptr, ErrorCode::TooManyClients, why));
      ::close(fd);
    };
    // The uid's bucket of new connections.
    const auto now = Clock::now();
    const double rate = config_.max_connects_per_uid_s;
    Bucket& bucket = buckets_.try_emplace(cred.uid, Bucket{2 * rate, now}).first->second;
    bucket.tokens = std::min(2 * rate, bucket.tokens + rate * std::chrono::duration<double>(now - bucket.at).count());
    bucket.at = now;
    if (bucket.tokens < 1) {
      refuse("uid " + std::to_string(cred.uid) + " opens connections faster than control.max_connects_per_uid_s (" +
             fmt::format("{:g}", rate) + " a second); try again");
      continue;
    }
    bucket.tokens -= 1;
    if (buckets_.size() > 4096) {  // forget full buckets: they hold nothing
      for (auto it = buckets_.begin(); it != buckets_.end();)
        it = it->second.tokens >= 2 * rate - 1 && it->first != cred.uid ? buckets_.erase(it) : std::next(it);
    }
    // Every slot taken: the uid holding the most gives up its idlest connection to another uid.
    std::map<uid_t, int> held;
    std::size_t live = 0;
    for (const auto& [id, c] : clients_) {
      if (c->dead) continue;
      ++live;
      ++held[c->uid];
    }
    if (live >= static_cast<std::size_t>(config_.max_clients)) {
      uid_t top = cred.uid;
      int most = 0;
      for (const auto& [u, n] : held) {
        if (n > most) most = n, top = u;
      }
      Client* victim = nullptr;
      if (top != cred.uid && most > held[cred.uid] + 1) {
        for (auto& [id, c] : clients_) {
          if (c->dead || c->uid != top || !c->slots.empty()) continue;
          // Idle connections first, watchers last.
          if (!victim || (victim->watching && !c->watching) ||
              (victim->watching == c->watching && c->last < victim->last))
            victim = c.get();
        }
      }
      if (!victim) {
        refuse("the daemon serves at most " + std::to_string(config_.max_clients) + " clients at once");
        continue;
      }
      bump(counters_.clients_rejected);
      writeNow(victim->fd, protocol::errorReply(nullptr, ErrorCode::TooManyClients,
                                                "closed to make room for another user: uid " + std::to_string(top) +
                                                    " holds " + std::to_string(most) + " of the " +
                                                    std::to_string(config_.max_clients) + " connections"));
      drop(victim->id, "evicted for another uid (max_clients)");
    }
    auto c = std::make_unique<Client>();
    c->fd = fd;
    c->id = next_client_++;
    c->uid = cred.uid;
    c->gid = cred.gid;
    c->pid = cred.pid;
    c->groups = peerGroups(fd, cred.uid, cred.gid);
    c->privileged = privileged(*c);
    c->last = now;
    epoll_event ev{};
    ev.events = EPOLLIN | EPOLLRDHUP;
    ev.data.u64 = c->id;
    if (epoll_ctl(epoll_fd_, EPOLL_CTL_ADD, fd, &ev) < 0) {
      ::close(fd);
      continue;
    }
    bump(counters_.clients_accepted);
    spdlog::debug("control: client {} connected (pid {}, uid {}, {})", c->id, c->pid, c->uid,
                  c->privileged ? "privileged" : "read-only");
    clients_.emplace(c->id, std::move(c));
  }
}

void ControlServer::descriptorsExhausted(int err) {
  // The listener stays readable while a connection waits, so retrying at once spun the control
  // thread at 87 % CPU and logged 1.6 million lines in 10 s (issue 27).
  bump(counters_.accept_fd_exhausted);
  const auto now = Clock::now();
  if (reserve_fd_ >= 0) {  // the client waiting longest is told why rather than left to time out
    ::close(reserve_fd_);
    reserve_fd_ = -1;
    const int fd = ::accept4(listener_.fd, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd >= 0) {
      bump(counters_.clients_rejected);
      writeNow(fd, protocol::errorReply(nullptr, ErrorCode::TooManyClients,
                                        std::string("the daemon is out of file descriptors (") + std::strerror(err) +
                                            "); try again later"));
      ::close(fd);
    }
    reserve_fd_ = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  }
  epoll_event ev{};
  ev.events = 0;
  ev.data.u64 = kListenerTag;
  epoll_ctl(epoll_fd_, EPOLL_CTL_MOD, listener_.fd, &ev);
  accept_paused_ = true;
  accept_resume_at_ = now + std::chrono::milliseconds(250);
  ++exhausted_unlogged_;
  if (exhausted_logged_at_ == Clock::time_point{} || now - exhausted_logged_at_ >= std::chrono::seconds(10)) {
    spdlog::warn(
        "control: accept: {} ({} time(s) since the last report); new clients are refused until "
        "descriptors are free (soft limit: see LimitNOFILE=)",
        std::strerror(err), exhausted_unlogged_);
    exhausted_unlogged_ = 0;
    exhausted_logged_at_ = now;
  }
}

void ControlServer::resumeAccepting() {
  if (!accept_paused_ || Clock::now() < accept_resume_at_) return;
  accept_paused_ = false;
  epoll_event ev{};
  ev.events = EPOLLIN;
  ev.data.u64 = kListenerTag;
  epoll_ctl(epoll_fd_, EPOLL_CTL_MOD, listener_.fd, &ev);
}

void ControlServer::readFrom(Client& c) {
  char buf[16384];
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(int) * kMaxPendingFds)];
  while (!c.dead && !c.read_closed) {
    // Its quota in flight: the rest stays in the socket (backpressure), read when replies go out.
    if (c.slots.size() >= static_cast<std::size_t>(config_.max_requests_per_client)) break;
    if (outboxFull(c)) break;  // the same while its replies are not read (issue 27)
    iovec iov{buf, sizeof(buf)};
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof(control);
    const ssize_t n = ::recvmsg(c.fd, &msg, MSG_CMSG_CLOEXEC);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno != EAGAIN && errno != EWOULDBLOCK) drop(c.id, "read error");
      break;
    }
    bool too_many = (msg.msg_flags & MSG_CTRUNC) != 0;
    for (cmsghdr* h = CMSG_FIRSTHDR(&msg); h; h = CMSG_NXTHDR(&msg, h)) {
      if (h->cmsg_level != SOL_SOCKET || h->cmsg_type != SCM_RIGHTS) continue;
      const std::size_t count = (h->cmsg_len - CMSG_LEN(0)) / sizeof(int);
      for (std::size_t i = 0; i < count; ++i) {
        int fd = -1;
        std::memcpy(&fd, CMSG_DATA(h) + i * sizeof(int), sizeof(int));
        UniqueFd owned(fd);
        if (c.fds.size() < kMaxPendingFds)
          c.fds.push_back(std::move(owned));
        else
          too_many = true;
      }
    }
    if (too_many) {
      bump(counters_.bad_requests);
      writeNow(c.fd, protocol::errorReply(nullptr, ErrorCode::BadRequest,
                                          "more descriptors than requests that use them (at most " +
                                              std::to_string(kMaxPendingFds) + " ahead)"));
      drop(c.id, "too many descriptors");
      return;
    }
    if (n == 0) {
      c.read_closed = true;  // half-closed: answer what is pending, then close
      break;
    }
    c.last = Clock::now();
    c.in.append(buf, static_cast<std::size_t>(n));
    processInput(c);
  }
  if (c.dead) return;
  updateEvents(c);
  finishIfDone(c);
}

void ControlServer::processInput(Client& c) {
  // Not re-entered: answering a line releases slots, and release() comes back here. A client
  // being dropped has nothing more read.
  if (c.processing || c.closing) return;
  c.processing = true;
  struct Done {
    bool& flag;
    ~Done() { flag = false; }
  } done{c.processing};
  std::size_t start = 0;
  while (!c.dead && !c.closing && c.slots.size() < static_cast<std::size_t>(config_.max_requests_per_client) &&
         !outboxFull(c)) {
    const auto nl = c.in.find('\n', start);
    if (nl == std::string::npos) break;
    std::string_view line(c.in.data() + start, nl - start);
    start = nl + 1;
    if (line.size() > static_cast<std::size_t>(config_.max_line_bytes)) {
      bump(counters_.bad_requests);
      writeNow(c.fd, protocol::errorReply(
                         nullptr, ErrorCode::LineTooLong,
                         "a request line may have at most " + std::to_string(config_.max_line_bytes) + " bytes"));
      drop(c.id, "oversized line");
      return;
    }
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (!line.empty()) handleLine(c, line);
  }
  if (c.dead || c.closing) return;
  c.in.erase(0, start);
  // The length is checked before parsing: a line that never ends cannot grow the buffer. Lines
  // held back by the quota are complete and were read in bounded chunks.
  const auto nl = c.in.find('\n');
  if ((nl == std::string::npos ? c.in.size() : nl) > static_cast<std::size_t>(config_.max_line_bytes)) {
    bump(counters_.bad_requests);
    writeNow(c.fd, protocol::errorReply(
                       nullptr, ErrorCode::LineTooLong,
                       "a request line may have at most " + std::to_string(config_.max_line_bytes) + " bytes"));
    drop(c.id, "oversized line");
  }
}

void ControlServer::handleLine(Client& c, std::string_view line) {
  auto parsed = protocol::parseRequest(line);
  if (!parsed) {
    bump(counters_.bad_requests);
    answer(c, protocol::errorReply(parsed.error().id, parsed.error().code, parsed.error().message));
    return;
  }
  protocol::Request& req = parsed.value();
  // A descriptor announced with the request is claimed even when the request is refused, so the
  // next one cannot take it.
  std::shared_ptr<const UniqueFd> fd;
  if (req.body.is_object() && req.body.value("fd", false)) {
    if (c.fds.empty()) {
      bump(counters_.bad_requests);
      answer(c, protocol::errorReply(req.id, ErrorCode::BadRequest,
                                     "\"fd\": true, but no descriptor came with the request (SCM_RIGHTS)"));
      return;
    }
    fd = std::make_shared<const UniqueFd>(std::move(c.fds.front()));
    c.fds.pop_front();
  }
  if (protocol::isMutating(req.cmd, req.body) && !c.privileged) {
    bump(counters_.permission_denied);
    spdlog::warn("control: refused '{}' from uid {} (pid {}): not root and not in the control group",
                 protocol::toString(req.cmd), c.uid, c.pid);
    answer(c, protocol::errorReply(
                  req.id, ErrorCode::PermissionDenied,
                  std::string(protocol::toString(req.cmd)) + " needs root or membership of the control group"));
    return;
  }
  switch (req.cmd) {
    case protocol::Command::Version:
      answer(c, protocol::okReply(
                    req.id, {{"daemon", "saccaded"}, {"version", SACCADE_VERSION}, {"protocol", protocol::kVersion}}));
      return;
    case protocol::Command::Config:
      answer(c, protocol::okReply(req.id, effective_config_()));
      return;
    case protocol::Command::Watch:
      c.watching = true;
      answer(c, protocol::okReply(req.id, {{"watching", true}}));
      return;
    case protocol::Command::Live:
      subscribeLive(c, req);
      return;
    default:
      break;
  }
  const std::uint64_t seq = next_seq_++;
  const json id = req.id;
  // A search is answered once its sample is prepared (SIFT, seconds for a large image).
  const double wait_s = req.cmd == protocol::Command::Search ? config_.search_reply_timeout_s : config_.reply_timeout_s;
  ControlRequest cr{c.id, seq, std::move(req), c.privileged};
  cr.uid = c.uid;
  cr.gid = c.gid;
  cr.groups = c.groups;
  cr.fd = std::move(fd);
  if (!controller_.push(std::move(cr))) {
    bump(counters_.controller_queue_full);
    answer(c, protocol::errorReply(id, ErrorCode::Busy, "the controller's queue is full; try again"));
    return;
  }
  Slot slot;
  slot.seq = seq;
  slot.deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(wait_s));
  slot.id = id;
  c.slots.push_back(std::move(slot));
}

void ControlServer::answer(Client& c, std::string line) {
  Slot slot;
  slot.ready = true;
  slot.line = std::move(line);
  c.slots.push_back(std::move(slot));
  release(c);
}

void ControlServer::release(Client& c) {
  const std::size_t before = c.slots.size();
  while (!c.dead && !c.slots.empty() && c.slots.front().ready) {
    const std::string line = std::move(c.slots.front().line);
    c.slots.pop_front();
    send(c, line);
  }
  if (c.dead || c.slots.size() == before) return;
  // Room in the quota again: the lines already read first, then the socket.
  if (c.slots.size() < static_cast<std::size_t>(config_.max_requests_per_client) &&
      c.in.find('\n') != std::string::npos)
    processInput(c);
  if (!c.dead) updateEvents(c);
}

void ControlServer::send(Client& c, const std::string& line) {
  if (c.dead || c.closing) return;
  c.out.append(line);
  flush(c);
}

void ControlServer::updateEvents(Client& c) {
  if (c.dead || c.hung_up) return;
  c.read_paused = c.slots.size() >= static_cast<std::size_t>(config_.max_requests_per_client) || outboxFull(c);
  const bool want = c.out.size() > c.out_off;
  c.want_write = want;
  epoll_event ev{};
  ev.events = (c.read_closed || c.read_paused ? 0u : static_cast<unsigned>(EPOLLIN | EPOLLRDHUP)) |
              (want ? static_cast<unsigned>(EPOLLOUT) : 0u);
  ev.data.u64 = c.id;
  epoll_ctl(epoll_fd_, EPOLL_CTL_MOD, c.fd, &ev);
}

void ControlServer::finishIfDone(Client& c) {
  if (!c.dead && c.read_closed && c.slots.empty() && c.out.size() == c.out_off && c.in.find('\n') == std::string::npos)
    drop(c.id, "closed by peer");
}

void ControlServer::flush(Client& c) {
  const std::size_t off_before = c.out_off;
  while (c.out_off < c.out.size()) {
    const ssize_t n = ::send(c.fd, c.out.data() + c.out_off, c.out.size() - c.out_off, MSG_DONTWAIT | MSG_NOSIGNAL);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno == EAGAIN || errno == EWOULDBLOCK) break;
      drop(c.id, "write error");
      return;
    }
    c.out_off += static_cast<std::size_t>(n);
    c.last = Clock::now();
  }
  const bool taken = c.out_off != off_before;
  if (c.out_off == c.out.size()) {
    c.out.clear();
    c.out_off = 0;
  } else if (c.out_off > (1u << 16)) {
    c.out.erase(0, c.out_off);
    c.out_off = 0;
  }
  const std::size_t unsent = c.out.size() - c.out_off;
  if (c.closing) {
    if (unsent == 0) drop(c.id, "not reading its replies");
    return;
  }
  // A peer that does not read must never hold the daemon up: past the bound it is dropped.
  if (unsent > static_cast<std::size_t>(config_.max_output_bytes)) {
    dropUnread(c, std::to_string(unsent) +
                      " bytes of replies and events were not read, more than "
                      "control.max_output_bytes (" +
                      std::to_string(config_.max_output_bytes) + ")");
    return;
  }
  // Full and untaken since full_at: housekeeping() drops it after control.unread_timeout_s.
  const bool full = outboxFull(c);
  if (full && (!c.out_full || taken)) c.full_at = Clock::now();
  c.out_full = full;
  // Its replies went out: the requests that waited for that are read again.
  if (c.read_paused && !outboxFull(c) && !c.processing &&
      c.slots.size() < static_cast<std::size_t>(config_.max_requests_per_client)) {
    if (c.in.find('\n') != std::string::npos) processInput(c);
    if (c.dead) return;
    updateEvents(c);
  } else if ((unsent > 0) != c.want_write) {
    updateEvents(c);
  }
  finishIfDone(c);
}

bool ControlServer::outboxFull(const Client& c) const {
  return c.out.size() - c.out_off >= static_cast<std::size_t>(config_.max_output_bytes) / 2;
}

void ControlServer::dropUnread(Client& c, const std::string& why) {
  // A client dropped for not reading was reset without a word, or waited for the idle timeout
  // with its requests unread (issue 27): the line being sent is finished (up to the first line
  // end after what was sent: at most one whole reply more), what follows it is discarded, and
  // the reason comes last.
  const auto end = c.out.find('\n', c.out_off);
  c.out.resize(end == std::string::npos ? c.out_off : end + 1);
  c.out += protocol::errorReply(nullptr, ErrorCode::SlowReader,
                                "closing the connection: " + why + "; read the replies to what you ask");
  c.closing = true;
  c.read_closed = true;
  c.slots.clear();  // replies still owed are not sent
  c.closing_deadline =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(config_.drop_grace_s));
  spdlog::info("control: client {} (pid {}) does not read its replies: {}; closing it", c.id, c.pid, why);
  updateEvents(c);
  flush(c);
}

void ControlServer::drop(std::uint64_t id, const char* why) {
  auto it = clients_.find(id);
  if (it == clients_.end() || it->second->dead) return;
  it->second->dead = true;
  if (std::strcmp(why, "closed by peer") != 0) {
    bump(counters_.clients_dropped);
    spdlog::info("control: dropped client {} (pid {}): {}", id, it->second->pid, why);
  }
  doomed_.push_back(id);
}

void ControlServer::drainOutbox() {
  ServerMessage m;
  while (outbox_.try_dequeue(m)) {
    if (m.client == 0) {
      for (auto& [id, c] : clients_) {
        if (c->watching && !c->dead) {
          bump(counters_.events_sent);
          send(*c, m.line);
        }
      }
      continue;
    }
    auto it = clients_.find(m.client);
    if (it == clients_.end() || it->second->dead) continue;
    Client& c = *it->second;
    auto slot = std::find_if(c.slots.begin(), c.slots.end(), [&](const Slot& s) { return s.seq == m.seq && !s.ready; });
    if (slot == c.slots.end()) continue;  // already answered with a timeout
    slot->ready = true;
    slot->line = std::move(m.line);
    release(c);
  }
}

void ControlServer::housekeeping() {
  const auto now = Clock::now();
  const auto idle = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(config_.idle_timeout_s));
  const auto unread =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(config_.unread_timeout_s));
  for (auto& [id, cp] : clients_) {
    Client& c = *cp;
    if (c.dead) continue;
    bool expired = false;
    for (Slot& s : c.slots) {
      if (s.ready || now <= s.deadline) continue;
      s.ready = true;
      s.line = protocol::errorReply(s.id, ErrorCode::Timeout, "the controller did not answer in time");
      expired = true;
    }
    if (c.closing) {
      if (now > c.closing_deadline) drop(c.id, "not reading its replies");
      continue;
    }
    if (c.out_full && now - c.full_at > unread) {
      dropUnread(c, std::to_string(c.out.size() - c.out_off) + " bytes of replies unread for " +
                        fmtSeconds(config_.unread_timeout_s) + " (control.unread_timeout_s)");
      continue;
    }
    if (expired) release(c);
    if (c.dead || c.watching || !c.slots.empty() || now - c.last <= idle) continue;
    if (c.out.size() > c.out_off)  // its replies wait: told why, as above
      dropUnread(c, std::to_string(c.out.size() - c.out_off) + " bytes of replies unread and idle for " +
                        fmtSeconds(config_.idle_timeout_s) + " (control.idle_timeout_s)");
    else
      drop(c.id, "idle");
  }
  for (auto id : doomed_) {
    auto it = clients_.find(id);
    if (it == clients_.end()) continue;
    epoll_ctl(epoll_fd_, EPOLL_CTL_DEL, it->second->fd, nullptr);
    ::close(it->second->fd);
    clients_.erase(it);
  }
  doomed_.clear();
}

}  // namespace saccade::daemon
