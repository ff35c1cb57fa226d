// Shared by the hardware-engine and robot-path integration tests: requests, watch helpers, and
// saccade-ptu-sim as a child process.
#pragma once

#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "daemon_harness.h"

namespace saccade::test::hw {

using Clock = std::chrono::steady_clock;

inline std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class PtuSim {
 public:
  // port 0: any free port (port() says which); else that one (a restarted drive).
  explicit PtuSim(const TempDir& dir, const std::vector<std::string>& extra = {}, int port = 0)
      : log_(dir.file("ptu-sim.log")) {
    int out[2];
    if (::pipe(out) != 0) return;
    pid_ = ::fork();
    if (pid_ == 0) {
      ::dup2(out[1], 1);
      const int log = ::open(log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(log, 2);
      ::close(out[0]);
      std::vector<std::string> args{binDir() + "/saccade-ptu-sim", "--port", std::to_string(port)};
      for (const auto& a : extra) args.push_back(a);
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
    ::close(out[1]);
    // First line: "tcp 127.0.0.1:PORT".
    std::string line;
    char ch = 0;
    while (::read(out[0], &ch, 1) == 1 && ch != '\n') line += ch;
    ::close(out[0]);
    const auto colon = line.rfind(':');
    if (line.rfind("tcp ", 0) == 0 && colon != std::string::npos) port_ = std::stoi(line.substr(colon + 1));
  }
  ~PtuSim() { stop(); }
  int port() const { return port_; }
  // Stops it; its stderr (the request counts it prints at exit).
  std::string stop() {
    if (pid_ > 0) {
      ::kill(pid_, SIGTERM);
      ::waitpid(pid_, nullptr, 0);
      pid_ = -1;
    }
    return readFile(log_);
  }

 private:
  std::string log_;
  pid_t pid_ = -1;
  int port_ = -1;
};

inline std::string modbusPtu(int port) {
  return "ptu:\n  stabilisation_s: 0.3\n  tilt_min_deg: -30\n  tilt_max_deg: 30\n  max_speed_deg_s: 180\n"
         "  modbus:\n    transport: tcp\n    host: 127.0.0.1\n    port: " +
         std::to_string(port) + "\n";
}

inline json waitEventUntil(Client& w, const std::string& kind, Clock::time_point deadline,
                           const std::string& state = "") {
  while (Clock::now() < deadline) {
    auto line = w.readLineUntil(deadline);
    if (!line) break;
    auto j = json::parse(*line, nullptr, false);
    if (j.value("event", "") == kind && (state.empty() || j.value("state", "") == state)) return j;
  }
  return nullptr;
}

inline json waitEvent(Client& w, const std::string& kind, Ms timeout, const std::string& state = "") {
  return waitEventUntil(w, kind, Clock::now() + scaled(timeout), state);
}

// An engine's fault report (docs/config.md "faults:"): device, kind, action, and a detail that
// contains `detail`.
inline void expectReport(const json& report, const std::string& device, const std::string& kind,
                         const std::string& action, const std::string& detail) {
  EXPECT_EQ(report.value("device", ""), device) << report.dump();
  EXPECT_EQ(report.value("fault", ""), kind) << report.dump();
  EXPECT_EQ(report.value("action", ""), action) << report.dump();
  EXPECT_NE(report.value("detail", "").find(detail), std::string::npos) << report.dump();
}

// The next `kind` event whose message contains `text`.
inline json waitMessage(Client& w, const std::string& kind, const std::string& text, Ms timeout) {
  const auto deadline = Clock::now() + scaled(timeout);
  while (Clock::now() < deadline) {
    json j = waitEventUntil(w, kind, deadline);
    if (j.is_null()) break;
    if (j.value("message", "").find(text) != std::string::npos) return j;
  }
  return nullptr;
}

}  // namespace saccade::test::hw
