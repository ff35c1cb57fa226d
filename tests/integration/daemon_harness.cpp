// The harness around the real saccaded binary.
#include "daemon_harness.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "control/fd_passing.h"

namespace saccade::test {

// SACCADE_TEST_BIN_DIR runs the tests against other binaries (e.g. an older build, to show that a
// regression test fails there).
std::string binDir() {
  const char* env = std::getenv("SACCADE_TEST_BIN_DIR");
  return env && *env ? env : SACCADE_BIN_DIR;
}

namespace {
#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define SACCADE_TEST_ASAN 1
#endif
#if __has_feature(thread_sanitizer)
#define SACCADE_TEST_TSAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)
#define SACCADE_TEST_ASAN 1
#endif
#if defined(__SANITIZE_THREAD__)
#define SACCADE_TEST_TSAN 1
#endif

double defaultTimeScale() {
#if defined(SACCADE_TEST_TSAN)
  return 6.0;
#elif defined(SACCADE_TEST_ASAN)
  return 3.0;
#else
  return 1.0;
#endif
}
}  // namespace

double timeScale() {
  static const double scale = [] {
    if (const char* env = std::getenv("SACCADE_TEST_TIME_SCALE")) {
      char* end = nullptr;
      const double v = std::strtod(env, &end);
      if (end != env && *end == '\0' && v >= 1.0 && v <= 100.0) return v;
    }
    return defaultTimeScale();
  }();
  return scale;
}

Ms scaled(Ms timeout) { return Ms(static_cast<Ms::rep>(static_cast<double>(timeout.count()) * timeScale())); }

TempDir::TempDir() {
  char tmpl[] = "/tmp/saccade-it-XXXXXX";
  const char* p = ::mkdtemp(tmpl);
  path_ = p ? p : "/tmp";
  ::chmod(path_.c_str(), 0755);
}

TempDir::~TempDir() {
  std::error_code ec;
  if (path_ != "/tmp") std::filesystem::remove_all(path_, ec);
}

void TempDir::write(const std::string& name, const std::string& text) const { std::ofstream(file(name)) << text; }

NotifySocket::NotifySocket(const std::string& path) : path_(path) {
  fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  std::strncpy(a.sun_path, path.c_str(), sizeof(a.sun_path) - 1);
  ::unlink(path.c_str());
  ::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof(a));
}

NotifySocket::~NotifySocket() {
  if (fd_ >= 0) ::close(fd_);
  ::unlink(path_.c_str());
}

std::optional<std::string> NotifySocket::receive(Ms timeout) {
  pollfd p{fd_, POLLIN, 0};
  if (::poll(&p, 1, static_cast<int>(timeout.count())) <= 0) return std::nullopt;
  char buf[4096];
  const ssize_t n = ::recv(fd_, buf, sizeof(buf), 0);
  if (n <= 0) return std::nullopt;
  return std::string(buf, static_cast<std::size_t>(n));
}

Client::~Client() {
  if (fd_ >= 0) ::close(fd_);
}

bool Client::connect(const std::string& socket_path) {
  fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  std::strncpy(a.sun_path, socket_path.c_str(), sizeof(a.sun_path) - 1);
  if (::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof(a)) < 0) {
    const int e = errno;
    ::close(fd_);
    fd_ = -1;
    errno = e;
    return false;
  }
  return true;
}

void Client::setReceiveBuffer(int bytes) { ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &bytes, sizeof(bytes)); }

bool Client::sendRaw(const std::string& bytes) {
  std::size_t off = 0;
  while (off < bytes.size()) {
    const ssize_t n = ::send(fd_, bytes.data() + off, bytes.size() - off, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    off += static_cast<std::size_t>(n);
  }
  return true;
}

std::optional<std::string> Client::readLine(Ms timeout) {
  return readLineUntil(std::chrono::steady_clock::now() + scaled(timeout));
}

std::optional<std::string> Client::readLineUntil(std::chrono::steady_clock::time_point deadline) {
  for (;;) {
    const auto nl = buf_.find('\n');
    if (nl != std::string::npos) {
      std::string line = buf_.substr(0, nl);
      buf_.erase(0, nl + 1);
      return line;
    }
    const auto left = std::chrono::duration_cast<Ms>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0) return std::nullopt;
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(left)) <= 0) continue;
    char tmp[65536];
    const ssize_t n = ::recv(fd_, tmp, sizeof(tmp), 0);
    if (n <= 0) {
      eof_ = true;
      return std::nullopt;
    }
    buf_.append(tmp, static_cast<std::size_t>(n));
  }
}

json Client::request(const json& req, Ms timeout) {
  if (!sendLine(req.dump())) return nullptr;
  // search is answered once the daemon has the sample's SIFT features: allow it longer.
  if (req.value("cmd", "") == "search") timeout = std::max(timeout, Ms(10000));
  auto line = readLine(timeout);
  if (!line) return nullptr;
  return json::parse(*line, nullptr, false);
}

bool Client::sendLineWithFd(const std::string& line, int fd) {
  const std::string bytes = line + "\n";
  return saccade::daemon::sendWithFd(fd_, bytes.data(), bytes.size(), fd);
}

json Client::requestWithFd(json req, int fd, Ms timeout) {
  req["fd"] = true;
  if (!sendLineWithFd(req.dump(), fd)) return nullptr;
  if (req.value("cmd", "") == "search") timeout = std::max(timeout, Ms(10000));
  auto line = readLine(timeout);
  if (!line) return nullptr;
  return json::parse(*line, nullptr, false);
}

bool Client::closedByPeer(Ms timeout) {
  const auto deadline = std::chrono::steady_clock::now() + scaled(timeout);
  while (std::chrono::steady_clock::now() < deadline) {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, 50) <= 0) continue;
    char tmp[65536];
    const ssize_t n = ::recv(fd_, tmp, sizeof(tmp), MSG_DONTWAIT);
    if (n == 0 || (n < 0 && errno != EAGAIN && errno != EINTR)) return true;
  }
  return false;
}

std::string baseConfig(const TempDir& dir) {
  // An existing file for --check-config runs; started daemons load the real default scene.
  dir.write("scene.yaml", "# placeholder scene file\n");
  return "sim:\n  scene: " + std::string(SACCADE_SOURCE_DIR) +
         "/config/scenes/default.yaml\n  time_scale: 50\n"
         "logging:\n  sink: stderr\n  level: debug\n";
}

Daemon::Daemon(const TempDir& dir, DaemonOptions o)
    : socket_(dir.file("control.sock")), log_path_(dir.file("saccaded.log")) {
  dir.write("saccaded.yaml", o.config_yaml);
  const std::string config = dir.file("saccaded.yaml");
  // Without a passed listener, socket_path is also where the daemon binds.
  const std::string bound = o.listen_fd < 0 && !o.socket_path.empty() ? o.socket_path : socket_;
  if (!o.socket_path.empty()) socket_ = o.socket_path;
  pid_ = ::fork();
  if (pid_ == 0) {
    const int log = ::open(log_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(log, 2);
    ::dup2(log, 1);
    for (const auto& [k, v] : o.env) ::setenv(k.c_str(), v.c_str(), 1);
    if (o.listen_fd >= 0) {
      if (o.listen_fd != 3) {
        ::dup2(o.listen_fd, 3);
        ::close(o.listen_fd);
      }
      ::fcntl(3, F_SETFD, 0);
      ::setenv("LISTEN_FDS", "1", 1);
      ::setenv("LISTEN_PID", std::to_string(::getpid()).c_str(), 1);
    } else {
      ::unsetenv("LISTEN_FDS");
      ::unsetenv("LISTEN_PID");
    }
    if (o.env.find("NOTIFY_SOCKET") == o.env.end()) ::unsetenv("NOTIFY_SOCKET");
    ::unsetenv("JOURNAL_STREAM");
    std::vector<std::string> args{binDir() + "/saccaded", "--config", config, "--socket", bound};
    for (const auto& a : o.args) args.push_back(a);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
}

Daemon::~Daemon() {
  if (pid_ <= 0) return;
  int status = 0;
  if (::waitpid(pid_, &status, WNOHANG) == pid_) {
    // It ended on its own while the test took it to be running (no waitExit() asked for it). A
    // crash or a sanitizer report (halt_on_error exits non-zero) ends up here, also in a test
    // whose own checks were done before it happened: that fails the test, with the log.
    if (!(WIFEXITED(status) && WEXITSTATUS(status) == 0)) {
      ADD_FAILURE() << "saccaded (pid " << pid_ << ") ended during the test: "
                    << (WIFEXITED(status) ? "exit " + std::to_string(WEXITSTATUS(status))
                                          : "signal " + std::to_string(WTERMSIG(status)))
                    << "\n"
                    << log();
    }
    return;
  }
  ::kill(pid_, SIGKILL);
  ::waitpid(pid_, nullptr, 0);
}

bool Daemon::waitReady(Ms timeout) {
  const auto deadline = std::chrono::steady_clock::now() + scaled(timeout);
  while (std::chrono::steady_clock::now() < deadline) {
    Client c;
    if (c.connect(socket_)) {
      auto r = c.request({{"v", 1}, {"cmd", "version"}});
      if (r.is_object() && r.value("ok", false)) return true;
    }
    int status = 0;
    if (pid_ > 0 && ::waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      return false;
    }
    std::this_thread::sleep_for(Ms(20));
  }
  return false;
}

void Daemon::signal(int sig) {
  if (pid_ > 0) ::kill(pid_, sig);
}

int Daemon::waitExit(Ms timeout) {
  const auto deadline = std::chrono::steady_clock::now() + scaled(timeout);
  while (pid_ > 0) {
    int status = 0;
    const pid_t r = ::waitpid(pid_, &status, WNOHANG);
    if (r == pid_) {
      pid_ = -1;
      return WIFEXITED(status) ? WEXITSTATUS(status) : -2;
    }
    if (std::chrono::steady_clock::now() > deadline) return -1;
    std::this_thread::sleep_for(Ms(5));
  }
  return -1;
}

std::string Daemon::log() const {
  std::ifstream in(log_path_);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::pair<int, std::string> runWithConfig(const TempDir& dir, const std::string& yaml,
                                          const std::vector<std::string>& extra_args) {
  dir.write("check.yaml", yaml);
  // A run that never ends (--exit-when-done waiting for ever) fails its test instead of hanging CI:
  // coreutils timeout ends it after 120 s (scaled) with exit code 124.
  const long limit_s = std::lround(120 * timeScale());
  std::string cmd = "timeout -k 5 " + std::to_string(limit_s) + " " + binDir() + "/saccaded --config " +
                    dir.file("check.yaml") + " --socket " + dir.file("check.sock");
  for (const auto& a : extra_args) cmd += " " + a;
  return shell(cmd);
}

std::pair<int, std::string> shell(const std::string& cmd) {
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  std::string out;
  char buf[4096];
  while (p && std::fgets(buf, sizeof(buf), p)) out += buf;
  const int status = p ? ::pclose(p) : -1;
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

}  // namespace saccade::test
