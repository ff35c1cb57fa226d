// record start|stop through the real daemon and saccadectl (docs/recording.md): the bag goes
// into the client's own descriptor; bad descriptors, paths without one, files the client may not
// write and a stop without a start are refused; record.dir keeps one bag per search under its cap.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "daemon_fixture.h"

namespace saccade::test {
namespace {

namespace fs = std::filesystem;

const std::string kBox = std::string(SACCADE_DATA_DIR) + "/box.png";

std::pair<int, std::string> ctl(const std::string& socket, const std::string& args) {
  return shell(binDir() + "/saccadectl --socket " + socket + " " + args);
}

// ROS bag format 2.0 starts with this line (wiki.ros.org/Bags/Format/2.0).
bool isBag(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string head(13, '\0');
  in.read(head.data(), 13);
  return in && head == "#ROSBAG V2.0\n";
}

// `record start` into bag, passed by descriptor as saccadectl does; the reply.
json recordInto(Client& c, const std::string& bag) {
  const int fd = ::open(bag.c_str(), O_WRONLY | O_CREAT, 0644);
  if (fd < 0) return json{{"ok", false}, {"error", std::string("cannot create ") + bag}};
  json r = c.requestWithFd(req("record", {{"action", "start"}, {"file", bag}}), fd);
  ::close(fd);
  return r;
}

TEST_F(DaemonTest, RecordStartAndStopOverTheSocketWriteTheSearchIntoThePassedDescriptor) {
  start();
  const std::string bag = dir_.file("search.bag");
  Client c = connect();
  json r = recordInto(c, bag);
  ASSERT_TRUE(r.value("ok", false)) << r.dump();
  EXPECT_EQ(r["result"]["file"], bag);
  // status shows the recording while it runs.
  json st = c.request(req("status"))["result"];
  EXPECT_EQ(st["record"]["active"], true) << st.dump();
  auto [code, out] = ctl(daemon_->socket(), "search " + kBox + " --count 4 --wait");
  EXPECT_EQ(code, 0) << out;
  r = c.request(req("record", {{"action", "stop"}}), scaled(Ms(20000)));
  ASSERT_TRUE(r.value("ok", false)) << r.dump();
  EXPECT_GT(r["result"]["messages"].get<int>(), 20) << r.dump();
  EXPECT_EQ(r["result"]["dropped"], 0) << r.dump();
  EXPECT_TRUE(r["result"]["error"].is_null()) << r.dump();
  EXPECT_TRUE(isBag(bag));
  EXPECT_EQ(fs::file_size(bag), r["result"]["bytes"].get<std::uintmax_t>());
  st = c.request(req("status"))["result"];
  EXPECT_EQ(st["record"]["active"], false) << st.dump();
  expectAlive();
}

// SIGTERM while a recording runs (systemctl stop during a search): the bag is closed before the
// threads end, so it is a whole bag in the client's file, and saccaded exits 0. Before, the
// recorder was stopped by the destructors after the log had shut down: a segfault at exit.
TEST_F(DaemonTest, SigtermDuringARecordingClosesTheBagAndExitsZero) {
  start();
  const std::string bag = dir_.file("cut.bag");
  Client c = connect();
  json r = recordInto(c, bag);
  ASSERT_TRUE(r.value("ok", false)) << r.dump();
  r = c.request(req("search", {{"sample", kBox}, {"count", 4}}), scaled(Ms(20000)));
  ASSERT_TRUE(r.value("ok", false)) << r.dump();
  std::this_thread::sleep_for(Ms(1000));  // some frames recorded
  daemon_->signal(SIGTERM);
  EXPECT_EQ(daemon_->waitExit(Ms(5000)), 0) << daemon_->log();
  EXPECT_TRUE(isBag(bag)) << daemon_->log();
  // Closed: indexed, so that an independent reader opens it (an unclosed bag raises
  // ROSBagUnindexedException), with the frames recorded before the signal.
  auto [code, out] = shell(
      "/usr/bin/python3 -c 'import rosbag, sys; b = rosbag.Bag(sys.argv[1]); "
      "print(b.get_message_count())' " +
      bag);
  ASSERT_EQ(code, 0) << out;
  EXPECT_GT(std::stoi(out), 10) << out;
}

// The fixation lines of a search --wait, without the progress and times.
std::vector<std::string> fixations(const std::string& out) {
  std::vector<std::string> lines;
  std::size_t at = 0;
  while ((at = out.find("fixation ", at)) != std::string::npos) {
    const std::size_t end = out.find('[', at);
    std::string line = out.substr(at, end - at);  // up to "[truth: ...]" (a recording has none)
    while (!line.empty() && line.back() == ' ') line.pop_back();
    if (line.find("->") != std::string::npos) lines.push_back(line);
    at = out.find('\n', at);
  }
  return lines;
}

TEST_F(DaemonTest, SaccadedReplaysARecordingItMadeToTheSameFixations) {
  start();
  const std::string bag = dir_.file("robot.bag");
  auto [c1, o1] = ctl(daemon_->socket(), "record start " + bag);
  ASSERT_EQ(c1, 0) << o1;
  auto [code, recorded] = ctl(daemon_->socket(), "search " + kBox + " --count 4 --wait");
  ASSERT_EQ(code, 0) << recorded;
  auto [c2, o2] = ctl(daemon_->socket(), "record stop");
  ASSERT_EQ(c2, 0) << o2;
  daemon_.reset();  // the next daemon binds the same socket

  start("drivers:\n  camera: replay\nreplay:\n  file: " + bag + "\n");
  auto [c3, replayed] = ctl(daemon_->socket(), "search " + kBox + " --count 4 --wait");
  EXPECT_EQ(c3, 0) << replayed << daemon_->log();
  const auto a = fixations(recorded), b = fixations(replayed);
  ASSERT_FALSE(a.empty()) << recorded;
  EXPECT_EQ(a, b) << recorded << "\n---\n" << replayed;
  Client c = connect();
  const json st = c.request(req("status"))["result"];
  EXPECT_EQ(st["devices"]["cameras"]["driver"], "replay") << st.dump();
}

TEST_F(DaemonTest, SaccadectlRecordsWithTheUsersOwnFileAndRelativePaths) {
  start();
  auto [code, out] = shell("cd " + dir_.path() + " && " + binDir() + "/saccadectl --socket " + daemon_->socket() +
                           " record start rel.bag");
  ASSERT_EQ(code, 0) << out;
  auto [c2, o2] = ctl(daemon_->socket(), "record start " + dir_.file("second.bag"));
  EXPECT_EQ(c2, 1) << o2;  // invalid_state: one recording at a time
  EXPECT_NE(o2.find("a recording is running"), std::string::npos) << o2;
  EXPECT_FALSE(fs::exists(dir_.file("second.bag"))) << "a refused record start leaves no file behind";
  auto [c3, o3] = ctl(daemon_->socket(), "record stop");
  EXPECT_EQ(c3, 0) << o3;
  EXPECT_TRUE(isBag(dir_.file("rel.bag")));
}

TEST_F(DaemonTest, RecordStopWithoutStartIsInvalidState) {
  start();
  Client c = connect();
  const json r = c.request(req("record", {{"action", "stop"}}));
  EXPECT_EQ(errorCode(r), "invalid_state") << r.dump();
  EXPECT_NE(r["error"]["message"].get<std::string>().find("no recording is running"), std::string::npos);
  auto [code, out] = ctl(daemon_->socket(), "record stop");
  EXPECT_EQ(code, 1) << out;
}

TEST_F(DaemonTest, RecordRefusesBadDescriptorsAndPathsWithoutOne) {
  start();
  Client c = connect();
  const std::string file = dir_.file("ro.bag");
  std::ofstream(file) << "keep me";
  // Open for reading only: nothing can be written through it.
  int fd = ::open(file.c_str(), O_RDONLY);
  json r = c.requestWithFd(req("record", {{"action", "start"}, {"file", file}}), fd);
  ::close(fd);
  EXPECT_EQ(errorCode(r), "bad_request") << r.dump();
  EXPECT_NE(r.dump().find("not open for writing"), std::string::npos) << r.dump();
  // A folder, and a pipe: not regular files.
  fd = ::open(dir_.path().c_str(), O_RDONLY | O_DIRECTORY);
  r = c.requestWithFd(req("record", {{"action", "start"}, {"file", dir_.path()}}), fd);
  ::close(fd);
  EXPECT_EQ(errorCode(r), "bad_request") << r.dump();
  EXPECT_NE(r.dump().find("not a regular file"), std::string::npos) << r.dump();
  int p[2];
  ASSERT_EQ(::pipe(p), 0);
  r = c.requestWithFd(req("record", {{"action", "start"}, {"file", "pipe"}}), p[1]);
  ::close(p[0]);
  ::close(p[1]);
  EXPECT_EQ(errorCode(r), "bad_request") << r.dump();
  // A path without a descriptor: the daemon opens no client's path, whoever asks.
  r = c.request(req("record", {{"action", "start"}, {"file", dir_.file("path.bag")}}));
  EXPECT_EQ(errorCode(r), "bad_request") << r.dump();
  EXPECT_FALSE(fs::exists(dir_.file("path.bag")));
  std::ifstream in(file);
  std::string kept;
  std::getline(in, kept);
  EXPECT_EQ(kept, "keep me");
  expectAlive();
}

// As another user (DaemonPeerTest: skipped, with the reason, where / or /tmp is not searchable
// by other users, as in some chroots: nobody could not even start a shell there).
TEST_F(DaemonPeerTest, SaccadectlRefusesAFileTheUserMayNotWriteAndTheDaemonWritesNothing) {
  start();
  const std::string locked = dir_.file("locked");
  fs::create_directory(locked);
  ::chmod(locked.c_str(), 0755);  // root's: nobody may not create in it
  const std::string target = locked + "/x.bag";
  const std::string sock = daemon_->socket();
  // As test_hostile's permission test runs saccadectl as nobody: std::system, the output into a
  // file nobody may write (no popen in the set-uid child).
  const std::string out = "/tmp/saccade-rec-perm-" + std::to_string(::getpid()) + ".out";
  ::unlink(out.c_str());
  const int fd = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  ASSERT_GE(fd, 0);
  ::fchmod(fd, 0666);
  ::close(fd);
  const std::string cmd = binDir() + "/saccadectl --socket " + sock + " record start " + target + " >" + out + " 2>&1";
  const int code = asNobody({}, [&]() -> int {
    const int r = std::system(cmd.c_str());
    return WIFEXITED(r) ? WEXITSTATUS(r) : 99;
  });
  std::ifstream f(out);
  const std::string text((std::istreambuf_iterator<char>(f)), {});
  ::unlink(out.c_str());
  EXPECT_EQ(code, 73) << text;  // EX_CANTCREAT, before the daemon is asked
  EXPECT_NE(text.find("Permission denied"), std::string::npos) << text;
  EXPECT_FALSE(fs::exists(target));
  Client c = connect();
  EXPECT_EQ(c.request(req("status"))["result"]["record"]["active"], false);
}

TEST_F(DaemonTest, RecordDirKeepsOneBagPerSearchAndRemovesTheOldestPastTheCap) {
  const std::string rec = dir_.file("recordings/bags");  // made by the daemon, parents included
  start("record:\n  dir: " + rec + "\n  max_bytes: 8388608\n");
  for (int i = 0; i < 2; ++i) {
    auto [code, out] = ctl(daemon_->socket(), "search " + kBox + " --count 4 --wait");
    ASSERT_EQ(code, 0) << out;
  }
  // The second search's bag is closed when it ends (the controller notices within its tick).
  std::vector<fs::path> bags;
  const auto deadline = Clock::now() + scaled(Ms(10000));
  for (;;) {
    bags.clear();
    for (const auto& e : fs::directory_iterator(rec))
      if (e.path().extension() == ".bag") bags.push_back(e.path());
    Client c = connect();
    const json st = c.request(req("status"))["result"];
    if (!st["record"]["active"].get<bool>() || Clock::now() > deadline) break;
    std::this_thread::sleep_for(Ms(50));
  }
  // Each search's bag fills most of the 8 MiB cap alone (and never passes it), so only the newest
  // stays.
  ASSERT_EQ(bags.size(), 1u) << daemon_->log();
  EXPECT_LE(fs::file_size(bags[0]), 8u << 20);
  EXPECT_NE(bags[0].filename().string().find("-2.bag"), std::string::npos) << bags[0];
  EXPECT_TRUE(isBag(bags[0].string()));
  EXPECT_TRUE(logShows("record.dir: removed")) << daemon_->log();
  Client c = connect();
  EXPECT_TRUE(c.request(req("status"))["result"]["record"]["dir_error"].is_null());
}

TEST_F(DaemonTest, ARecordDirThatCannotBeMadeIsSaidAndTheSearchGoesOn) {
  const std::string file = dir_.file("a-file");
  std::ofstream(file) << "not a folder\n";
  start("record:\n  dir: " + file + "/bags\n");
  auto [code, out] = ctl(daemon_->socket(), "search " + kBox + " --count 4 --wait");
  EXPECT_EQ(code, 0) << out;  // found, unrecorded
  Client c = connect();
  const json rec = c.request(req("status"))["result"]["record"];
  ASSERT_TRUE(rec["dir_error"].is_string()) << rec.dump();
  EXPECT_NE(rec["dir_error"].get<std::string>().find("record.dir " + file + "/bags: cannot create it: Not a directory"),
            std::string::npos)
      << rec.dump();
  EXPECT_TRUE(logShows("the search goes on unrecorded")) << daemon_->log();
}

}  // namespace
}  // namespace saccade::test
