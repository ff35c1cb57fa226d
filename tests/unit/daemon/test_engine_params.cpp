// prepareSample(): one read of the sample, downscaled to verify.max_sample_side, features for the
// verifier and the locator from the same image.
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "engine_params.h"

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
    path_ = ::testing::TempDir() + "/saccade_large_box.png";
    ASSERT_TRUE(cv::imwrite(path_, large));
    scene_ = cv::imread(data("box_in_scene.png"), cv::IMREAD_COLOR);
    ASSERT_FALSE(scene_.empty());
  }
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
  c.search.sample_evidence = false;
  const PreparedSample p = prepareSample(c, path_);
  ASSERT_TRUE(p.error.empty()) << p.error;
  EXPECT_EQ(p.width, 1944);
  EXPECT_EQ(p.height, 1338);
  EXPECT_EQ(p.locator, nullptr);  // search.sample_evidence: false
}

TEST_F(PrepareSample, UnreadableOrMissingSampleNamesTheFile) {
  Config c;
  const std::string junk = ::testing::TempDir() + "/saccade_junk.png";
  FILE* f = std::fopen(junk.c_str(), "w");
  ASSERT_NE(f, nullptr);
  std::fputs("not a png", f);
  std::fclose(f);
  for (const std::string& path : {junk, std::string("/nonexistent/sample.png")}) {
    const PreparedSample p = prepareSample(c, path);
    EXPECT_EQ(p.error, "sample " + path + ": cannot read it as an image");
    EXPECT_FALSE(p.verifier);
  }
}

}  // namespace
}  // namespace saccade::daemon
