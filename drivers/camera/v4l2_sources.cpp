// The V4L2 cameras behind the device interfaces (v4l2_sources.h).
#include "camera/v4l2_sources.h"

#include <nlohmann/json.hpp>

#include "camera/stereo_grabber.h"
#include "camera/v4l2_camera.h"
#include "usb/usb_reset.h"

namespace saccade::camera {

using nlohmann::json;

namespace {

json cameraCounters(const CameraCounters& c) {
  return {{"frames", c.frames},
          {"dropped", c.dropped},
          {"error_buffers", c.error_buffers},
          {"decode_errors", c.decode_errors},
          {"timestamp_fallbacks", c.timestamp_fallbacks},
          {"disconnects", c.disconnects},
          {"frozen", c.frozen},
          {"reopens", c.reopens},
          {"failed_reopens", c.failed_reopens},
          {"usb_resets", c.usb_resets}};
}

class V4L2Wide final : public hal::WideSource {
 public:
  V4L2Wide(const CameraRigConfig& rig, Syscalls& sys, bool usb_reset) : rig_(rig), sys_(sys), usb_reset_(usb_reset) {}

  std::string open() override {
    left_ = std::make_unique<V4L2Camera>(rig_.left, sys_, usb_reset_ ? &usb_left_ : nullptr);
    if (auto e = openOne(*left_); !e.empty()) return e;
    const auto& nl = left_->negotiated();
    if (rig_.side_by_side) {
      if (nl.width % 2) return "camera left: the side-by-side device gives an odd width " + std::to_string(nl.width);
      size_ = {static_cast<int>(nl.width / 2), static_cast<int>(nl.height)};
      grabber_ = std::make_unique<StereoGrabber>(*left_);
      return "";
    }
    right_ = std::make_unique<V4L2Camera>(*rig_.right, sys_, usb_reset_ ? &usb_right_ : nullptr);
    if (auto e = openOne(*right_); !e.empty()) return e;
    const auto& nr = right_->negotiated();
    if (nl.width != nr.width || nl.height != nr.height)
      return "cameras left and right deliver different sizes (" + std::to_string(nl.width) + "x" +
             std::to_string(nl.height) + " and " + std::to_string(nr.width) + "x" + std::to_string(nr.height) +
             "): the stereo pair must match";
    size_ = {static_cast<int>(nl.width), static_cast<int>(nl.height)};
    grabber_ = std::make_unique<StereoGrabber>(*left_, *right_);
    return "";
  }
  cv::Size size() const override { return size_; }
  bool continuous() const override { return true; }
  GrabResult grab(cv::Mat& left, cv::Mat& right, std::int64_t& stamp_ns, double, hal::Ms timeout) override {
    frame_.left.image = left;  // the grabber copies into these buffers (same size: no allocation)
    frame_.right.image = right;
    const auto r = grabber_->grab(frame_, timeout);
    if (r == GrabResult::Ok) {
      stamp_ns = frame_.left.timestamp_ns;
      if (frame_.left.image.data != left.data) frame_.left.image.copyTo(left);
      if (frame_.right.image.data != right.data) frame_.right.image.copyTo(right);
    }
    return r;
  }
  void requestStop() override {
    if (grabber_) grabber_->requestStop();
  }
  std::string lastError() const override { return grabber_ ? grabber_->lastError() : std::string(); }
  json counters() const override {
    json j = {{"left", cameraCounters(left_->counters())}, {"left_state", toString(left_->state())}};
    if (right_) {
      j["right"] = cameraCounters(right_->counters());
      j["right_state"] = toString(right_->state());
    }
    const auto s = grabber_->counters();
    j["pairs"] = s.pairs;
    j["unpaired_left"] = s.unpaired_left;
    j["unpaired_right"] = s.unpaired_right;
    j["max_skew_ms"] = static_cast<double>(s.max_skew_ns) / 1e6;
    return j;
  }

 private:
  static std::string openOne(V4L2Camera& cam) {
    if (cam.open() < 0 || cam.start() < 0) return cam.lastError();  // it names the camera and the device
    return "";
  }
  CameraRigConfig rig_;
  Syscalls& sys_;
  bool usb_reset_;
  usb::LibusbResetter usb_left_, usb_right_;
  std::unique_ptr<V4L2Camera> left_, right_;
  std::unique_ptr<StereoGrabber> grabber_;
  StereoFrame frame_;
  cv::Size size_;
};

class V4L2Tele final : public hal::TeleSource {
 public:
  V4L2Tele(const CameraConfig& c, Syscalls& sys, bool usb_reset) : config_(c), sys_(sys), usb_reset_(usb_reset) {}
  std::string open() override {
    cam_ = std::make_unique<V4L2Camera>(config_, sys_, usb_reset_ ? &usb_ : nullptr);
    if (cam_->open() < 0 || cam_->start() < 0) return cam_->lastError();
    return "";
  }
  bool continuous() const override { return true; }
  GrabResult grab(cv::Mat& out, std::int64_t& stamp_ns, hal::Ms timeout) override {
    frame_.image = out;
    const auto r = cam_->grab(frame_, timeout);
    if (r == GrabResult::Ok) {
      out = frame_.image;
      stamp_ns = frame_.timestamp_ns;
    }
    return r;
  }
  void requestStop() override {
    if (cam_) cam_->requestStop();
  }
  std::string lastError() const override { return cam_ ? cam_->lastError() : std::string(); }
  json counters() const override {
    json j = cameraCounters(cam_->counters());
    j["state"] = toString(cam_->state());
    return j;
  }

 private:
  CameraConfig config_;
  Syscalls& sys_;
  bool usb_reset_;
  usb::LibusbResetter usb_;
  std::unique_ptr<V4L2Camera> cam_;
  Frame frame_;
};

}  // namespace

std::unique_ptr<hal::WideSource> makeV4L2Wide(const CameraRigConfig& rig, Syscalls& sys, bool usb_reset) {
  return std::make_unique<V4L2Wide>(rig, sys, usb_reset);
}

std::unique_ptr<hal::TeleSource> makeV4L2Tele(const CameraConfig& camera, Syscalls& sys, bool usb_reset) {
  return std::make_unique<V4L2Tele>(camera, sys, usb_reset);
}

}  // namespace saccade::camera
