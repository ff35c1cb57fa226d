// The snapshot writer's rules (daemon/output/output_dir.h) and printable() (core/common/printable.h):
// files only through the folder's descriptor, links replaced and never followed, the peer's
// rights checked as the kernel would for it, control characters shown as escapes.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "common/printable.h"
#include "output/output_dir.h"

namespace saccade::daemon {
namespace {

namespace fs = std::filesystem;

class OutputDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/saccade-outdir-XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    root_ = tmpl;
    ASSERT_TRUE(openOwnDir(root_ + "/out", dir_).ok());
  }
  void TearDown() override { fs::remove_all(root_); }
  OutputDir out(Peer p = Peer::self()) const { return OutputDir{dir_.get(), root_ + "/out", std::move(p)}; }
  static std::string read(const std::string& path) {
    std::ifstream f(path);
    return std::string(std::istreambuf_iterator<char>(f), {});
  }
  std::string root_;
  UniqueFd dir_;
};

const std::vector<unsigned char> kBytes{'p', 'n', 'g', '\n'};

TEST_F(OutputDirTest, WritesAndReplacesAFileWithoutTemporariesLeft) {
  ASSERT_EQ(writeFileAt(out(), "a.png", kBytes), "");
  ASSERT_EQ(writeFileAt(out(), "a.png", {'x'}), "");
  EXPECT_EQ(read(root_ + "/out/a.png"), "x");
  int n = 0;
  for (const auto& e : fs::directory_iterator(root_ + "/out")) n += e.path().filename() == "a.png" ? 0 : 1;
  EXPECT_EQ(n, 0) << "a temporary file was left";
}

TEST_F(OutputDirTest, ALinkUnderTheNameIsReplacedNotFollowed) {
  const std::string victim = root_ + "/victim";
  std::ofstream(victim) << "precious";
  fs::create_symlink(victim, root_ + "/out/a.png");
  ASSERT_EQ(writeFileAt(out(), "a.png", kBytes), "");
  EXPECT_EQ(read(victim), "precious");
  EXPECT_FALSE(fs::is_symlink(fs::symlink_status(root_ + "/out/a.png")));
  EXPECT_EQ(read(root_ + "/out/a.png"), "png\n");
}

TEST_F(OutputDirTest, NamesThatAreNoFileNameAndFoldersAreRefused) {
  EXPECT_NE(writeFileAt(out(), "../escape.png", kBytes), "");
  EXPECT_NE(writeFileAt(out(), "..", kBytes), "");
  EXPECT_NE(writeFileAt(out(), "", kBytes), "");
  fs::create_directories(root_ + "/out/sub");
  EXPECT_NE(writeFileAt(out(), "sub", kBytes).find("is a folder"), std::string::npos);
  EXPECT_FALSE(fs::exists(root_ + "/escape.png"));
}

TEST_F(OutputDirTest, AnInjectedFullDiskLeavesNothing) {
  const std::string err = writeFileAt(out(), "a.png", kBytes, /*inject_enospc=*/true);
  EXPECT_NE(err.find("No space left on device"), std::string::npos) << err;
  EXPECT_TRUE(fs::is_empty(root_ + "/out"));
}

TEST_F(OutputDirTest, ThePeersRightsDecideNotTheDaemons) {
  // A folder of the daemon's own, mode 0755: another uid (not in its group) may not write.
  ASSERT_EQ(::chmod((root_ + "/out").c_str(), 0755), 0);
  Peer stranger{::geteuid() + 1000, ::getegid() + 1000, {}};
  const Status refused = peerMayWrite(dir_.get(), stranger, "out");
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.error().code, ErrorCode::PermissionDenied);
  EXPECT_NE(refused.error().message.find("you may not write into out"), std::string::npos);
  ASSERT_EQ(::chmod((root_ + "/out").c_str(), 0775), 0);
  Peer member{::geteuid() + 1000, ::getegid() + 1000, {::getegid()}};
  EXPECT_TRUE(peerMayWrite(dir_.get(), member, "out").ok());
  Peer root{0, 0, {}};
  EXPECT_TRUE(peerMayWrite(dir_.get(), root, "out").ok());
  // Sticky (/tmp): another user's file is not replaced for this peer.
  ASSERT_EQ(::chmod((root_ + "/out").c_str(), 01777), 0);
  ASSERT_EQ(writeFileAt(out(), "theirs.png", kBytes), "");
  EXPECT_NE(writeFileAt(out(stranger), "theirs.png", {'x'}).find("belongs to another user"), std::string::npos);
  EXPECT_EQ(read(root_ + "/out/theirs.png"), "png\n");
}

TEST(Printable, ControlCharactersAndBrokenUtf8BecomeEscapes) {
  EXPECT_EQ(printable("plain text / ok"), "plain text / ok");
  EXPECT_EQ(printable("a\nb\tc\rd"), "a\\nb\\tc\\rd");
  EXPECT_EQ(printable("\x1b[2J\x07\x7f"), "\\x1b[2J\\x07\\x7f");
  EXPECT_EQ(printable(std::string("nul\0x", 5)), "nul\\x00x");
  EXPECT_EQ(printable("Gr\xc3\xbc\xc3\x9f"), "Gr\xc3\xbc\xc3\x9f");  // UTF-8 is kept
  EXPECT_EQ(printable("\xc2\x9b"
                      "31m"),
            "\\u009b31m");                                  // C1 CSI
  EXPECT_EQ(printable("\xff\xc3"), "\\xff\\xc3");           // not UTF-8
  EXPECT_EQ(printable("\xe0\x80\xaf"), "\\xe0\\x80\\xaf");  // overlong
  EXPECT_EQ(printable("\xed\xa0\x80"), "\\xed\\xa0\\x80");  // a surrogate
}

TEST(Printable, BidirectionalAndFormatCharactersBecomeEscapes) {
  // "rtl" U+202E "gnp.exe" reads "rtlexe.png" on a terminal (issue 27).
  EXPECT_EQ(printable("rtl\u202egnp.exe"), "rtl\\u202egnp.exe");
  EXPECT_EQ(printable("\u2066a\u2069\u200b\u200f\u061c\ufeff\u00ad"),
            "\\u2066a\\u2069\\u200b\\u200f\\u061c\\ufeff\\u00ad");
  EXPECT_EQ(printable("line\u2028sep"), "line\\u2028sep");
  EXPECT_EQ(printable("tag\U000E0041"), "tag\\U000e0041");  // a tag character
  // Letters of right-to-left scripts and other non-ASCII text are kept.
  EXPECT_EQ(printable("\u05e9\u05dc\u05d5\u05dd \u00e9\u4e2d"), "\u05e9\u05dc\u05d5\u05dd \u00e9\u4e2d");
}

}  // namespace
}  // namespace saccade::daemon
