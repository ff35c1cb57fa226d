// Hand-built SaliencyMaps for the attention tests: every one of the 45 maps zero unless a test
// fills it, so that the expected numbers can be computed by hand.
#pragma once

#include <opencv2/core.hpp>

#include "saliency/saliency.h"

namespace saccade::attention::test {

// Maps of map_size whose pixels each cover a 16 x 16 block of the input (output level 4).
inline saliency::SaliencyMaps zeroMaps(cv::Size map_size = {10, 8}) {
  saliency::SaliencyMaps m;
  m.output_level = 4;
  m.input_size = {map_size.width * 16, map_size.height * 16};
  for (auto& f : m.feature) f = cv::Mat::zeros(map_size, CV_32F);
  for (auto& c : m.conspicuity) c = cv::Mat::zeros(map_size, CV_32F);
  m.saliency = cv::Mat::zeros(map_size, CV_32F);
  return m;
}

// Map i of the 45-vector, writable.
inline cv::Mat& mapAt(saliency::SaliencyMaps& m, int i) {
  return i < saliency::kNumConspicuity ? m.conspicuity[static_cast<std::size_t>(i)]
                                       : m.feature[static_cast<std::size_t>(i - saliency::kNumConspicuity)];
}

}  // namespace saccade::attention::test
