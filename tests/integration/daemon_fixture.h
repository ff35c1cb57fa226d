// The fixture and helpers of the daemon's integration tests (test_daemon.cpp, test_hostile.cpp):
// a daemon on a temporary socket, request builders, and running a client as another uid.
#pragma once

#include <cerrno>
#include <chrono>
#include <cstring>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <grp.h>
#include <pwd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "daemon_harness.h"

namespace saccade::test {

using Clock = std::chrono::steady_clock;

class DaemonTest : public ::testing::Test {
 protected:
  void start(const std::string& extra_yaml = "", std::map<std::string, std::string> env = {}, int listen_fd = -1,
             const std::string& socket_path = "") {
    DaemonOptions o;
    o.socket_path = socket_path;
    o.config_yaml = baseConfig(dir_) + extra_yaml;
    o.env = std::move(env);
    o.listen_fd = listen_fd;
    daemon_ = std::make_unique<Daemon>(dir_, o);
    ASSERT_TRUE(daemon_->waitReady()) << daemon_->log();
  }
  Client connect() {
    Client c;
    EXPECT_TRUE(c.connect(daemon_->socket())) << std::strerror(errno);
    return c;
  }
  void expectAlive() {
    Client c = connect();
    auto r = c.request(req("status"));
    ASSERT_TRUE(r.is_object()) << daemon_->log();
    EXPECT_TRUE(r.value("ok", false)) << r.dump();
  }
  // The log is written by spdlog's own thread: a line may land a moment after the event or
  // reply that follows it on the socket.
  bool logShows(const std::string& text) const {
    const auto deadline = Clock::now() + scaled(Ms(5000));
    while (daemon_->log().find(text) == std::string::npos) {
      if (Clock::now() > deadline) return false;
      std::this_thread::sleep_for(Ms(20));
    }
    return true;
  }
  TempDir dir_;
  std::unique_ptr<Daemon> daemon_;
};

// Runs fn in a child with uid nobody (and extra supplementary groups); returns its exit code.
inline int asNobody(const std::vector<gid_t>& groups, const std::function<int()>& fn) {
  passwd* pw = ::getpwnam("nobody");
  if (!pw) return 200;
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (::setgroups(groups.size(), groups.data()) != 0 || ::setgid(pw->pw_gid) != 0 || ::setuid(pw->pw_uid) != 0)
      ::_exit(201);
    ::_exit(fn());
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 202;
}

// A listening socket as systemd's saccaded.socket would pass it, but open to every user so that
// only the daemon's SO_PEERCRED check stands between a stranger and the search.
inline int openListenSocket(const std::string& path) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  std::strncpy(a.sun_path, path.c_str(), sizeof(a.sun_path) - 1);
  ::unlink(path.c_str());
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0) return -1;
  ::chmod(path.c_str(), 0666);
  ::listen(fd, 64);
  return fd;
}

class DaemonPeerTest : public DaemonTest {
 protected:
  void SetUp() override {
    if (::geteuid() != 0) GTEST_SKIP() << "needs root to switch to uid nobody";
    if (!::getpwnam("nobody")) GTEST_SKIP() << "no user nobody";
    group* g = ::getgrnam("daemon");
    if (!g) GTEST_SKIP() << "no group daemon to stand for the control group";
    control_gid_ = g->gr_gid;
    // Another uid reaches the socket only through directories it may search (some chroots have a
    // root directory of mode 0700).
    for (const char* dir : {"/", "/tmp"}) {
      struct stat st {};
      if (::stat(dir, &st) != 0 || !(st.st_mode & S_IXOTH)) {
        GTEST_SKIP() << dir << " is not searchable by other users (mode " << std::oct << (st.st_mode & 07777)
                     << "): a peer with another uid cannot reach any socket here";
      }
    }
  }
  gid_t control_gid_ = 0;
};

}  // namespace saccade::test
