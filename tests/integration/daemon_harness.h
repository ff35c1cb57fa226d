// Test harness for the real saccaded binary: a temporary folder with a configuration, the daemon
// started as a child process (optionally socket-activated, with a test NOTIFY_SOCKET), and
// line-oriented socket clients. Thread-compatible; one harness per test.
#pragma once

#include <chrono>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <sys/types.h>

#include <nlohmann/json.hpp>

namespace saccade::test {

using nlohmann::json;
using Ms = std::chrono::milliseconds;

std::string binDir();

// Sanitizer builds run the daemon several times slower (TSan most), and a loaded 2-core CI machine
// slower still, so every wait of the harness for something the test expects, and the deadlines the
// tests assert, are multiplied by timeScale(): SACCADE_TEST_TIME_SCALE from the environment when
// it is a number >= 1, else 3 under AddressSanitizer, 6 under ThreadSanitizer, 1 otherwise. Lower
// bounds ("not before 250 ms") and the daemon's own configured timeouts are never scaled.
double timeScale();
Ms scaled(Ms timeout);

// A temporary folder, world-traversable (tests switch uid), removed at destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  const std::string& path() const { return path_; }
  std::string file(const std::string& name) const { return path_ + "/" + name; }
  void write(const std::string& name, const std::string& text) const;

 private:
  std::string path_;
};

// A datagram socket standing in for systemd's NOTIFY_SOCKET.
class NotifySocket {
 public:
  explicit NotifySocket(const std::string& path);
  ~NotifySocket();
  const std::string& path() const { return path_; }
  // Next datagram within timeout, or nullopt.
  std::optional<std::string> receive(Ms timeout);

 private:
  std::string path_;
  int fd_ = -1;
};

class Client {
 public:
  Client() = default;
  ~Client();
  Client(Client&& o) noexcept : fd_(o.fd_), buf_(std::move(o.buf_)) { o.fd_ = -1; }
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  // Returns false (with errno set) when the connection fails.
  bool connect(const std::string& socket_path);
  bool sendRaw(const std::string& bytes);
  bool sendLine(const std::string& line) { return sendRaw(line + "\n"); }
  // Next line within timeout; nullopt on timeout or EOF (eof() tells which).
  std::optional<std::string> readLine(Ms timeout = Ms(3000));
  // The same with an absolute deadline, used as given (callers scale it once).
  std::optional<std::string> readLineUntil(std::chrono::steady_clock::time_point deadline);
  // Sends a request and parses the next line as JSON (null JSON on failure).
  json request(const json& req, Ms timeout = Ms(3000));
  // The same with a descriptor passed beside the line (SCM_RIGHTS) and "fd": true in req.
  json requestWithFd(json req, int fd, Ms timeout = Ms(3000));
  bool sendLineWithFd(const std::string& line, int fd);
  bool eof() const { return eof_; }
  // True once the daemon has closed the connection (reads EOF or reset within timeout).
  bool closedByPeer(Ms timeout);
  int fd() const { return fd_; }
  void setReceiveBuffer(int bytes);

 private:
  int fd_ = -1;
  std::string buf_;
  bool eof_ = false;
};

struct DaemonOptions {
  std::string config_yaml;  // the configuration text (socket and scene are added)
  std::map<std::string, std::string> env;
  int listen_fd = -1;             // pass as LISTEN_FDS=1 (socket activation)
  std::vector<std::string> args;  // extra command-line arguments
  std::string socket_path;        // where clients connect, and the daemon binds without
                                  // listen_fd (default: <dir>/control.sock)
};

class Daemon {
 public:
  Daemon(const TempDir& dir, DaemonOptions options);
  ~Daemon();  // SIGKILL if still running

  const std::string& socket() const { return socket_; }
  pid_t pid() const { return pid_; }
  // Waits until the control socket accepts connections.
  bool waitReady(Ms timeout = Ms(5000));
  void signal(int sig);
  // Exit status (WEXITSTATUS) or -1 when it did not exit in time; -2 when killed by a signal.
  int waitExit(Ms timeout);
  std::string log() const;  // its stderr so far

 private:
  std::string socket_;
  std::string log_path_;
  pid_t pid_ = -1;
};

// Runs saccaded with a configuration file and returns (exit code, stderr).
// Runs a shell command; (exit code, stdout + stderr).
std::pair<int, std::string> shell(const std::string& cmd);

std::pair<int, std::string> runWithConfig(const TempDir& dir, const std::string& yaml,
                                          const std::vector<std::string>& extra_args = {});

// A default test configuration body: a temp socket is added by Daemon.
std::string baseConfig(const TempDir& dir);

// A protocol request (docs/protocol.md) and the error code of a reply ("" for none).
inline json req(const std::string& cmd, json extra = json::object()) {
  extra["v"] = 1;
  extra["cmd"] = cmd;
  return extra;
}

inline std::string errorCode(const json& reply) {
  if (!reply.is_object() || !reply.contains("error")) return "";
  return reply["error"].value("code", "");
}

}  // namespace saccade::test
