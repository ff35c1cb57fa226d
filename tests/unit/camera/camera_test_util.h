// Shared fixtures of the camera tests: a fake kernel with one by-id camera, a counting USB
// resetter over the fake kernel, image comparison. Thread-bound.
#pragma once

#include <gtest/gtest.h>

#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "camera/fake_kernel.h"
#include "camera/v4l2_camera.h"
#include "usb/usb_reset.h"

namespace saccade::camera::test {

inline constexpr const char* kById = "/dev/v4l/by-id/usb-Fake_Cam_1234-video-index0";
inline constexpr const char* kNode = "/dev/video0";

inline cv::Mat stuff() {
  cv::Mat m = cv::imread(std::string(SACCADE_DATA_DIR) + "/stuff.jpg", cv::IMREAD_COLOR);
  EXPECT_FALSE(m.empty()) << "tests/data/stuff.jpg missing";
  return m;
}

inline cv::Mat resized(const cv::Mat& m, int w, int h) {
  cv::Mat out;
  cv::resize(m, out, cv::Size(w, h), 0, 0, cv::INTER_AREA);
  return out;
}

inline double meanAbsDiff(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat d;
  cv::absdiff(a, b, d);
  const cv::Scalar s = cv::mean(d);
  return (s[0] + s[1] + s[2]) / 3;
}

inline fake::FakeDeviceSpec spec(const char* node = kNode) {
  fake::FakeDeviceSpec s;
  s.node = node;
  s.scene = stuff();
  return s;
}

inline CameraConfig config(PixelFormat f = PixelFormat::Mjpeg) {
  CameraConfig c;
  c.name = "left";
  c.device = kById;
  c.format = f;
  return c;
}

// The USB reset the camera asks for, done on the fake kernel (re-enumeration), counted.
class FakeUsb final : public usb::UsbDeviceResetter {
 public:
  explicit FakeUsb(fake::FakeKernel& k) : k_(k) {}
  int locate(const std::string& node) override {
    node_ = node;
    ++locates;
    return 0;
  }
  int reset() override {
    ++resets;
    const int rc = k_.usbReset(node_);
    if (rc < 0) error_ = "fake: no device at " + node_;
    return rc;
  }
  const std::string& lastError() const override { return error_; }
  int locates = 0, resets = 0;

 private:
  fake::FakeKernel& k_;
  std::string node_, error_;
};

// Nothing held in the fake kernel: no fd, no mapping, no driver buffer.
inline void expectNoLeaks(const fake::FakeKernel& k, const char* node = kNode) {
  EXPECT_EQ(k.openFds(), 0u);
  EXPECT_EQ(k.mappings(), 0u);
  EXPECT_EQ(k.allocatedBuffers(node), 0u);
}

}  // namespace saccade::camera::test
