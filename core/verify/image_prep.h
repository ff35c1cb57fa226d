// Image preparation shared by the verifier and the locator (internal to saccade_verify): grey
// conversion and the contrast stretch SIFT needs. Free functions; thread-safe.
#pragma once

#include <opencv2/core/mat.hpp>

namespace saccade::verify::detail {

// SIFT's contrast threshold is absolute, so a dim frame loses most of its keypoints; stretching
// the 1st..99th percentile grey range to 0..255 gives dark and bright frames the same features.
// In place; a flat image or one already at full range is left as it is.
void stretchContrast(cv::Mat& img);

// Grey view of an 8-bit image (1, 3 = BGR or 4 = BGRA channels); false for any other type. A grey
// input is shared, not copied.
bool toGrey(const cv::Mat& in, cv::Mat& grey);

}  // namespace saccade::verify::detail
