#include "verify/appearance.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace saccade::verify {

namespace {
constexpr double kMinLevelWidth = 24;
}  // namespace

std::vector<double> widthsBetween(double lo, double hi, double ratio) {
  std::vector<double> w;
  if (!(lo > 0) || !(hi >= lo) || !(ratio > 1.0)) return w;
  for (double x = lo; x < hi * (1 - 1e-9) && w.size() < 64; x *= ratio) w.push_back(x);
  w.push_back(hi);
  return w;
}

cv::Mat templateScoreMap(const cv::Mat& image, const cv::Mat& templ, const std::vector<double>& widths,
                         cv::Size out_size) {
  if (image.empty() || templ.empty() || image.type() != CV_8UC1 || templ.type() != CV_8UC1 || out_size.width <= 0 ||
      out_size.height <= 0) {
    return {};
  }
  cv::Mat out = cv::Mat::zeros(out_size, CV_32F);
  const double cell_x = static_cast<double>(image.cols) / out_size.width;
  const double cell_y = static_cast<double>(image.rows) / out_size.height;
  const double aspect = static_cast<double>(templ.rows) / templ.cols;
  // Large templates are matched on a halved or quartered image (a quarter or a sixteenth of the
  // work), keeping at least kMinLevelWidth pixels of template there.
  std::array<cv::Mat, 3> pyr;
  pyr[0] = image;
  cv::Mat t, res;
  for (const double w : widths) {
    int level = 0;
    while (level < 2 && w / (1 << (level + 1)) >= kMinLevelWidth) ++level;
    const double f = 1 << level;
    const int tw = static_cast<int>(std::lround(w / f));
    const int th = static_cast<int>(std::lround(w * aspect / f));
    for (int l = 1; l <= level; ++l) {
      if (pyr[static_cast<std::size_t>(l)].empty()) {
        const cv::Mat& prev = pyr[static_cast<std::size_t>(l - 1)];
        cv::resize(prev, pyr[static_cast<std::size_t>(l)], cv::Size((prev.cols + 1) / 2, (prev.rows + 1) / 2), 0, 0,
                   cv::INTER_AREA);
      }
    }
    const cv::Mat& img = pyr[static_cast<std::size_t>(level)];
    if (tw < 6 || th < 6 || tw > img.cols || th > img.rows) continue;
    cv::resize(templ, t, cv::Size(tw, th), 0, 0, tw < templ.cols ? cv::INTER_AREA : cv::INTER_LINEAR);
    cv::Scalar mean, sd;
    cv::meanStdDev(t, mean, sd);
    if (!(sd[0] > 2.0)) continue;  // a flat template correlates with nothing
    cv::matchTemplate(img, t, res, cv::TM_CCOEFF_NORMED);
    cv::patchNaNs(res, 0);
    // res(y, x) is the template with its top-left corner at (x, y): its centre is half a size on,
    // in pixels of this level.
    const double sx = image.cols / static_cast<double>(img.cols), sy = image.rows / static_cast<double>(img.rows);
    for (int y = 0; y < res.rows; ++y) {
      const float* r = res.ptr<float>(y);
      const int cy = std::min(out_size.height - 1, static_cast<int>((y + th / 2.0) * sy / cell_y));
      float* o = out.ptr<float>(cy);
      for (int x = 0; x < res.cols; ++x) {
        const float v = r[x];
        if (!(v > 0)) continue;
        const int cx = std::min(out_size.width - 1, static_cast<int>((x + tw / 2.0) * sx / cell_x));
        if (v > o[cx]) o[cx] = std::min(v, 1.0f);
      }
    }
  }
  return out;
}

}  // namespace saccade::verify
