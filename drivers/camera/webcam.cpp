// drivers.camera: webcam: one camera for the wide pair, a virtual telephoto warped from it.
#include "camera/webcam.h"

#include <atomic>
#include <chrono>
#include <utility>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

namespace saccade::camera {

using nlohmann::json;

WebcamGeometry webcamGeometry(const WebcamOptics& optics, cv::Size size) {
  WebcamGeometry g;
  g.rig.intrinsics = geometry::Intrinsics::fromHorizontalFov(size.width, size.height, optics.wide_hfov_deg);
  g.rig.baseline_m = optics.baseline_m;
  g.rig.left_in_head = geometry::Pose(Eigen::Translation3d(-0.5 * g.rig.baseline_m, 0, 0));
  // The virtual telephoto turns about the webcam's optical centre: no parallax between the two,
  // so a candidate's direction alone points it, whatever its distance.
  g.kinematics.base_in_head = g.rig.left_in_head;
  g.kinematics.camera_offset = Eigen::Vector3d::Zero();
  g.kinematics.telephoto = geometry::Intrinsics::fromHorizontalFov(size.width, size.height, optics.tele_hfov_deg);
  return g;
}

hal::HeadGeometry webcamHeadGeometry(const WebcamOptics& optics) {
  return {[optics](cv::Size wide) { return webcamGeometry(optics, wide).rig; },
          [optics](cv::Size wide) { return webcamGeometry(optics, wide).kinematics; }};
}

namespace {

Eigen::Matrix3d cameraMatrix(const geometry::Intrinsics& k) {
  Eigen::Matrix3d m;
  m << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1;
  return m;
}

}  // namespace

cv::Matx33d teleToWide(const WebcamGeometry& g, const geometry::PanTilt& pt) {
  const Eigen::Matrix3d r_tele = g.kinematics.forward(pt).linear();
  const Eigen::Matrix3d r_left = g.rig.left_in_head.linear();
  const Eigen::Matrix3d h =
      cameraMatrix(g.rig.intrinsics) * r_left.transpose() * r_tele * cameraMatrix(g.kinematics.telephoto).inverse();
  cv::Matx33d out;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out(r, c) = h(r, c);
  return out;
}

namespace {

class WebcamWide final : public hal::WideSource {
 public:
  WebcamWide(std::unique_ptr<hal::TeleSource> camera, cv::Size size, std::shared_ptr<WebcamFrame> shared)
      : camera_(std::move(camera)), size_(size), shared_(std::move(shared)) {}
  std::string open() override { return camera_->open(); }
  cv::Size size() const override { return size_; }
  bool continuous() const override { return camera_->continuous(); }
  GrabResult grab(cv::Mat& left, cv::Mat& right, std::int64_t& stamp_ns, double, hal::Ms timeout) override {
    const auto r = camera_->grab(left, stamp_ns, timeout);
    if (r != GrabResult::Ok) return r;
    left.copyTo(right);
    {
      MutexLock lock(shared_->mutex);
      left.copyTo(shared_->bgr);
      shared_->stamp_ns = stamp_ns;
    }
    shared_->fresh.notify_all();
    ++pairs_;
    return r;
  }
  void requestStop() override {
    camera_->requestStop();
    {
      MutexLock lock(shared_->mutex);
      shared_->stopped = true;
    }
    shared_->fresh.notify_all();
  }
  std::string lastError() const override { return camera_->lastError(); }
  json counters() const override { return {{"pairs", pairs_.load()}, {"left", camera_->counters()}, {"mono", true}}; }

 private:
  std::unique_ptr<hal::TeleSource> camera_;
  cv::Size size_;
  std::shared_ptr<WebcamFrame> shared_;
  std::atomic<std::uint64_t> pairs_{0};
};

class WebcamTele final : public hal::TeleSource {
 public:
  WebcamTele(WebcamGeometry g, std::shared_ptr<WebcamFrame> shared, const hal::PoseSlot& pose)
      : g_(std::move(g)), shared_(std::move(shared)), pose_(pose) {}
  std::string open() override { return ""; }
  // Its frames follow the webcam's: a grab waits for the next one.
  bool continuous() const override { return false; }
  GrabResult grab(cv::Mat& out, std::int64_t& stamp_ns, hal::Ms timeout) override {
    cv::Mat src;
    {
      MutexLock lock(shared_->mutex);
      const auto deadline = std::chrono::steady_clock::now() + timeout;
      while (!shared_->stopped && (shared_->bgr.empty() || shared_->stamp_ns <= last_)) {
        if (shared_->fresh.wait_until(lock.native(), deadline) == std::cv_status::timeout) break;
      }
      if (shared_->stopped) return GrabResult::Stopped;
      if (shared_->bgr.empty() || shared_->stamp_ns <= last_) return GrabResult::Timeout;
      src = shared_->bgr.clone();
      stamp_ns = last_ = shared_->stamp_ns;
    }
    geometry::PanTilt pt;
    {
      MutexLock lock(pose_.mutex);
      pt = {pose_.sample.pan_deg, pose_.sample.tilt_deg};
    }
    const auto& k = g_.kinematics.telephoto;
    cv::warpPerspective(src, out, teleToWide(g_, pt), cv::Size(k.width, k.height),
                        cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_CONSTANT, cv::Scalar::all(0));
    ++frames_;
    return GrabResult::Ok;
  }
  void requestStop() override {
    {
      MutexLock lock(shared_->mutex);
      shared_->stopped = true;
    }
    shared_->fresh.notify_all();
  }
  std::string lastError() const override { return ""; }
  json counters() const override { return {{"frames", frames_.load()}, {"virtual", true}}; }

 private:
  WebcamGeometry g_;
  std::shared_ptr<WebcamFrame> shared_;
  const hal::PoseSlot& pose_;
  std::int64_t last_ = 0;
  std::atomic<std::uint64_t> frames_{0};
};

}  // namespace

std::unique_ptr<hal::WideSource> makeWebcamWide(std::unique_ptr<hal::TeleSource> camera, cv::Size size,
                                                std::shared_ptr<WebcamFrame> shared) {
  return std::make_unique<WebcamWide>(std::move(camera), size, std::move(shared));
}

std::unique_ptr<hal::TeleSource> makeWebcamTele(WebcamGeometry geometry, std::shared_ptr<WebcamFrame> shared,
                                                const hal::PoseSlot& pose) {
  return std::make_unique<WebcamTele>(std::move(geometry), std::move(shared), pose);
}

}  // namespace saccade::camera
