// Itti-Koch bottom-up saliency (sec. 3.2 of the paper) with the 45 adaptable weights of eq. (1).
// SaliencyEngine is thread-bound (it owns scratch buffers reused across frames); SaliencyMaps is a
// value. See docs/model.md for every equation and choice.
#pragma once

#include <array>
#include <string>

#include <opencv2/core/mat.hpp>

#include "common/result.h"
#include "saliency/params.h"
#include "saliency/weights.h"

namespace saccade::saliency {

// Every intermediate map of one frame, at the output level (CV_32F, single channel).
struct SaliencyMaps {
  cv::Size input_size;                               // the input image's size
  int output_level = 4;                              // maps are input_size / 2^output_level (rounded up, >= 1)
  std::array<cv::Mat, kNumFeatureMaps> feature;      // N(FM), indexed 6 * feature + k
  std::array<cv::Mat, kNumConspicuity> conspicuity;  // CM after N(.), with the weights used
  cv::Mat saliency;                                  // S = sum_k w_CM,k CM_k / 3 (eq. 1), >= 0
  Weights weights;                                   // the weights that made conspicuity and saliency
  bool joint_orientation = false;                    // SaliencyParams::joint_orientation of the engine that made them

  cv::Size mapSize() const { return saliency.size(); }
  // Factor from map to input coordinates in x and y.
  double scaleX() const { return static_cast<double>(input_size.width) / saliency.cols; }
  double scaleY() const { return static_cast<double>(input_size.height) / saliency.rows; }
  // Map with index i of the 45-vector: 0..2 conspicuity maps, 3..44 feature maps.
  const cv::Mat& map(int weight_index) const {
    return weight_index < kNumConspicuity ? conspicuity[static_cast<std::size_t>(weight_index)]
                                          : feature[static_cast<std::size_t>(weight_index - kNumConspicuity)];
  }
};

enum class SaliencyError { Empty, WrongType, TooSmall };
std::string toString(SaliencyError e);

using saccade::Result;

inline constexpr int kMinInputWidth = 64;
inline constexpr int kMinInputHeight = 48;

class SaliencyEngine {
 public:
  explicit SaliencyEngine(SaliencyParams params = {});
  ~SaliencyEngine();
  SaliencyEngine(const SaliencyEngine&) = delete;
  SaliencyEngine& operator=(const SaliencyEngine&) = delete;

  // Full computation on an 8-bit BGR image (CV_8UC3), at least 64x48.
  Result<SaliencyMaps, SaliencyError> compute(const cv::Mat& bgr, const Weights& weights = Weights{});
  // In-place variant that reuses out's buffers (no allocation in steady state). Returns false and
  // sets err on bad input, leaving out untouched.
  bool compute(const cv::Mat& bgr, const Weights& weights, SaliencyMaps& out, SaliencyError* err = nullptr);

  const SaliencyParams& params() const { return params_; }

 private:
  struct Scratch;
  SaliencyParams params_;
  Scratch* scratch_;
};

// Re-combines conspicuity and saliency maps from the cached feature maps with new weights,
// without touching pyramids or filters (eq. 1). Reuses maps' buffers.
void recombine(SaliencyMaps& maps, const Weights& weights);

// Itti's normalisation operator N(.) (in place): scale to [0, 1], then multiply by (1 - m)^2,
// m the mean of the local maxima other than the global one.
void normalise(cv::Mat& map);

}  // namespace saccade::saliency
