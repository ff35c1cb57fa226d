// StereoGrabber: a synchronised left/right pair from two FrameSources (pairs by nearest
// timestamp within half a frame period, counting the frames left without a partner) or from
// one side-by-side device (each frame is left | right). Thread-bound like its sources;
// requestStop() and counters() are thread-safe. With a calibration (the left source's
// rectification(), i.e. camera.rectification, or setRectification()) every pair comes out
// undistorted and rectified: maps are computed once, each image costs one cv::remap.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "calib/stereo_calibration.h"
#include "camera/frame_source.h"
#include "camera/rectifier.h"

namespace saccade::camera {

struct StereoFrame {
  Frame left;
  Frame right;
};

struct StereoCounters {
  std::uint64_t pairs = 0;
  std::uint64_t unpaired_left = 0;  // left frames dropped: no right frame close enough
  std::uint64_t unpaired_right = 0;
  std::int64_t max_skew_ns = 0;  // largest |left - right| among the pairs
};

enum class PairDecision { Pair, DropLeft, DropRight };

// The pairing rule. The older frame of the two is dropped when its partner side's next frame
// (expected one period later) would lie nearer, or when the two are further apart than
// tolerance; otherwise they pair. With equal rates and tolerance half a period this is "nearest
// timestamp within half a period"; with unequal rates it still takes the nearest partner.
PairDecision decidePair(std::int64_t left_ns, std::int64_t right_ns, std::int64_t tolerance_ns,
                        std::int64_t left_period_ns, std::int64_t right_period_ns);

class StereoGrabber {
 public:
  using Clock = std::function<std::int64_t()>;  // CLOCK_MONOTONIC ns; tests pass a fake one

  // Two cameras; the sources must outlive the grabber. tolerance_ns 0: half the longer period.
  StereoGrabber(FrameSource& left, FrameSource& right, Clock now = {}, std::int64_t tolerance_ns = 0);
  // One side-by-side device (an even-width frame, left half first).
  explicit StereoGrabber(FrameSource& side_by_side, Clock now = {});

  // The next pair, within timeout. Images are copied into out (reusing its buffers), so out may
  // hold pooled frames. A frame waiting for its partner is kept for the next call.
  GrabResult grab(StereoFrame& out, std::chrono::milliseconds timeout);
  // Rectify every pair from now on with c (replaces the sources' calibration). Not thread-safe:
  // call before grabbing, from the grabbing thread.
  void setRectification(const calib::StereoCalibration& c);
  bool rectifying() const { return rectifier_.has_value(); }
  void requestStop();
  StereoCounters counters() const;
  const std::string& lastError() const { return last_error_; }
  std::int64_t toleranceNs() const { return tolerance_ns_; }

 private:
  GrabResult grabSide(FrameSource& src, Frame& into, std::int64_t deadline);
  GrabResult grabPair(StereoFrame& out, std::int64_t deadline);
  GrabResult grabSideBySide(StereoFrame& out, std::int64_t deadline);
  // Copies (or rectifies) one pair into out; false with last_error_ set when the sizes disagree.
  bool deliver(const cv::Mat& left, const cv::Mat& right, StereoFrame& out);

  FrameSource* left_;
  FrameSource* right_;  // null in side-by-side mode
  Clock now_;
  std::int64_t tolerance_ns_ = 0;
  std::int64_t left_period_ns_ = 0, right_period_ns_ = 0;
  Frame pending_left_, pending_right_;
  bool have_left_ = false, have_right_ = false;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> pairs_{0}, unpaired_left_{0}, unpaired_right_{0};
  std::atomic<std::int64_t> max_skew_ns_{0};
  std::string last_error_;
  std::optional<StereoRectifier> rectifier_;
};

}  // namespace saccade::camera
