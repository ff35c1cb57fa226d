// Disparity of one candidate by matching its left-image patch along the epipolar line of a
// rectified pair (zero-mean NCC on grey, sub-pixel by a parabola through the best three costs).
// Pure function: reentrant. Bad input (empty images, a patch outside the image) is an error value.
#pragma once

#include <string>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

#include "common/result.h"

namespace saccade::geometry {

struct MatchParams {
  double min_disparity = 0;    // pixels; 0 admits points at infinity (the panorama)
  double max_disparity = 64;   // pixels; searched d in [min, max], clipped to the image
  int max_patch_side = 41;     // a larger candidate region is matched by its central part
  int min_patch_side = 7;      // a smaller one is grown around its centre to this size
  double min_texture = 2.0;    // grey-level standard deviation below which a patch is textureless
  double min_confidence = 0.5; // results below this are still returned, with ok == false
};

struct DisparityMatch {
  double disparity = 0;      // u_left - u_right, sub-pixel
  double ncc = 0;            // best zero-mean NCC score in [-1, 1]
  double second_ncc = -1;    // best score at least 2 px away from the best (uniqueness)
  // In [0, 1]: the NCC peak, reduced when a second peak is nearly as good (ambiguous, e.g.
  // repetitive texture) or the patch has little texture.
  double confidence = 0;
  bool ok = false;           // confidence >= params.min_confidence
  cv::Rect patch;            // the left patch that was matched, in left-image pixels
};

enum class MatchError { kEmptyImage, kSizeMismatch, kBadType, kOutsideImage, kTextureless, kNoRange };
const char* toString(MatchError e);

// left and right: rectified grey images, CV_8UC1, same size. region: the candidate's bounding box
// in the left image (e.g. a connected region of the object map); its centre is the point whose
// disparity is wanted.
Result<DisparityMatch, MatchError> matchDisparity(const cv::Mat& left_grey, const cv::Mat& right_grey,
                                                  const cv::Rect& region,
                                                  const MatchParams& params = {});

}  // namespace saccade::geometry
