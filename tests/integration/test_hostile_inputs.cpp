// Hostile clients and careless operators, round two (issue 27): files a configuration names that
// are no regular files, settings with a NUL or of absurd size, a second YAML document, messages
// that must name what is wrong, a search's elapsed time after it ended, and saccadectl's
// --timeout against a daemon whose backlog is full.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <sys/stat.h>

#include "daemon_fixture.h"

namespace saccade::test {
namespace {

namespace fs = std::filesystem;

std::string defaultScene() { return std::string(SACCADE_SOURCE_DIR) + "/config/scenes/default.yaml"; }

// ------------------------------------------------------------------------------ configuration

TEST(HostileConfig, FilesTheConfigurationNamesMustBeRegularAndBounded) {
  // sim.scene: /dev/zero grew --check-config to 8.4 GB in 60 s; a FIFO hung it.
  TempDir dir;
  const std::string fifo = dir.file("scene.fifo");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::pair<std::string, std::string> cases[] = {
      {"/dev/zero", "sim.scene: a character device, not a regular file: /dev/zero"},
      {fifo, "sim.scene: a FIFO, not a regular file: " + fifo},
      {dir.path(), "sim.scene: a directory, not a regular file"},
  };
  for (const auto& [scene, expect] : cases) {
    const auto t0 = Clock::now();
    auto [code, out] = runWithConfig(dir, "sim:\n  scene: " + scene + "\n", {"--check-config"});
    EXPECT_EQ(code, 78) << scene << "\n" << out;
    EXPECT_NE(out.find(expect), std::string::npos) << out;
    EXPECT_LT(std::chrono::duration<double>(Clock::now() - t0).count(), 10.0 * timeScale()) << scene;
  }
  // A scene file over the bound (4 MiB) is refused before it is read.
  {
    std::ofstream big(dir.file("big.yaml"));
    big << "# " << std::string(5 << 20, 'x') << "\n";
  }
  auto [code, out] = runWithConfig(dir, "sim:\n  scene: " + dir.file("big.yaml") + "\n", {"--check-config"});
  EXPECT_EQ(code, 78) << out;
  EXPECT_NE(out.find("larger than 4194304 bytes"), std::string::npos) << out;
  // The configuration file itself: a FIFO, a device.
  for (const std::string& config : {fifo, std::string("/dev/zero")}) {
    auto [rc, text] = shell("timeout 20 " + binDir() + "/saccaded --check-config --config " + config);
    EXPECT_EQ(rc, 78) << config << "\n" << text;
    EXPECT_NE(text.find("not a regular file"), std::string::npos) << text;
  }
}

TEST(HostileConfig, ControlSettingsWithNulOrAbsurdSizesAndSecondDocumentsAreRefused) {
  TempDir dir;
  const std::string base = "sim:\n  scene: " + defaultScene() + "\n";
  const std::pair<std::string, std::string> cases[] = {
      // It bound a truncated path.
      {"control:\n  socket: \"" + dir.file("a.sock") + "\\0.evil\"\n", "control.socket: the path contains a NUL"},
      {"control:\n  group: \"saccade\\0root\"\n", "control.group: the group name contains a NUL"},
      {"control:\n  group: " + std::string(300, 'g') + "\n", "a group name of 300 bytes; at most 256"},
      // A second document was silently ignored.
      {"---\ncontrol:\n  max_clients: 4\n---\ncontrol:\n  max_clients: 8\n", "a second YAML document"},
  };
  for (const auto& [yaml, expect] : cases) {
    auto [code, out] = runWithConfig(dir, base + yaml, {"--check-config"});
    EXPECT_EQ(code, 78) << yaml << "\n" << out;
    EXPECT_NE(out.find(expect), std::string::npos) << out;
  }
  // A group that does not exist passed (a warning) and start-up ran without it: refused with its
  // line by --check-config and by start-up (point 8).
  const std::string missing = "control:\n  max_clients: 4\n  group: no-such-group-27\n";
  for (const char* flag : {"--check-config", ""}) {
    auto [code, out] = runWithConfig(dir, base + missing, {flag});
    EXPECT_EQ(code, 78) << flag << "\n" << out;
    EXPECT_NE(out.find("check.yaml:5:10: control.group: no group 'no-such-group-27' on this system"), std::string::npos)
        << flag << "\n"
        << out;
  }
  // A 50 MB name: the file is over the configuration's 4 MiB bound before the name is read.
  {
    const std::string huge = base + "control:\n  group: " + std::string(50u << 20, 'g') + "\n";
    auto [code, out] = runWithConfig(dir, huge, {"--check-config"});
    EXPECT_EQ(code, 78) << out.substr(0, 300);
    EXPECT_LT(out.size(), 4096u) << "the name was echoed";
  }
  // No group at all (""), and a group this system has, pass.
  for (const char* ok : {"control:\n  group: \"\"\n", "control:\n  group: root\n"}) {
    auto [code, out] = runWithConfig(dir, base + ok, {"--check-config"});
    EXPECT_EQ(code, 0) << ok << "\n" << out;
  }
  // A document end marker and an empty document after it are fine.
  auto [ok_code, ok_out] = runWithConfig(dir, base + "...\n", {"--check-config"});
  EXPECT_EQ(ok_code, 0) << ok_out;
}

// ------------------------------------------------------------------------------ messages

TEST_F(DaemonTest, HostileMessagesNameWhatIsWrong) {
  start();
  Client c = connect();
  // '"v" is missing' was the answer to each of these.
  for (const auto& [line, expect] : std::vector<std::pair<std::string, std::string>>{
           {R"({"v":1.0,"cmd":"status"})", "must be the integer 1, not the number 1.0"},
           {R"({"v":"1","cmd":"status"})", "must be the integer 1, not the string \"1\""},
           {R"({"v":[1],"cmd":"status"})", "not the array [1]"},
           {R"({"cmd":"status"})", "\"v\" (the protocol version, 1) is missing"},
           // Valid JSON, out of range: it was answered "not valid JSON".
           {R"({"v":1,"cmd":"status","id":1e999})", "out of range"},
       }) {
    ASSERT_TRUE(c.sendLine(line));
    auto l = c.readLine();
    ASSERT_TRUE(l.has_value()) << line;
    const json r = json::parse(*l);
    EXPECT_EQ(errorCode(r), "bad_request") << *l;
    EXPECT_NE(r["error"].value("message", "").find(expect), std::string::npos) << line << " -> " << *l;
  }
  ASSERT_TRUE(c.sendLine(R"({"v":1,"cmd":"status",)"));
  auto l = c.readLine();
  ASSERT_TRUE(l.has_value());
  EXPECT_EQ(errorCode(json::parse(*l)), "bad_json") << *l;
}

TEST_F(DaemonTest, HostileElapsedTimeStopsWhenTheSearchEnds) {
  // elapsed_s went on growing while done (4.9 -> 9.8 -> 14.7 s).
  start("search:\n  max_fixations: 2\n");
  Client c = connect();
  const json r = c.request(req("search", {{"sample", std::string(SACCADE_DATA_DIR) + "/box.png"}, {"count", 1}}),
                           scaled(Ms(30000)));
  ASSERT_TRUE(r.value("ok", false)) << r.dump();
  json st;
  const auto deadline = Clock::now() + scaled(Ms(60000));
  do {
    std::this_thread::sleep_for(Ms(100));
    st = c.request(req("status"));
  } while (st["result"]["state"] != "done" && Clock::now() < deadline);
  ASSERT_EQ(st["result"]["state"], "done") << st.dump();
  const double first = st["result"]["search"]["elapsed_s"].get<double>();
  std::this_thread::sleep_for(Ms(1500));
  const double later = c.request(req("status"))["result"]["search"]["elapsed_s"].get<double>();
  EXPECT_DOUBLE_EQ(first, later);
}

// ------------------------------------------------------------------------------ saccadectl

TEST(HostileSaccadectl, TimeoutCoversConnectToAFullBacklog) {
  // With the daemon's backlog full saccadectl --timeout 1 still hung after 20 s.
  TempDir dir;
  const std::string path = dir.file("full.sock");
  const int lfd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  std::strncpy(a.sun_path, path.c_str(), sizeof(a.sun_path) - 1);
  ASSERT_EQ(::bind(lfd, reinterpret_cast<sockaddr*>(&a), sizeof(a)), 0);
  ASSERT_EQ(::listen(lfd, 0), 0);  // never accepted
  std::vector<int> queued;
  for (int i = 0; i < 64; ++i) {
    const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0) {
      ::close(fd);
      break;
    }
    queued.push_back(fd);
  }
  ASSERT_FALSE(queued.empty());
  const auto t0 = Clock::now();
  auto [rc, out] = shell("timeout 20 " + binDir() + "/saccadectl --socket " + path + " --timeout 1 status");
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  EXPECT_EQ(rc, 69) << out;
  EXPECT_NE(out.find("did not take the connection within 1 s"), std::string::npos) << out;
  EXPECT_LT(s, 5.0 * timeScale());
  for (int fd : queued) ::close(fd);
  ::close(lfd);
}

}  // namespace
}  // namespace saccade::test
