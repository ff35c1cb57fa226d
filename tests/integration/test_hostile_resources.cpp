// Hostile clients, round two (issue 27): what a client sends must not leak a descriptor, a buffer or
// a temporary file, and must not spin the control thread. Each test counts the daemon's
// descriptors, the files in its temporary folder and its peak RSS before and after.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include <sys/resource.h>
#include <sys/socket.h>

#include "daemon_fixture.h"

namespace saccade::test {
namespace {

namespace fs = std::filesystem;

int fdCount(pid_t pid) {
  int n = 0;
  std::error_code ec;
  for (auto it = fs::directory_iterator("/proc/" + std::to_string(pid) + "/fd", ec);
       !ec && it != fs::directory_iterator(); ++it)
    ++n;
  return n;
}

// A field of /proc/PID/status in kB (VmHWM: the peak RSS).
long statusKb(pid_t pid, const std::string& field) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind(field + ":", 0) == 0) return std::stol(line.substr(field.size() + 1));
  return -1;
}

// User and system CPU time of the process, seconds.
double cpuSeconds(pid_t pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/stat");
  std::string all((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  std::istringstream rest(all.substr(all.rfind(')') + 2));
  std::string field;
  unsigned long long utime = 0, stime = 0;
  for (int i = 3; i <= 15 && rest >> field; ++i) {
    if (i == 14) utime = std::stoull(field);
    if (i == 15) stime = std::stoull(field);
  }
  return static_cast<double>(utime + stime) / static_cast<double>(::sysconf(_SC_CLK_TCK));
}

// The descriptor count once it is back to at most `limit` (a received descriptor is closed when the
// controller drops the request, a moment after its reply), or the last count after 2 s.
int fdCountSettled(pid_t pid, int limit) {
  int n = fdCount(pid);
  for (int i = 0; i < 100 && n > limit; ++i) {
    std::this_thread::sleep_for(Ms(20));
    n = fdCount(pid);
  }
  return n;
}

std::size_t filesIn(const std::string& dir) {
  std::size_t n = 0;
  for (auto it = fs::directory_iterator(dir); it != fs::directory_iterator(); ++it) ++n;
  return n;
}

std::size_t occurrences(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

class SampleTest : public DaemonTest {
 protected:
  // A daemon whose temporary folder (TMPDIR, OPENCV_TEMP_PATH) is tmp_.
  void startWithTmp(const std::string& yaml = "") {
    tmp_ = dir_.file("tmp");
    fs::create_directory(tmp_);
    start(yaml, {{"TMPDIR", tmp_}, {"OPENCV_TEMP_PATH", tmp_}});
  }
  // Searches with the file passed as a descriptor opened with flags; the reply.
  json searchWithFd(Client& c, const std::string& file, int flags = O_RDONLY) {
    const int fd = ::open(file.c_str(), flags | O_CLOEXEC);
    EXPECT_GE(fd, 0) << file;
    json r = c.requestWithFd(req("search", {{"sample", file}, {"count", 1}}), fd, scaled(Ms(20000)));
    ::close(fd);
    return r;
  }
  std::string tmp_;
};

TEST_F(SampleTest, HostileHdrSampleLeavesNoTemporaryFileAndNoDescriptor) {
  // A Radiance HDR sample with an oversized header made OpenCV copy it to __opencv_temp.* (0644)
  // and throw, leaking the file and its descriptor: 20 requests, descriptors 10 -> 30.
  startWithTmp();
  const std::string hdr = dir_.file("sample.hdr");
  {
    std::ofstream f(hdr, std::ios::binary);
    // Dimensions past OpenCV's bound: it throws after writing the temporary copy.
    f << "#?RADIANCE\n" << std::string(100, 'A') << "\nFORMAT=32-bit_rle_rgbe\n\n-Y 2000000 +X 2\n";
    f << std::string(1 << 20, '\x01');
  }
  Client c = connect();
  ASSERT_TRUE(c.request(req("status")).value("ok", false));  // accepted: its socket is counted
  const int fds_before = fdCount(daemon_->pid());
  for (int i = 0; i < 20; ++i) {
    const json r = searchWithFd(c, hdr);
    ASSERT_FALSE(r.value("ok", false)) << r.dump();
    const std::string msg = r["error"].value("message", "");
    EXPECT_NE(msg.find("format Radiance HDR is not allowed"), std::string::npos) << msg;
  }
  EXPECT_EQ(filesIn(tmp_), 0u) << "files left in the daemon's temporary folder";
  EXPECT_LE(fdCountSettled(daemon_->pid(), fds_before), fds_before) << "descriptors leaked";
  EXPECT_EQ(c.request(req("status"))["result"]["state"], "idle");
}

TEST_F(SampleTest, HostileDecompressionBombIsRefusedBeforeDecoding) {
  // A PNG declaring 32000 x 32000: 3.1 GB of RSS and 21.6 s of preparation, other clients busy.
  startWithTmp();
  std::string png = std::string("\x89PNG\r\n\x1a\n", 8) + std::string("\0\0\0\x0dIHDR", 8);
  png += std::string("\0\0\x7d\0\0\0\x7d\0\x08\x02\0\0\0", 13) + std::string(4, '\0');  // 32000 x 32000 RGB
  png += std::string("\0\0\x10\0IDAT", 8) + std::string(4096, '\0');
  const std::string bomb = dir_.file("bomb.png");
  std::ofstream(bomb, std::ios::binary) << png;
  Client c = connect();
  ASSERT_TRUE(c.request(req("status")).value("ok", false));  // accepted: its socket is counted
  const int fds_before = fdCount(daemon_->pid());
  const long hwm_before = statusKb(daemon_->pid(), "VmHWM");
  const auto t0 = Clock::now();
  const json r = searchWithFd(c, bomb);
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  ASSERT_FALSE(r.value("ok", false)) << r.dump();
  const std::string msg = r["error"].value("message", "");
  EXPECT_NE(msg.find("32000 x 32000 = 1024000000 pixels, more than the 40000000 allowed (verify.max_sample_pixels)"),
            std::string::npos)
      << msg;
  EXPECT_LT(s, 2.0 * timeScale());
  EXPECT_LT(statusKb(daemon_->pid(), "VmHWM") - hwm_before, 100 * 1024) << "peak RSS grew";
  EXPECT_LE(fdCountSettled(daemon_->pid(), fds_before), fds_before);
  EXPECT_EQ(filesIn(tmp_), 0u);
  Client c2 = connect();
  EXPECT_TRUE(c2.request(req("status")).value("ok", false));
}

TEST_F(SampleTest, HostileSampleDescriptorNotOpenForReadingIsNamed) {
  // An O_PATH or write-only descriptor got "cannot read it as an image".
  startWithTmp();
  const std::string sample = std::string(SACCADE_DATA_DIR) + "/box.png";
  Client c = connect();
  json r = searchWithFd(c, sample, O_PATH);
  EXPECT_NE(r["error"].value("message", "").find("not open for reading (O_PATH)"), std::string::npos) << r.dump();
  const std::string copy = dir_.file("copy.png");
  fs::copy_file(sample, copy);
  r = searchWithFd(c, copy, O_WRONLY);
  EXPECT_NE(r["error"].value("message", "").find("not open for reading (write-only)"), std::string::npos) << r.dump();
}

TEST_F(SampleTest, HostileSamplePixelLimitIsConfigured) {
  startWithTmp("verify:\n  max_sample_pixels: 10000\n");
  Client c = connect();
  const json r = searchWithFd(c, std::string(SACCADE_DATA_DIR) + "/box.png");
  ASSERT_FALSE(r.value("ok", false)) << r.dump();
  EXPECT_NE(r["error"].value("message", "").find("more than the 10000 allowed (verify.max_sample_pixels)"),
            std::string::npos)
      << r.dump();
  EXPECT_EQ(c.request(req("config"))["result"]["verify"]["max_sample_pixels"], 10000);
}

TEST_F(DaemonTest, HostileDescriptorExhaustionNeitherSpinsNorFloodsTheLog) {
  // At the descriptor limit the control thread logged "accept: Too many open files" 1.6 million
  // times in 10 s at 87 % CPU, and new clients timed out.
  start("control:\n  max_clients: 4096\n  max_connects_per_uid_s: 100000\n");
  const pid_t pid = daemon_->pid();
  Client first = connect();
  ASSERT_TRUE(first.request(req("status")).value("ok", false));
  const int base = fdCount(pid);
  rlimit lim{};
  ASSERT_EQ(::prlimit(pid, RLIMIT_NOFILE, nullptr, &lim), 0) << std::strerror(errno);
  const rlimit old = lim;
  lim.rlim_cur = static_cast<rlim_t>(base + 8);
  ASSERT_EQ(::prlimit(pid, RLIMIT_NOFILE, &lim, nullptr), 0) << std::strerror(errno);
  std::vector<Client> clients;
  for (int i = 0; i < 30; ++i) {
    Client c;
    if (c.connect(daemon_->socket())) clients.push_back(std::move(c));
  }
  std::this_thread::sleep_for(Ms(500));
  const double cpu0 = cpuSeconds(pid);
  const auto t0 = Clock::now();
  std::this_thread::sleep_for(Ms(2000));
  const double cpu = cpuSeconds(pid) - cpu0;
  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
  EXPECT_LT(cpu, 0.3 * wall) << "the daemon spun at the descriptor limit";
  // Some of the clients beyond the limit were told why.
  int told = 0;
  for (auto& c : clients) {
    auto l = c.readLine(Ms(50));
    if (l && l->find("out of file descriptors") != std::string::npos) ++told;
  }
  EXPECT_GT(told, 0);
  const std::string log = daemon_->log();
  EXPECT_GE(occurrences(log, "control: accept:"), 1u) << log;
  EXPECT_LE(occurrences(log, "control: accept:"), 2u) << "logged more than once per interval";
  const json st = first.request(req("status"));
  ASSERT_TRUE(st.value("ok", false)) << st.dump();
  EXPECT_GT(st["result"]["counters"]["accept_fd_exhausted"].get<int>(), 0) << st.dump();
  // Descriptors free again: new clients are served.
  clients.clear();
  ASSERT_EQ(::prlimit(pid, RLIMIT_NOFILE, &old, nullptr), 0);
  bool served = false;
  for (int i = 0; i < 50 && !served; ++i) {
    Client c;
    served = c.connect(daemon_->socket()) && c.request(req("status"), Ms(1000)).value("ok", false);
    if (!served) std::this_thread::sleep_for(Ms(100));
  }
  EXPECT_TRUE(served) << daemon_->log();
}

// ------------------------------------------------------------------------------ back-pressure

TEST_F(DaemonTest, HostileWriterThatReadsLateGetsEveryReply) {
  // 3000 status requests sent before reading: the connection was reset with 764 replies missing.
  start();
  Client c = connect();
  const int n = 3000;
  std::string burst;
  for (int i = 0; i < n; ++i) burst += req("status", {{"id", i}}).dump() + "\n";
  // The daemon stops reading while the replies are unread: the writer must not wait for the reader.
  bool sent = false;
  std::thread writer([&] { sent = c.sendRaw(burst); });
  std::this_thread::sleep_for(Ms(1000));  // write before read
  int got = 0;
  for (; got < n; ++got) {
    auto line = c.readLine(Ms(10000));
    if (!line) break;
    const json r = json::parse(*line);
    if (r["id"] != got || !r.value("ok", false)) {
      ADD_FAILURE() << "reply " << got << ": " << *line;
      break;
    }
  }
  writer.join();
  EXPECT_TRUE(sent);
  EXPECT_EQ(got, n) << "replies missing";
  Client other = connect();
  const json st = other.request(req("status"));
  EXPECT_EQ(st["result"]["counters"]["clients_dropped"], 0) << st.dump();
}

TEST_F(DaemonTest, HostileClientThatNeverReadsIsToldWhyBeforeItIsClosed) {
  // A client that writes and never reads waited, its requests unread, for control.idle_timeout_s
  // (300 s) and was then closed without a word (issue 27, point 5). Now: its outbox full and
  // untaken for control.unread_timeout_s, the backlog is discarded, a last slow_reader line says
  // why, and it has control.drop_grace_s to take what is left before it is closed.
  start("control:\n  max_output_bytes: 65536\n  unread_timeout_s: 1\n  drop_grace_s: 10\n");
  Client other = connect();
  ASSERT_TRUE(other.request(req("status")).value("ok", false));  // accepted: its socket is counted
  const int fds_before = fdCount(daemon_->pid());
  Client lazy = connect();
  lazy.setReceiveBuffer(4096);
  const int n = 3000;
  std::string burst;
  for (int i = 0; i < n; ++i) burst += req("status", {{"id", i}}).dump() + "\n";
  std::thread writer([&] { lazy.sendRaw(burst); });  // blocks while the daemon reads none; fails once closed
  bool told = false;
  for (const auto t0 = Clock::now(); !told && Clock::now() - t0 < scaled(Ms(10000));) {
    std::this_thread::sleep_for(Ms(50));
    told = logShows("does not read its replies");
  }
  ASSERT_TRUE(told) << daemon_->log();
  // Meanwhile the daemon serves everyone else.
  EXPECT_TRUE(other.request(req("version")).value("ok", false));
  // Now it reads: the replies that were out, in order, then the reason, then the end.
  int got = 0;
  json last;
  while (auto line = lazy.readLine(Ms(5000))) {
    const json j = json::parse(*line);
    if (!j.value("ok", false)) {
      last = j;
      break;
    }
    EXPECT_EQ(j["id"], got) << *line;
    ++got;
  }
  EXPECT_GT(got, 0);
  EXPECT_LT(got, n) << "nothing was discarded";
  ASSERT_FALSE(last.is_null()) << "no reason line after " << got << " replies; " << daemon_->log();
  EXPECT_EQ(errorCode(last), "slow_reader") << last.dump();
  EXPECT_NE(last["error"].value("message", "").find("control.unread_timeout_s"), std::string::npos) << last.dump();
  EXPECT_FALSE(lazy.readLine(Ms(5000)).has_value()) << "a line after the reason";
  EXPECT_TRUE(lazy.eof()) << "not closed after its last line";
  ::shutdown(lazy.fd(), SHUT_RDWR);  // the writer returns either way
  writer.join();
  // Its descriptor is released; the daemon counts the drop and goes on.
  EXPECT_LE(fdCountSettled(daemon_->pid(), fds_before), fds_before);
  const json st = other.request(req("status"));
  ASSERT_TRUE(st.value("ok", false)) << st.dump();
  EXPECT_EQ(st["result"]["counters"]["clients_dropped"], 1) << st.dump();
  expectAlive();
}

}  // namespace
}  // namespace saccade::test
