// The saccade-ptu-sim executable: it prints its endpoints, the Modbus driver works against it,
// and the real Modbus master mbpoll (Debian) reads and writes its registers over TCP and RTU.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "pantilt/modbus_ptu.h"

namespace saccade::pantilt {
namespace {

// Runs saccade-ptu-sim with `args`; reads its "tcp HOST:PORT" / "rtu PATH" lines.
class SimProcess {
 public:
  explicit SimProcess(std::vector<std::string> args) {
    int out[2];
    if (::pipe(out) != 0) return;
    pid_ = ::fork();
    if (pid_ == 0) {
      ::dup2(out[1], STDOUT_FILENO);
      ::close(out[0]);
      ::close(out[1]);
      std::vector<char*> argv;
      static std::string exe = std::string(SACCADE_BIN_DIR) + "/saccade-ptu-sim";
      argv.push_back(exe.data());
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execv(exe.c_str(), argv.data());
      std::_Exit(127);
    }
    ::close(out[1]);
    fd_ = out[0];
    std::string buf;
    // An upper bound: the lines come within milliseconds, but a TSan build on a shared CPU took over 5 s.
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (std::chrono::steady_clock::now() < end && (port_ == 0 || (wants_rtu(args) && pts_.empty()))) {
      struct pollfd p {
        fd_, POLLIN, 0
      };
      if (::poll(&p, 1, 100) <= 0) continue;
      char c[256];
      const ssize_t n = ::read(fd_, c, sizeof c);
      if (n <= 0) break;
      buf.append(c, static_cast<size_t>(n));
      std::smatch m;
      if (std::regex_search(buf, m, std::regex("tcp [0-9.]+:([0-9]+)\n"))) port_ = std::stoi(m[1]);
      if (std::regex_search(buf, m, std::regex("rtu (/dev/[^\n]+)\n"))) pts_ = m[1];
      if (!wants_tcp(args) && !pts_.empty()) break;
    }
  }
  ~SimProcess() {
    if (pid_ > 0) {
      ::kill(pid_, SIGTERM);
      int status = 0;
      ::waitpid(pid_, &status, 0);
    }
    if (fd_ >= 0) ::close(fd_);
  }
  int port() const { return port_; }
  const std::string& pts() const { return pts_; }
  pid_t pid() const { return pid_; }

 private:
  static bool wants_rtu(const std::vector<std::string>& a) { return std::find(a.begin(), a.end(), "--rtu") != a.end(); }
  static bool wants_tcp(const std::vector<std::string>& a) {
    return std::find(a.begin(), a.end(), "--no-tcp") == a.end();
  }
  pid_t pid_ = -1;
  int fd_ = -1;
  int port_ = 0;
  std::string pts_;
};

struct CmdResult {
  int status = -1;
  std::string output;
};

CmdResult run(const std::string& cmd) {
  CmdResult r;
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return r;
  char buf[512];
  while (std::fgets(buf, sizeof buf, p)) r.output += buf;
  const int st = ::pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

// mbpoll prints "[ref]: \tvalue" per value read.
std::map<int, long> values(const std::string& out) {
  std::map<int, long> v;
  const std::regex re("\\[([0-9]+)\\]:\\s+(-?[0-9]+)");
  for (auto it = std::sregex_iterator(out.begin(), out.end(), re); it != std::sregex_iterator(); ++it) {
    v[std::stoi((*it)[1])] = std::stol((*it)[2]);
  }
  return v;
}

bool haveMbpoll() { return run("command -v mbpoll").status == 0; }

TEST(PtuSimTool, PrintsEndpointsAndServesTheDriverOverTcpAndRtu) {
  SimProcess sim({"--port", "0", "--rtu", "--ringing", "0"});
  ASSERT_GT(sim.port(), 0) << "no 'tcp' line from saccade-ptu-sim";
  ASSERT_FALSE(sim.pts().empty()) << "no 'rtu' line from saccade-ptu-sim";
  SteadyClock clock;
  for (auto kind : {ModbusLinkConfig::Kind::Tcp, ModbusLinkConfig::Kind::Rtu}) {
    ModbusPtuConfig c;
    c.link.kind = kind;
    c.link.port = sim.port();
    c.link.device = sim.pts();
    ModbusPtu ptu(c, PtuLimits{}, clock);
    ASSERT_TRUE(ptu.configure());
    ASSERT_TRUE(ptu.activate());
    const double pan = kind == ModbusLinkConfig::Kind::Tcp ? 12.5 : -7.25;
    ASSERT_TRUE(ptu.moveTo(pan, 4.0));
    bool reached = false;
    for (int i = 0; i < 400 && !reached; ++i) {
      auto r = ptu.targetReached();
      ASSERT_TRUE(r) << r.error().message();
      reached = r.value();
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    ASSERT_TRUE(reached);
    EXPECT_NEAR(ptu.position().value().pan_deg, pan, 0.011);
    ASSERT_TRUE(ptu.cleanup());
  }
}

TEST(PtuSimTool, RejectsNothingToServe) {
  const CmdResult r = run(std::string(SACCADE_BIN_DIR) + "/saccade-ptu-sim --no-tcp");
  EXPECT_EQ(r.status, 64);
  EXPECT_NE(r.output.find("nothing to serve"), std::string::npos) << r.output;
}

TEST(PtuSimTool, MbpollReadsAndWritesItsRegisters) {
  if (!haveMbpoll()) {
    std::printf("skipped: mbpoll is not installed (apt-get install mbpoll; tools/setup does)\n");
    GTEST_SKIP() << "mbpoll not installed";
  }
  SimProcess sim({"--port", "0", "--rtu", "--ringing", "0"});
  ASSERT_GT(sim.port(), 0);
  ASSERT_FALSE(sim.pts().empty());
  const std::string tcp = "mbpoll -m tcp -p " + std::to_string(sim.port()) + " -a 1 -0 -1 -o 1";
  const std::string rtu = "mbpoll -m rtu -b 115200 -P none -a 1 -0 -1 -o 1";

  // At rest at 0 and unpowered: actual positions 0, status 0 (not enabled).
  CmdResult r = run(tcp + " -t 3 -r 0 -c 6 127.0.0.1");
  ASSERT_EQ(r.status, 0) << r.output;
  auto v = values(r.output);
  ASSERT_EQ(v.size(), 6u) << r.output;
  for (const auto& [ref, val] : v) EXPECT_EQ(val, 0) << "input register " << ref;

  // Enable both axes (coils 0, 1), then write both targets as big-endian int32 (holding 0-3).
  r = run(tcp + " -t 0 -r 0 127.0.0.1 1 1");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("Written 2 references"), std::string::npos) << r.output;
  r = run(tcp + " -t 4:int -B -r 0 127.0.0.1 -- 2000 -1000");
  ASSERT_EQ(r.status, 0) << r.output;

  // Read back over RTU on the pty: targets, then (after the move) actuals and status bits.
  r = run(rtu + " -t 4:int -B -r 0 -c 2 " + sim.pts());
  ASSERT_EQ(r.status, 0) << r.output;
  v = values(r.output);
  EXPECT_EQ(v[0], 2000);
  EXPECT_EQ(v[2], -1000);
  std::this_thread::sleep_for(std::chrono::milliseconds(800));  // 20 deg takes about 0.3 s
  r = run(rtu + " -t 3:int -B -r 0 -c 2 " + sim.pts());
  ASSERT_EQ(r.status, 0) << r.output;
  v = values(r.output);
  EXPECT_EQ(v[0], 2000) << r.output;
  EXPECT_EQ(v[2], -1000) << r.output;
  r = run(rtu + " -t 3 -r 4 -c 2 " + sim.pts());
  ASSERT_EQ(r.status, 0) << r.output;
  v = values(r.output);
  EXPECT_EQ(v[4], 0b0101) << "pan status: enabled + reached";
  EXPECT_EQ(v[5], 0b0101) << "tilt status: enabled + reached";
}

TEST(PtuSimTool, MbpollSeesInjectedExceptions) {
  if (!haveMbpoll()) {
    std::printf("skipped: mbpoll is not installed\n");
    GTEST_SKIP() << "mbpoll not installed";
  }
  SimProcess sim({"--port", "0", "--exception", "2"});
  ASSERT_GT(sim.port(), 0);
  const CmdResult r = run("mbpoll -m tcp -p " + std::to_string(sim.port()) + " -a 1 -0 -1 -o 1 -t 3 -r 0 127.0.0.1");
  EXPECT_NE(r.output.find("Illegal data address"), std::string::npos) << r.output;
}

TEST(PtuSimTool, MbpollTargetOutsideTheLimitsIsRefusedAndFaultsTheAxis) {
  if (!haveMbpoll()) {
    std::printf("skipped: mbpoll is not installed\n");
    GTEST_SKIP() << "mbpoll not installed";
  }
  SimProcess sim({"--port", "0", "--pan-max", "30"});
  ASSERT_GT(sim.port(), 0);
  const std::string tcp = "mbpoll -m tcp -p " + std::to_string(sim.port()) + " -a 1 -0 -1 -o 1";
  CmdResult r = run(tcp + " -t 0 -r 0 127.0.0.1 1 1");  // enable both axes
  ASSERT_EQ(r.status, 0) << r.output;
  r = run(tcp + " -t 4:int -B -r 0 127.0.0.1 -- 4000");  // pan 40 degrees, beyond --pan-max 30
  EXPECT_NE(r.output.find("Illegal data value"), std::string::npos) << r.output;
  r = run(tcp + " -t 3 -r 4 -c 2 127.0.0.1");
  ASSERT_EQ(r.status, 0) << r.output;
  auto v = values(r.output);
  EXPECT_EQ(v[4], 0b1000) << "pan status: fault (and so not enabled)";
  EXPECT_EQ(v[5], 0b0101) << "tilt status: enabled + reached";
  r = run(tcp + " -t 4:int -B -r 0 -c 1 127.0.0.1");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(values(r.output)[0], 0) << "the refused target was not written";
}

}  // namespace
}  // namespace saccade::pantilt
