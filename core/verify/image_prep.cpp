#include "verify/image_prep.h"

#include <opencv2/imgproc.hpp>

namespace saccade::verify::detail {

void stretchContrast(cv::Mat& img) {
  int hist[256] = {0};
  for (int y = 0; y < img.rows; ++y) {
    const uchar* row = img.ptr<uchar>(y);
    for (int x = 0; x < img.cols; ++x) ++hist[row[x]];
  }
  const long total = static_cast<long>(img.total());
  const long cut = total / 100;
  int lo = 0, hi = 255;
  for (long acc = 0; lo < 255 && (acc += hist[lo]) <= cut;) ++lo;
  for (long acc = 0; hi > 0 && (acc += hist[hi]) <= cut;) --hi;
  if (hi - lo < 8 || (lo == 0 && hi == 255)) return;  // flat, or already full range
  const double a = 255.0 / (hi - lo);
  img.convertTo(img, CV_8U, a, -a * lo);
}

bool toGrey(const cv::Mat& in, cv::Mat& grey) {
  if (in.empty() || in.depth() != CV_8U) return false;
  switch (in.channels()) {
    case 1:
      grey = in;
      return true;
    case 3:
      cv::cvtColor(in, grey, cv::COLOR_BGR2GRAY);
      return true;
    case 4:
      cv::cvtColor(in, grey, cv::COLOR_BGRA2GRAY);
      return true;
    default:
      return false;
  }
}

}  // namespace saccade::verify::detail
