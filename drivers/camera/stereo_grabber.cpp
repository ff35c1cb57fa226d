#include "camera/stereo_grabber.h"

#include <algorithm>
#include <cstdlib>

#include "camera/syscalls.h"

namespace saccade::camera {

PairDecision decidePair(std::int64_t left_ns, std::int64_t right_ns, std::int64_t tolerance_ns,
                        std::int64_t left_period_ns, std::int64_t right_period_ns) {
  const std::int64_t diff = left_ns - right_ns;
  // Right is older: the next right frame comes about right_period later, and is nearer to this
  // left frame when the gap exceeds half of that period.
  if (diff > 0 && diff > std::min(tolerance_ns, right_period_ns / 2)) return PairDecision::DropRight;
  if (diff < 0 && -diff > std::min(tolerance_ns, left_period_ns / 2)) return PairDecision::DropLeft;
  return PairDecision::Pair;
}

namespace {
StereoGrabber::Clock orMonotonic(StereoGrabber::Clock c) {
  if (c) return c;
  return [] { return linuxSyscalls().monotonicNs(); };
}
}  // namespace

StereoGrabber::StereoGrabber(FrameSource& left, FrameSource& right, Clock now, std::int64_t tolerance_ns)
    : left_(&left), right_(&right), now_(orMonotonic(std::move(now))), tolerance_ns_(tolerance_ns) {
  left_period_ns_ = left.framePeriodNs();
  right_period_ns_ = right.framePeriodNs();
  if (tolerance_ns_ <= 0) tolerance_ns_ = std::max(left_period_ns_, right_period_ns_) / 2;
  if (const calib::StereoCalibration* c = left.rectification()) rectifier_.emplace(*c);
}

StereoGrabber::StereoGrabber(FrameSource& side_by_side, Clock now)
    : left_(&side_by_side), right_(nullptr), now_(orMonotonic(std::move(now))) {
  if (const calib::StereoCalibration* c = side_by_side.rectification()) rectifier_.emplace(*c);
}

void StereoGrabber::setRectification(const calib::StereoCalibration& c) { rectifier_.emplace(c); }

bool StereoGrabber::deliver(const cv::Mat& left, const cv::Mat& right, StereoFrame& out) {
  if (!rectifier_) {
    left.copyTo(out.left.image);
    right.copyTo(out.right.image);
    return true;
  }
  std::string e = rectifier_->apply(0, left, out.left.image);
  if (e.empty()) e = rectifier_->apply(1, right, out.right.image);
  if (e.empty()) return true;
  last_error_ = std::move(e);
  return false;
}

void StereoGrabber::requestStop() {
  stop_.store(true, std::memory_order_release);
  left_->requestStop();
  if (right_) right_->requestStop();
}

StereoCounters StereoGrabber::counters() const {
  return StereoCounters{pairs_.load(std::memory_order_relaxed), unpaired_left_.load(std::memory_order_relaxed),
                        unpaired_right_.load(std::memory_order_relaxed), max_skew_ns_.load(std::memory_order_relaxed)};
}

GrabResult StereoGrabber::grab(StereoFrame& out, std::chrono::milliseconds timeout) {
  const std::int64_t deadline = now_() + std::chrono::duration_cast<std::chrono::nanoseconds>(timeout).count();
  return right_ ? grabPair(out, deadline) : grabSideBySide(out, deadline);
}

GrabResult StereoGrabber::grabSide(FrameSource& src, Frame& into, std::int64_t deadline) {
  const std::int64_t left_ns = std::max<std::int64_t>(0, deadline - now_());
  const GrabResult r = src.grab(into, std::chrono::milliseconds((left_ns + 999'999) / 1'000'000));
  if (r != GrabResult::Ok) last_error_ = src.lastError();
  return r;
}

GrabResult StereoGrabber::grabPair(StereoFrame& out, std::int64_t deadline) {
  for (;;) {
    if (stop_.load(std::memory_order_acquire)) {
      last_error_ = "stereo: stop requested";
      return GrabResult::Stopped;
    }
    if (!have_left_) {
      if (const GrabResult r = grabSide(*left_, pending_left_, deadline); r != GrabResult::Ok) return r;
      have_left_ = true;
    }
    if (!have_right_) {
      if (const GrabResult r = grabSide(*right_, pending_right_, deadline); r != GrabResult::Ok) return r;
      have_right_ = true;
    }
    switch (decidePair(pending_left_.timestamp_ns, pending_right_.timestamp_ns, tolerance_ns_, left_period_ns_,
                       right_period_ns_)) {
      case PairDecision::DropLeft:
        have_left_ = false;
        unpaired_left_.fetch_add(1, std::memory_order_relaxed);
        continue;
      case PairDecision::DropRight:
        have_right_ = false;
        unpaired_right_.fetch_add(1, std::memory_order_relaxed);
        continue;
      case PairDecision::Pair:
        break;
    }
    // Copy (or rectify), not swap: out may hold headers of pooled frames that must stay put.
    have_left_ = have_right_ = false;
    if (!deliver(pending_left_.image, pending_right_.image, out)) return GrabResult::Failed;
    out.left.timestamp_ns = pending_left_.timestamp_ns;
    out.left.sequence = pending_left_.sequence;
    out.right.timestamp_ns = pending_right_.timestamp_ns;
    out.right.sequence = pending_right_.sequence;
    pairs_.fetch_add(1, std::memory_order_relaxed);
    const std::int64_t skew = std::llabs(out.left.timestamp_ns - out.right.timestamp_ns);
    if (skew > max_skew_ns_.load(std::memory_order_relaxed)) max_skew_ns_.store(skew, std::memory_order_relaxed);
    return GrabResult::Ok;
  }
}

GrabResult StereoGrabber::grabSideBySide(StereoFrame& out, std::int64_t deadline) {
  if (stop_.load(std::memory_order_acquire)) {
    last_error_ = "stereo: stop requested";
    return GrabResult::Stopped;
  }
  if (const GrabResult r = grabSide(*left_, pending_left_, deadline); r != GrabResult::Ok) return r;
  const cv::Mat& img = pending_left_.image;
  if (img.cols < 2 || img.cols % 2 != 0) {
    last_error_ = "stereo: side-by-side frame is " + std::to_string(img.cols) + " wide, need an even width";
    return GrabResult::Failed;
  }
  const int half = img.cols / 2;
  if (!deliver(img(cv::Rect(0, 0, half, img.rows)), img(cv::Rect(half, 0, half, img.rows)), out))
    return GrabResult::Failed;
  out.left.timestamp_ns = out.right.timestamp_ns = pending_left_.timestamp_ns;
  out.left.sequence = out.right.sequence = pending_left_.sequence;
  pairs_.fetch_add(1, std::memory_order_relaxed);
  return GrabResult::Ok;
}

}  // namespace saccade::camera
