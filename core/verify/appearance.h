// The appearance cue (beyond the paper, docs/model.md "Appearance cues"): where a template looks
// like a part of the wide image, by normalised cross-correlation at the sizes the target can have
// there. It serves the targets SIFT cannot vote for in the wide image (small, grey or with little
// texture): with the sample as the template before the first detection, and with the wide-image
// appearance of each verified target (an in-room exemplar: same size, colour and light as its
// siblings) after it. Pure functions; reentrant.
#pragma once

#include <vector>

#include <opencv2/core/mat.hpp>

namespace saccade::verify {

// Template widths from lo to hi pixels, each `ratio` times the previous (lo and hi included).
std::vector<double> widthsBetween(double lo, double hi, double ratio);

// image and templ: CV_8UC1. For every cell of an out_size grid over the image (a cell covers
// image.cols / out_size.width pixels), the best zero-mean normalised cross-correlation
// (TM_CCOEFF_NORMED, clamped to [0, 1]) of the template resized to any of the widths (its aspect
// kept) with its centre in that cell. CV_32F; zeros where no width fits; empty on bad input.
// Invariant to gain and offset, so that lighting per view does not matter.
// Templates over 48 px wide are matched on a halved (over 96: quartered) image.
cv::Mat templateScoreMap(const cv::Mat& image, const cv::Mat& templ, const std::vector<double>& widths,
                         cv::Size out_size);

}  // namespace saccade::verify
