// prepareSample(): one read of the sample, downscaled to verify.max_sample_side, features for the
// verifier and the locator from the same image.
#include <cstdio>
#include <string>

#include <sys/stat.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "engine/engine_params.h"

namespace saccade::daemon {
namespace {

std::string data(const std::string& name) { return std::string(SACCADE_DATA_DIR) + "/" + name; }

class PrepareSample : public ::testing::Test {
 protected:
  void SetUp() override {
    cv::Mat box = cv::imread(data("box.png"), cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(box.empty());
    cv::Mat large;
    cv::resize(box, large, cv::Size(), 6, 6, cv::INTER_CUBIC);  // 1944 x 1338
    // One file per process: ctest runs each test as its own process, two at a time, and a shared
    // name let one test read the other's half-written PNG (CI, stop 20: "IDAT: CRC error").
    path_ = ::testing::TempDir() + "/saccade_large_box_" + std::to_string(::getpid()) + ".png";
    ASSERT_TRUE(cv::imwrite(path_, large));
    scene_ = cv::imread(data("box_in_scene.png"), cv::IMREAD_COLOR);
    ASSERT_FALSE(scene_.empty());
  }
  void TearDown() override { ::unlink(path_.c_str()); }
  std::string path_;
  cv::Mat scene_;
};

TEST_F(PrepareSample, LargeSampleIsDownscaledAndStillVerifiesTheTarget) {
  Config c;
  const PreparedSample p = prepareSample(c, path_);
  ASSERT_TRUE(p.error.empty()) << p.error;
  EXPECT_EQ(p.width, 1024);
  EXPECT_EQ(p.height, 705);  // 1338 * 1024 / 1944, rounded
  ASSERT_TRUE(p.verifier);
  EXPECT_NE(p.locator, nullptr);
  const verify::Verdict v = p.verifier->verify(scene_);
  EXPECT_TRUE(v.is_target) << v.inliers << " inliers";
}

TEST_F(PrepareSample, ZeroKeepsTheSampleAsItIs) {
  Config c;
  c.verify.max_sample_side = 0;
  c.search.params.sample_evidence = false;
  const PreparedSample p = prepareSample(c, path_);
  ASSERT_TRUE(p.error.empty()) << p.error;
  EXPECT_EQ(p.width, 1944);
  EXPECT_EQ(p.height, 1338);
  EXPECT_EQ(p.locator, nullptr);  // search.sample_evidence: false
}

TEST_F(PrepareSample, UnreadableOrMissingSampleNamesTheFile) {
  Config c;
  const std::string junk = ::testing::TempDir() + "/saccade_junk_" + std::to_string(::getpid()) + ".png";
  FILE* f = std::fopen(junk.c_str(), "w");
  ASSERT_NE(f, nullptr);
  std::fputs("not a png", f);
  std::fclose(f);
  // A file that is read says why it is no sample (issue 27: the allow-list of formats); a missing
  // one is not told from an unreadable one.
  PreparedSample p = prepareSample(c, junk);
  EXPECT_EQ(p.error,
            "sample " + junk +
                ": cannot read it as an image: not an image of an allowed format (PNG, JPEG, BMP, PBM/PGM/PPM)");
  EXPECT_FALSE(p.verifier);
  p = prepareSample(c, "/nonexistent/sample.png");
  EXPECT_EQ(p.error, "sample /nonexistent/sample.png: cannot read it as an image");
  EXPECT_FALSE(p.verifier);
  ::unlink(junk.c_str());
}

}  // namespace
}  // namespace saccade::daemon

namespace saccade::daemon {
namespace {

TEST(PrepareSampleFiles, SpecialFilesAreRefusedWithoutBlocking) {
  // A FIFO with no writer blocked the sample-prep thread in open() for ever (issue 18); a
  // directory and a symlink loop are no images either. Each is refused at once, naming the file.
  Config c;
  const std::string dir = ::testing::TempDir() + "/saccade_special_" + std::to_string(::getpid());
  ASSERT_EQ(::mkdir(dir.c_str(), 0700), 0);
  const std::string fifo = dir + "/fifo.png", loop = dir + "/loop.png";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  ASSERT_EQ(::symlink(loop.c_str(), loop.c_str()), 0);
  EXPECT_EQ(prepareSample(c, fifo).error, "sample " + fifo + ": not a regular file");
  EXPECT_EQ(prepareSample(c, dir).error, "sample " + dir + ": not a regular file");
  EXPECT_EQ(prepareSample(c, loop).error, "sample " + loop + ": cannot read it as an image");
  EXPECT_EQ(prepareSample(c, std::string(5000, 'a')).error.rfind("sample aaaa", 0), 0u);
  ::unlink(fifo.c_str());
  ::unlink(loop.c_str());
  ::rmdir(dir.c_str());
}

}  // namespace
}  // namespace saccade::daemon
