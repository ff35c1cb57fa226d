#include "pantilt/stabiliser.h"

#include <algorithm>
#include <cstdlib>
#include <cstring>

namespace saccade::pantilt {

double meanAbsDifference(const GrayView& a, const GrayView& b, int step) {
  if (!a.data || !b.data || a.width <= 0 || a.height <= 0 || a.width != b.width ||
      a.height != b.height) {
    return -1.0;
  }
  step = std::max(1, step);
  uint64_t sum = 0, n = 0;
  for (int y = 0; y < a.height; y += step) {
    const uint8_t* pa = a.data + static_cast<size_t>(y) * a.stride;
    const uint8_t* pb = b.data + static_cast<size_t>(y) * b.stride;
    for (int x = 0; x < a.width; x += step) {
      sum += static_cast<uint64_t>(std::abs(int{pa[x]} - int{pb[x]}));
      ++n;
    }
  }
  return static_cast<double>(sum) / (255.0 * static_cast<double>(n));
}

void Stabiliser::start(double t_s) {
  started_ = true;
  start_s_ = t_s;
  ended_at_.reset();
  outcome_ = Outcome::Waiting;
  have_prev_ = false;
  steady_ = 0;
  compared_ = 0;
  last_diff_ = -1;
}

Stabiliser::Outcome Stabiliser::poll(double now_s) {
  if (!started_ || outcome_ != Outcome::Waiting) return outcome_;
  if (now_s >= deadline()) {
    outcome_ = Outcome::TimeUp;
    ended_at_ = deadline();
  }
  return outcome_;
}

Stabiliser::Outcome Stabiliser::feed(const GrayView& frame, double t_s) {
  if (!started_ || outcome_ != Outcome::Waiting) return outcome_;
  if (t_s < start_s_) return outcome_;  // grabbed while still moving
  if (poll(t_s) != Outcome::Waiting) return outcome_;
  if (!config_.early_exit || !frame.data || frame.width <= 0 || frame.height <= 0) return outcome_;

  const GrayView prev{prev_.data(), prev_w_, prev_h_, static_cast<size_t>(prev_w_)};
  if (have_prev_) {
    last_diff_ = meanAbsDifference(prev, frame, config_.pixel_step);
    ++compared_;
    if (last_diff_ >= 0 && last_diff_ < config_.diff_threshold) {
      ++steady_;
    } else {
      steady_ = 0;  // moving again, or a frame of another size
    }
  }
  // Keep this frame for the next comparison.
  prev_w_ = frame.width;
  prev_h_ = frame.height;
  prev_.resize(static_cast<size_t>(prev_w_) * static_cast<size_t>(prev_h_));
  for (int y = 0; y < prev_h_; ++y) {
    std::memcpy(prev_.data() + static_cast<size_t>(y) * static_cast<size_t>(prev_w_),
                frame.data + static_cast<size_t>(y) * frame.stride, static_cast<size_t>(prev_w_));
  }
  have_prev_ = true;

  if (steady_ >= std::max(1, config_.steady_pairs) && t_s - start_s_ >= config_.min_wait_s) {
    outcome_ = Outcome::Steady;
    ended_at_ = t_s;
  }
  return outcome_;
}

}  // namespace saccade::pantilt
