// Stabilisation after a saccade: once the PTU reports the target reached, wait the configured time
// (1.0 s by default, as in the paper); optionally end earlier once consecutive telephoto frames
// differ by less than a threshold, but never later than the configured time. Pure: fed frames and
// times by the caller, so it runs on virtual time. Thread-compatible.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

namespace saccade::pantilt {

struct StabilisationConfig {
  double max_wait_s = 1.0;       // the upper bound (sec. 4: 1 s)
  bool early_exit = false;       // end once the image is steady
  double min_wait_s = 0.0;       // never end before this, even when steady
  double diff_threshold = 0.01;  // mean |a - b| / 255 between consecutive frames
  int steady_pairs = 2;          // consecutive frame pairs under the threshold
  int pixel_step = 2;            // compare every Nth pixel of every Nth row (speed)
};

// An 8-bit single-channel image in caller memory (e.g. a cv::Mat's data, cols, rows, step).
struct GrayView {
  const uint8_t* data = nullptr;
  int width = 0;
  int height = 0;
  size_t stride = 0;  // bytes per row
};

// Mean absolute difference in [0, 1] over every `step`th pixel of every `step`th row;
// -1 when the images differ in size or are empty.
double meanAbsDifference(const GrayView& a, const GrayView& b, int step = 1);

class Stabiliser {
 public:
  enum class Outcome { Waiting, Steady, TimeUp };

  explicit Stabiliser(StabilisationConfig config = {}) : config_(config) {}

  // The PTU reported the target reached at t_s: the wait starts (and any earlier one is dropped).
  void start(double t_s);
  // A telephoto frame grabbed at t_s. Frames before the start are ignored. Returns the outcome.
  Outcome feed(const GrayView& frame, double t_s);
  // The outcome at now_s without a frame (TimeUp once the bound has passed).
  Outcome poll(double now_s);

  bool started() const { return started_; }
  double deadline() const { return start_s_ + config_.max_wait_s; }
  // When the wait ended (Steady: the frame that showed it; TimeUp: the deadline).
  std::optional<double> endedAt() const { return ended_at_; }
  Outcome outcome() const { return outcome_; }
  double lastDifference() const { return last_diff_; }
  int framesCompared() const { return compared_; }
  const StabilisationConfig& config() const { return config_; }

 private:
  StabilisationConfig config_;
  bool started_ = false;
  double start_s_ = 0;
  std::optional<double> ended_at_;
  Outcome outcome_ = Outcome::Waiting;
  std::vector<uint8_t> prev_;  // the previous frame, packed; reused (no allocation in steady state)
  int prev_w_ = 0, prev_h_ = 0;
  bool have_prev_ = false;
  int steady_ = 0;
  int compared_ = 0;
  double last_diff_ = -1;
};

}  // namespace saccade::pantilt
