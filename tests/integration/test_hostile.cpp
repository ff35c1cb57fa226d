// Hostile and careless clients against the real saccaded (issue 18): each test is one abuse that
// once crashed, hung, starved others or touched a file the client could not, and what the daemon
// must answer instead. The abuses: deep nesting, duplicate keys, NUL characters, extreme weights,
// pipelining, connection churn, slow writers, descriptors sent ahead, paths of other users, links
// planted under snapshot names, control characters in file names, a stopped daemon's socket and
// a full disk.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <signal.h>
#include <sys/mount.h>
#include <sys/prctl.h>
#include <sys/stat.h>

#include "daemon_fixture.h"

namespace saccade::test {
namespace {

namespace fs = std::filesystem;

std::string sampleImage() { return std::string(SACCADE_DATA_DIR) + "/box.png"; }

// saccadectl with arguments; returns (exit code, stdout and stderr).
std::pair<int, std::string> saccadectl(const std::string& socket, const std::string& args, const TempDir& dir) {
  const std::string out = dir.file("ctl.out");
  const std::string cmd = binDir() + "/saccadectl --socket " + socket + " " + args + " >" + out + " 2>&1";
  const int rc = std::system(cmd.c_str());
  std::ifstream f(out);
  std::stringstream ss;
  ss << f.rdbuf();
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, ss.str()};
}

class HostileTest : public DaemonPeerTest {};

// ------------------------------------------------------------------------------ parsing

TEST_F(DaemonTest, HostileDeepNestingIsRefusedWithoutRecursion) {
  // 70 000 levels inside the id overflowed the control thread's stack once the line limit was
  // raised (its allowed range permits 1 MiB).
  start("control:\n  max_line_bytes: 1048576\n");
  Client c = connect();
  const int depth = 70000;
  std::string line = R"({"v":1,"cmd":"status","id":)" + std::string(depth, '[') + std::string(depth, ']') + "}";
  ASSERT_TRUE(c.sendLine(line));
  auto reply = c.readLine(Ms(5000));
  ASSERT_TRUE(reply.has_value()) << daemon_->log();
  const json j = json::parse(*reply);
  EXPECT_EQ(errorCode(j), "bad_request") << *reply;
  EXPECT_NE(j["error"]["message"].get<std::string>().find("nested deeper"), std::string::npos) << *reply;
  // Objects too, and the connection goes on.
  std::string objs = R"({"v":1,"cmd":"status","x":)";
  for (int i = 0; i < 100; ++i) objs += R"({"a":)";
  objs += "1" + std::string(100, '}') + "}";
  EXPECT_EQ(errorCode(c.request(json::parse(objs))), "bad_request");
  EXPECT_TRUE(c.request(req("status")).value("ok", false));
}

TEST_F(DaemonTest, HostileDuplicateKeysAndNulCharactersAreRefused) {
  start();
  Client c = connect();
  // With the last key winning, this stopped the search of a reader who saw a status.
  ASSERT_TRUE(c.sendLine(R"({"v":1,"cmd":"status","cmd":"stop"})"));
  auto l = c.readLine();
  ASSERT_TRUE(l.has_value());
  json j = json::parse(*l);
  EXPECT_EQ(errorCode(j), "bad_request") << *l;
  EXPECT_NE(j["error"]["message"].get<std::string>().find("appears twice"), std::string::npos) << *l;
  // Nested objects are checked as well; the same key in two objects is fine.
  ASSERT_TRUE(c.sendLine(R"({"v":1,"cmd":"weights","set":[{"a":1,"a":2}]})"));
  l = c.readLine();
  ASSERT_TRUE(l.has_value());
  EXPECT_NE(l->find("appears twice"), std::string::npos) << *l;
  // A NUL cut a path short: "/etc/passwd\0.png" was read as /etc/passwd.
  ASSERT_TRUE(c.sendLine(R"({"v":1,"cmd":"search","sample":"/etc/passwd\u0000.png","count":1})"));
  l = c.readLine();
  ASSERT_TRUE(l.has_value());
  EXPECT_NE(l->find("NUL"), std::string::npos) << *l;
  EXPECT_EQ(errorCode(json::parse(*l)), "bad_request");
  const json st = c.request(req("status"));
  EXPECT_EQ(st["result"]["state"], "idle");
}

TEST_F(DaemonTest, HostileExtremeWeightsNeverGiveNullOrZeroWeights) {
  start();
  Client c = connect();
  json tiny = json::array();
  for (int i = 0; i < 45; ++i) tiny.push_back(i < 3 ? 1e-320 : 1.0);
  json r = c.request(req("weights", {{"set", tiny}}));
  ASSERT_TRUE(r.value("ok", false)) << r.dump();
  for (const auto& v : r["result"]["values"]) {
    ASSERT_TRUE(v.is_number()) << r.dump();
    EXPECT_GT(v.get<double>(), 0.0) << r.dump();
  }
  // The CM group was all but zero: reset to equal weights, as the docs promise.
  EXPECT_DOUBLE_EQ(r["result"]["values"][0].get<double>(), 1.0);
  json huge = json::array();
  for (int i = 0; i < 45; ++i) huge.push_back(1e308);
  r = c.request(req("weights", {{"set", huge}}));
  EXPECT_EQ(errorCode(r), "bad_request") << r.dump();
  EXPECT_NE(r["error"]["message"].get<std::string>().find("[0, 1e6]"), std::string::npos);
  // saccadectl shows them (it aborted on a null).
  auto [rc, out] = saccadectl(daemon_->socket(), "weights", dir_);
  EXPECT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("CM-I"), std::string::npos) << out;
}

// ------------------------------------------------------------------------------ fairness

TEST_F(DaemonTest, HostilePipeliningGetsEveryReplyInOrderAndStarvesNobody) {
  start();
  Client greedy = connect();
  Client other = connect();
  // Hundreds of requests in one write, none read yet: the controller's queue once filled, other
  // clients got busy, replies came out of order and some were dropped (outbox_full).
  const int n = 600;
  std::string burst;
  for (int i = 0; i < n; ++i) burst += req(i % 3 == 0 ? "version" : "status", {{"id", i}}).dump() + "\n";
  ASSERT_TRUE(greedy.sendRaw(burst));
  for (int k = 0; k < 5; ++k) {
    const json r = other.request(req("status", {{"id", "other"}}));
    ASSERT_TRUE(r.value("ok", false)) << r.dump();
    EXPECT_EQ(r["id"], "other");
  }
  for (int i = 0; i < n; ++i) {
    auto line = greedy.readLine(Ms(10000));
    ASSERT_TRUE(line.has_value()) << "reply " << i << " missing";
    const json r = json::parse(*line);
    ASSERT_EQ(r["id"], i) << *line;
    ASSERT_TRUE(r.value("ok", false)) << *line;
  }
  const json st = other.request(req("status"));
  EXPECT_EQ(st["result"]["counters"]["outbox_full"], 0) << st.dump();
  EXPECT_EQ(st["result"]["counters"]["controller_queue_full"], 0) << st.dump();
}

TEST_F(HostileTest, HostileConnectionHoardingByOneUidLocksNobodyOut) {
  start("control:\n  max_clients: 8\n  group: daemon\n");
  std::this_thread::sleep_for(scaled(Ms(200)));  // waitReady's probe connection must be gone
  const std::string sock = daemon_->socket();
  // uid nobody takes every slot and holds it; root still gets in, and nobody's idlest goes.
  int pipefd[2];
  ASSERT_EQ(::pipe(pipefd), 0);
  const pid_t child = ::fork();
  if (child == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);  // never outlives a test that failed or timed out
    ::close(pipefd[0]);
    passwd* pw = ::getpwnam("nobody");
    const gid_t g = control_gid_;  // to reach the socket, not to change anything
    if (!pw || ::setgroups(1, &g) != 0 || ::setgid(pw->pw_gid) != 0 || ::setuid(pw->pw_uid) != 0) ::_exit(1);
    std::vector<Client> held(8);
    int ok = 0;
    for (auto& c : held) ok += c.connect(sock) && c.request(req("version")).value("ok", false) ? 1 : 0;
    const char byte = static_cast<char>(ok);
    [[maybe_unused]] ssize_t w = ::write(pipefd[1], &byte, 1);
    ::pause();
    ::_exit(0);
  }
  ::close(pipefd[1]);
  char got = 0;
  ASSERT_EQ(::read(pipefd[0], &got, 1), 1);
  ::close(pipefd[0]);
  EXPECT_EQ(got, 8);
  Client root = connect();
  const json r = root.request(req("status"));
  EXPECT_TRUE(r.value("ok", false)) << r.dump() << daemon_->log();
  EXPECT_TRUE(logShows("evicted for another uid")) << daemon_->log();
  ::kill(child, SIGKILL);
  ::waitpid(child, nullptr, 0);
}

TEST_F(DaemonTest, HostileConnectionChurnIsRateLimitedPerUid) {
  start("control:\n  max_connects_per_uid_s: 20\n");
  // Bursting far past twice the rate: the excess is refused, and says why.
  int refused = 0;
  for (int i = 0; i < 120; ++i) {
    Client c;
    ASSERT_TRUE(c.connect(daemon_->socket()));
    c.sendLine(req("version").dump());
    auto l = c.readLine(Ms(2000));
    if (l && errorCode(json::parse(*l)) == "too_many_clients") {
      ++refused;
      EXPECT_NE(l->find("max_connects_per_uid_s"), std::string::npos) << *l;
    }
  }
  EXPECT_GT(refused, 50);
  // The bucket refills: a second later the uid is served again.
  std::this_thread::sleep_for(Ms(1200));
  expectAlive();
}

TEST_F(DaemonTest, HostileSaccadectlSaysTooManyClientsNotClosed) {
  start("control:\n  max_clients: 2\n");
  std::this_thread::sleep_for(scaled(Ms(200)));
  Client a = connect(), b = connect();
  ASSERT_TRUE(a.request(req("version")).value("ok", false));
  ASSERT_TRUE(b.request(req("version")).value("ok", false));
  auto [rc, out] = saccadectl(daemon_->socket(), "status", dir_);
  EXPECT_EQ(rc, 75) << out;  // EX_TEMPFAIL
  EXPECT_NE(out.find("too_many_clients"), std::string::npos) << out;
  EXPECT_EQ(out.find("closed the connection"), std::string::npos) << out;
}

TEST_F(DaemonTest, HostileSlowWriterStallsNobody) {
  start();
  Client slow = connect();
  Client other = connect();
  const std::string line = req("status", {{"id", "slow"}}).dump() + "\n";
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    ASSERT_TRUE(slow.sendRaw(line.substr(i, 1)));
    if (i % 8 == 0) {
      const json r = other.request(req("version"), Ms(1000));
      ASSERT_TRUE(r.value("ok", false)) << "after byte " << i;
    }
  }
  ASSERT_TRUE(slow.sendRaw(line.substr(line.size() - 1)));
  const json r = json::parse(slow.readLine().value_or("null"));
  EXPECT_EQ(r["id"], "slow");
}

TEST_F(DaemonTest, HostileDescriptorsSentAheadAreBoundedAndFdWithoutOneIsRefused) {
  start();
  Client c = connect();
  // "fd": true without a descriptor.
  json r = c.request(req("snapshot", {{"dir", "/tmp"}, {"fd", true}}));
  EXPECT_EQ(errorCode(r), "bad_request") << r.dump();
  // Descriptors on lines that do not use them pile up to a bound, then the client is dropped.
  const int fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  ASSERT_GE(fd, 0);
  bool dropped = false;
  for (int i = 0; i < 10 && !dropped; ++i) {
    if (!c.sendLineWithFd(req("version").dump(), fd)) break;
    auto l = c.readLine(Ms(2000));
    dropped = !l || errorCode(json::parse(*l)) == "bad_request";
  }
  ::close(fd);
  EXPECT_TRUE(dropped);
  EXPECT_TRUE(c.closedByPeer(Ms(2000)));
  expectAlive();
}

TEST_F(HostileTest, SaccadectlSaysWhatWentWrong) {
  start("control:\n  group: daemon\n");
  // A user outside the control group: the socket refuses it; saccadectl says so.
  const std::string sock = daemon_->socket();
  const std::string out = "/tmp/saccade-perm-" + std::to_string(::getpid()) + ".out";  // nobody may write it
  const int rc = asNobody({}, [&]() -> int {
    std::string cmd = binDir();
    cmd += "/saccadectl --socket ";
    cmd += sock;
    cmd += " status >";
    cmd += out;
    cmd += " 2>&1";
    const int r = std::system(cmd.c_str());
    return WIFEXITED(r) ? WEXITSTATUS(r) : 99;
  });
  std::ifstream f(out);
  const std::string text((std::istreambuf_iterator<char>(f)), {});
  EXPECT_EQ(rc, 69) << text;
  EXPECT_NE(text.find("permission denied"), std::string::npos) << text;
  EXPECT_EQ(text.find("is saccaded running"), std::string::npos) << text;
  ::unlink(out.c_str());
  // A misspelt command gets a suggestion; options may follow the subcommand.
  auto [rc2, text2] = saccadectl(sock, "statsu", dir_);
  EXPECT_EQ(rc2, 64) << text2;
  EXPECT_NE(text2.find("did you mean 'status'"), std::string::npos) << text2;
  auto [rc3, text3] = saccadectl(sock, "status --json", dir_);
  EXPECT_EQ(rc3, 0) << text3;
  EXPECT_EQ(json::parse(text3, nullptr, false).value("ok", false), true) << text3;
}

// ------------------------------------------------------------------------------ rights

TEST_F(HostileTest, HostileOtherUsersPathsAreRefusedAndTheirDescriptorsUsed) {
  start("control:\n  group: daemon\n");
  const std::string sock = daemon_->socket();
  // A root-only file and folder: once read as a sample and written into for a group member.
  const std::string secret = dir_.file("secret.png");
  fs::copy_file(sampleImage(), secret);
  ASSERT_EQ(::chmod(secret.c_str(), 0600), 0);
  const std::string rootdir = dir_.file("rootonly");
  fs::create_directories(rootdir);
  ASSERT_EQ(::chmod(rootdir.c_str(), 0755), 0);
  const std::string missing = dir_.file("no-such.png");
  const int rc = asNobody({control_gid_}, [&]() -> int {
    Client c;
    if (!c.connect(sock)) return 10;
    // Paths: refused alike, whether the file exists or not (nothing told about root's files).
    const json a = c.request(req("search", {{"sample", secret}, {"count", 1}}));
    const json b = c.request(req("search", {{"sample", missing}, {"count", 1}}));
    if (errorCode(a) != "permission_denied" || errorCode(b) != "permission_denied") return 11;
    if (a["error"]["message"] != b["error"]["message"]) return 12;
    if (errorCode(c.request(req("snapshot", {{"dir", rootdir}}))) != "permission_denied") return 13;
    // A folder the client may open but not write: refused through its descriptor too.
    const int dfd = ::open(rootdir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dfd < 0) return 14;
    const json s = c.requestWithFd(req("snapshot", {{"dir", rootdir}}), dfd);
    if (errorCode(s) != "permission_denied" ||
        s["error"]["message"].get<std::string>().find("may not write") == std::string::npos)
      return 15;
    // Its own file, passed: the search starts.
    const std::string mine = "/tmp/saccade-hostile-" + std::to_string(::getpid()) + ".png";
    fs::copy_file(sampleImage(), mine, fs::copy_options::overwrite_existing);
    const int sfd = ::open(mine.c_str(), O_RDONLY | O_CLOEXEC);
    ::unlink(mine.c_str());  // the descriptor is all the daemon needs
    if (sfd < 0) return 16;
    const json ok = c.requestWithFd(req("search", {{"sample", mine}, {"count", 1}}), sfd);
    if (!ok.value("ok", false)) return 17;
    c.request(req("stop"));
    return 0;
  });
  EXPECT_EQ(rc, 0) << daemon_->log();
  EXPECT_TRUE(fs::is_empty(rootdir));
}

TEST_F(DaemonTest, HostileLinksPlantedUnderSnapshotNamesAreReplacedNotFollowed) {
  start();
  Client c = connect();
  // Before any search there is nothing to write: a state, not a failed write.
  EXPECT_EQ(errorCode(c.request(req("snapshot", {{"dir", dir_.file("early")}}))), "invalid_state");
  ASSERT_TRUE(c.request(req("search", {{"sample", sampleImage()}, {"count", 1}})).value("ok", false));
  // Until the first maps exist.
  const auto until = Clock::now() + scaled(Ms(10000));
  while (!c.request(req("snapshot", {{"dir", dir_.file("scratch")}})).value("ok", false) && Clock::now() < until)
    std::this_thread::sleep_for(Ms(100));
  // Running as root, the daemon once overwrote the target of each link.
  const std::string victim = dir_.file("victim.txt");
  dir_.write("victim.txt", "precious\n");
  const std::string snap = dir_.file("snap");
  fs::create_directories(snap);
  for (const char* name : {"saliency.png", "object_map.png", "wide_left.png"})
    fs::create_symlink(victim, snap + "/" + name);
  const json r = c.request(req("snapshot", {{"dir", snap}}));
  ASSERT_TRUE(r.value("ok", false)) << r.dump();
  std::ifstream f(victim);
  std::string text;
  std::getline(f, text);
  EXPECT_EQ(text, "precious");
  for (const auto& e : fs::directory_iterator(snap)) {
    EXPECT_FALSE(fs::is_symlink(e.symlink_status())) << e.path();
    EXPECT_EQ(e.path().filename().string().rfind(".saccade-", 0), std::string::npos) << "temporary left: " << e.path();
  }
  // The same through saccadectl, which passes the folder's descriptor.
  auto [rc, out] = saccadectl(daemon_->socket(), "snapshot " + dir_.file("snap2"), dir_);
  EXPECT_EQ(rc, 0) << out;
  EXPECT_TRUE(fs::exists(dir_.file("snap2") + "/saliency.png")) << out;
  c.request(req("stop"));
}

TEST_F(DaemonTest, HostileControlCharactersInFileNamesNeverReachTheLogOrTheTerminal) {
  start();
  // A newline forged a journal line; an escape sequence reached watchers' terminals.
  const std::string name = dir_.file("evil\nfault: FORGED\x1b[2J.png");
  fs::copy_file(sampleImage(), name);
  const std::string out = dir_.file("watch.out");
  const std::string cmd =
      binDir() + "/saccadectl --socket " + daemon_->socket() + " watch --count 3 >" + out + " 2>&1 &";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  std::this_thread::sleep_for(scaled(Ms(500)));
  auto [rc, text] = saccadectl(daemon_->socket(), "search -n 1 '" + name + "'", dir_);
  EXPECT_EQ(rc, 0) << text;
  // saccadectl shows the name it was given, escaped.
  EXPECT_NE(text.find("evil\\nfault: FORGED\\x1b[2J.png"), std::string::npos) << text;
  EXPECT_EQ(text.find('\x1b'), std::string::npos) << text;
  ASSERT_TRUE(logShows("evil\\nfault: FORGED\\x1b[2J.png")) << daemon_->log();
  EXPECT_EQ(daemon_->log().find("\nfault: FORGED"), std::string::npos);
  EXPECT_EQ(daemon_->log().find('\x1b'), std::string::npos);
  const auto deadline = Clock::now() + scaled(Ms(5000));
  std::string shown;
  while (Clock::now() < deadline) {
    std::ifstream f(out);
    std::stringstream ss;
    ss << f.rdbuf();
    shown = ss.str();
    if (std::count(shown.begin(), shown.end(), '\n') >= 3) break;
    std::this_thread::sleep_for(Ms(50));
  }
  EXPECT_FALSE(shown.empty());
  EXPECT_EQ(shown.find('\x1b'), std::string::npos) << shown;
  EXPECT_EQ(shown.find("\nfault: FORGED"), std::string::npos) << shown;
  saccadectl(daemon_->socket(), "stop", dir_);
}

// ------------------------------------------------------------------------------ configuration

// Built with += : GCC 12 -O3 gives a false -Wrestrict on a chain of + here.
std::string deepYaml() {
  std::string y = "x: ";
  y.append(100000, '[');
  y.append(100000, ']');
  y += "\n";
  return y;
}

TEST(HostileConfig, CheckConfigRunsEveryCheckStartUpRuns) {
  // Each passed --check-config and was then refused by start-up (or should have been).
  TempDir dir;
  const std::string scene = std::string(SACCADE_SOURCE_DIR) + "/config/scenes/default.yaml";
  dir.write("secret", "root:$6$SECRETHASH:20228:0:99999:7:::\n");
  const std::pair<std::string, std::string> cases[] = {
      {"", "the file is empty"},
      {"sim:\n  scene: " + scene + "\ncontrol:\n  socket: /tmp/" + std::string(120, 'x') + ".sock\n",
       "control.socket: the path has"},
      {"sim:\n  scene: " + scene + "\nattention:\n  bands: [[150, 255], [100, 200]]\n", "attention.bands[1]"},
      {"sim:\n  scene: " + dir.file("secret") + "\n", "is this a scene file?"},
      // yaml-cpp bounds its own recursion (DeepRecursion, a ParserException).
      {deepYaml(), "YAML syntax"},
  };
  for (const auto& [yaml, expect] : cases) {
    auto [code, out] = runWithConfig(dir, yaml, {"--check-config"});
    EXPECT_EQ(code, 78) << yaml << "\n" << out;
    EXPECT_NE(out.find(expect), std::string::npos) << out;
    EXPECT_EQ(out.find("SECRETHASH"), std::string::npos) << "a line of a file that is no scene was copied out: " << out;
    // And start-up refuses it the same way (78 for the configuration, 69 where the engine fails).
    auto [run_code, run_out] = runWithConfig(dir, yaml);
    EXPECT_NE(run_code, 0) << run_out;
    EXPECT_EQ(run_out.find("SECRETHASH"), std::string::npos) << run_out;
  }
}

// ------------------------------------------------------------------------------ process

TEST_F(DaemonTest, HostileSecondDaemonOnAStoppedOwnersSocketExitsAtOnce) {
  start("control:\n  max_clients: 4\n");
  // The owner stopped, its backlog full: a blocking probe once waited about ten minutes.
  daemon_->signal(SIGSTOP);
  std::vector<int> fill;
  for (int i = 0; i < 400; ++i) {
    const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::strncpy(a.sun_path, daemon_->socket().c_str(), sizeof(a.sun_path) - 1);
    if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0) {
      ::close(fd);
      break;
    }
    fill.push_back(fd);
  }
  const auto t0 = Clock::now();
  TempDir other;
  DaemonOptions o;
  o.config_yaml = baseConfig(other);
  o.socket_path = daemon_->socket();
  Daemon second(other, o);
  const int code = second.waitExit(Ms(10000));
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  daemon_->signal(SIGCONT);
  for (int fd : fill) ::close(fd);
  EXPECT_EQ(code, 73) << second.log();  // EX_CANTCREAT
  EXPECT_LT(s, 5.0 * timeScale());      // the engine starts first (a scene load): seconds under ASan
  EXPECT_NE(second.log().find("in use by another running daemon"), std::string::npos) << second.log();
  // The owner goes on once continued (after its uid's connection rate has refilled: the backlog
  // above spent it).
  std::this_thread::sleep_for(Ms(2500));
  expectAlive();
}

TEST(HostileDisk, ExitWhenDoneOnAFullDiskFailsAndCountsTheFault) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root to mount a small tmpfs";
  TempDir dir;
  const std::string tiny = dir.file("tiny");
  fs::create_directories(tiny);
  if (::mount("tmpfs", tiny.c_str(), "tmpfs", 0, "size=16k") != 0)
    GTEST_SKIP() << "cannot mount a tmpfs here: " << std::strerror(errno);
  auto [code, err] = runWithConfig(dir, baseConfig(dir), {"--search", "scene", "--exit-when-done", "--output", tiny});
  ::umount2(tiny.c_str(), MNT_DETACH);
  EXPECT_EQ(code, 73) << err;  // EX_CANTCREAT: the pictures asked for were not written
  EXPECT_NE(err.find("pictures not written"), std::string::npos) << err;
}

}  // namespace
}  // namespace saccade::test
