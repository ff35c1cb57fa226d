// MjpegDecoder on a real JPEG (tests/data/stuff.jpg re-encoded) and on bad bytes.
#include <gtest/gtest.h>

#include <random>

#include "camera/mjpeg_decoder.h"
#include "camera_test_util.h"

namespace saccade::camera {
namespace {

std::vector<std::uint8_t> encode(const cv::Mat& bgr, int quality = 95) {
  std::vector<std::uint8_t> jpeg;
  EXPECT_TRUE(cv::imencode(".jpg", bgr, jpeg, {cv::IMWRITE_JPEG_QUALITY, quality}));
  return jpeg;
}

TEST(Mjpeg, DecodesARealPicture) {
  const cv::Mat src = test::stuff();
  const auto jpeg = encode(src);
  const cv::Mat reference = cv::imdecode(jpeg, cv::IMREAD_COLOR);
  cv::Mat out(src.rows, src.cols, CV_8UC3);
  const auto* before = out.data;
  MjpegDecoder dec;
  std::string err;
  ASSERT_EQ(dec.decode(jpeg.data(), jpeg.size(), out, true, err), 0) << err;
  EXPECT_EQ(out.data, before) << "decoded into a new buffer";
  EXPECT_LT(test::meanAbsDiff(out, reference), 1.0);  // same JPEG, same libjpeg-turbo
  EXPECT_LT(test::meanAbsDiff(out, src), 4.0);
}

TEST(Mjpeg, DecodesIntoAPaddedRoi) {
  const cv::Mat src = test::resized(test::stuff(), 320, 240);
  const auto jpeg = encode(src);
  cv::Mat big(300, 400, CV_8UC3, cv::Scalar::all(7));
  cv::Mat roi = big(cv::Rect(10, 20, 320, 240));  // step != 3 * width
  MjpegDecoder dec;
  std::string err;
  ASSERT_EQ(dec.decode(jpeg.data(), jpeg.size(), roi, true, err), 0) << err;
  EXPECT_LT(test::meanAbsDiff(roi, src), 4.0);
  EXPECT_EQ(big.at<cv::Vec3b>(0, 0), cv::Vec3b(7, 7, 7));  // nothing written outside
}

TEST(Mjpeg, TruncatedFrameIsAnErrorWhenStrict) {
  const auto jpeg = encode(test::resized(test::stuff(), 640, 480));
  cv::Mat out(480, 640, CV_8UC3);
  MjpegDecoder dec;
  std::string err;
  EXPECT_EQ(dec.decode(jpeg.data(), jpeg.size() / 2, out, true, err), -EBADMSG);
  EXPECT_FALSE(err.empty());
  err.clear();
  EXPECT_EQ(dec.decode(jpeg.data(), jpeg.size() / 2, out, false, err), 0) << err;  // lenient: half grey
}

TEST(Mjpeg, WrongSizeIsRefusedNotReallocated) {
  const auto jpeg = encode(test::resized(test::stuff(), 320, 240));
  cv::Mat out(480, 640, CV_8UC3);
  MjpegDecoder dec;
  std::string err;
  EXPECT_EQ(dec.decode(jpeg.data(), jpeg.size(), out, true, err), -EBADMSG);
  EXPECT_NE(err.find("320x240, expected 640x480"), std::string::npos) << err;
  EXPECT_EQ(out.size(), cv::Size(640, 480));
}

TEST(Mjpeg, GarbageAndEmptyBuffers) {
  cv::Mat out(480, 640, CV_8UC3);
  MjpegDecoder dec;
  std::string err;
  const std::uint8_t zeros[64] = {};
  EXPECT_EQ(dec.decode(zeros, sizeof zeros, out, true, err), -EBADMSG);
  EXPECT_EQ(dec.decode(zeros, 0, out, true, err), -EBADMSG);
  const std::uint8_t soi_only[] = {0xFF, 0xD8, 0xFF, 0xD9};
  EXPECT_EQ(dec.decode(soi_only, sizeof soi_only, out, true, err), -EBADMSG);
  cv::Mat unallocated;
  const auto jpeg = encode(test::resized(test::stuff(), 640, 480));
  EXPECT_EQ(dec.decode(jpeg.data(), jpeg.size(), unallocated, true, err), -EINVAL);
}

TEST(Mjpeg, EveryTruncationAndCorruptionFailsCleanly) {
  const auto jpeg = encode(test::resized(test::stuff(), 160, 120));
  cv::Mat out(120, 160, CV_8UC3);
  MjpegDecoder dec;
  std::string err;
  int ok = 0;
  for (std::size_t n = 0; n < jpeg.size(); n += 13) ok += dec.decode(jpeg.data(), n, out, true, err) == 0;
  EXPECT_EQ(ok, 0) << "a truncated JPEG decoded in strict mode";
  std::mt19937 rng(7);
  for (int i = 0; i < 200; ++i) {
    auto bad = jpeg;
    for (int k = 0; k < 8; ++k) bad[2 + rng() % (bad.size() - 2)] = static_cast<std::uint8_t>(rng());
    (void)dec.decode(bad.data(), bad.size(), out, true, err);  // any result, never a crash
  }
  EXPECT_EQ(dec.decode(jpeg.data(), jpeg.size(), out, true, err), 0) << "decoder unusable after bad input: " << err;
}

}  // namespace
}  // namespace saccade::camera
