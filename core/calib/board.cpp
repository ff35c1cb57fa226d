#include "calib/board.h"

#include <algorithm>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace saccade::calib {

std::vector<cv::Point3f> boardPoints(const BoardSpec& board) {
  std::vector<cv::Point3f> pts;
  pts.reserve(static_cast<std::size_t>(board.inner.area()));
  for (int r = 0; r < board.inner.height; ++r)
    for (int c = 0; c < board.inner.width; ++c)
      pts.emplace_back(static_cast<float>(c * board.square), static_cast<float>(r * board.square), 0.f);
  return pts;
}

std::optional<std::vector<cv::Point2f>> findBoard(const cv::Mat& image, const BoardSpec& board, Detector detector) {
  cv::Mat gray;
  if (image.channels() == 3)
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  else
    gray = image;
  std::vector<cv::Point2f> corners;
  if (detector == Detector::Sector &&
      cv::findChessboardCornersSB(gray, board.inner, corners, cv::CALIB_CB_NORMALIZE_IMAGE) &&
      static_cast<int>(corners.size()) == board.inner.area())
    return corners;
  corners.clear();
  if (!cv::findChessboardCorners(gray, board.inner, corners,
                                 cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE) ||
      static_cast<int>(corners.size()) != board.inner.area())
    return std::nullopt;
  cv::cornerSubPix(gray, corners, cv::Size(11, 11), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 30, 0.01));
  return corners;
}

void alignCornerOrder(const std::vector<cv::Point2f>& left, std::vector<cv::Point2f>& right) {
  if (left.size() < 2 || right.size() != left.size()) return;
  const cv::Point2f dl = left.back() - left.front();
  const cv::Point2f dr = right.back() - right.front();
  if (dl.dot(dr) < 0) std::reverse(right.begin(), right.end());
}

}  // namespace saccade::calib
