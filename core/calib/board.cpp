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

std::optional<std::vector<cv::Point2f>> findBoardLarge(const cv::Mat& image, const BoardSpec& board, int work_width) {
  if (image.cols <= work_width) return findBoard(image, board);
  cv::Mat gray;
  if (image.channels() == 3)
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  else
    gray = image;
  const double s = static_cast<double>(work_width) / gray.cols;
  cv::Mat small;
  cv::resize(gray, small, cv::Size(), s, s, cv::INTER_AREA);
  auto found = findBoard(small, board);
  if (!found) return std::nullopt;
  // Pixel centres: x_full = (x_small + 0.5) / s - 0.5.
  for (auto& p : *found) p = (p + cv::Point2f(0.5f, 0.5f)) * static_cast<float>(1.0 / s) - cv::Point2f(0.5f, 0.5f);
  double spacing = 1e9;
  const int w = board.inner.width;
  for (int i = 0; i + 1 < static_cast<int>(found->size()); ++i)
    if ((i + 1) % w != 0) spacing = std::min(spacing, static_cast<double>(cv::norm((*found)[i + 1] - (*found)[i])));
  const int half = std::clamp(static_cast<int>(spacing / 4), 2, 30);
  cv::cornerSubPix(gray, *found, cv::Size(half, half), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 40, 0.001));
  return found;
}

bool regularGrid(const std::vector<cv::Point2f>& c, const BoardSpec& board) {
  const int w = board.inner.width, h = board.inner.height;
  if (static_cast<int>(c.size()) != w * h) return false;
  std::vector<double> d;
  for (int r = 0; r < h; ++r)
    for (int k = 0; k < w; ++k) {
      const std::size_t i = static_cast<std::size_t>(r * w + k);
      if (k + 1 < w) d.push_back(cv::norm(c[i + 1] - c[i]));
      if (r + 1 < h) d.push_back(cv::norm(c[i + static_cast<std::size_t>(w)] - c[i]));
    }
  std::vector<double> sorted = d;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
  const double median = sorted[sorted.size() / 2];
  return median > 0 && *std::min_element(d.begin(), d.end()) > median / 3;
}

void alignCornerOrder(const std::vector<cv::Point2f>& left, std::vector<cv::Point2f>& right) {
  if (left.size() < 2 || right.size() != left.size()) return;
  const cv::Point2f dl = left.back() - left.front();
  const cv::Point2f dr = right.back() - right.front();
  if (dl.dot(dr) < 0) std::reverse(right.begin(), right.end());
}

namespace {
// Mean grey inside the quadrilateral of four corners, shrunk towards its centre.
double quadMean(const cv::Mat& gray, const cv::Point2f& a, const cv::Point2f& b, const cv::Point2f& c,
                const cv::Point2f& d) {
  const cv::Point2f m = 0.25f * (a + b + c + d);
  std::vector<cv::Point> poly;
  for (const cv::Point2f& q : {a, b, d, c}) poly.emplace_back(cv::Point(m + 0.5f * (q - m)));
  cv::Mat mask = cv::Mat::zeros(gray.size(), CV_8U);
  cv::fillConvexPoly(mask, poly, 255);
  if (cv::countNonZero(mask) == 0) return -1;
  return cv::mean(gray, mask)[0];
}
}  // namespace

bool orientToBoard(const cv::Mat& image, const BoardSpec& board, std::vector<cv::Point2f>& corners) {
  const int w = board.inner.width;
  if (static_cast<int>(corners.size()) != board.inner.area() || w < 3 || board.inner.height < 2) return false;
  cv::Mat gray;
  if (image.channels() == 3)
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  else
    gray = image;
  const std::size_t W = static_cast<std::size_t>(w), H = static_cast<std::size_t>(board.inner.height);
  // A detector may also list the rows bottom to top (a mirror image of the board's order): seen
  // from the front, the row direction turns clockwise (image y down) into the column direction.
  const cv::Point2f along = corners[W - 1] - corners[0], down = corners[W * (H - 1)] - corners[0];
  if (along.x * down.y - along.y * down.x < 0)
    for (std::size_t r = 0; r < H / 2; ++r)
      std::swap_ranges(corners.begin() + static_cast<std::ptrdiff_t>(r * W),
                       corners.begin() + static_cast<std::ptrdiff_t>((r + 1) * W),
                       corners.begin() + static_cast<std::ptrdiff_t>((H - 1 - r) * W));
  const auto& q = corners;
  // The first square (black in the board's order) and its neighbour along the row (white).
  const double first = quadMean(gray, q[0], q[1], q[W], q[W + 1]);
  const double next = quadMean(gray, q[1], q[2], q[W + 1], q[W + 2]);
  if (first < 0 || next < 0 || std::abs(first - next) < 10) return false;
  if (first > next) std::reverse(corners.begin(), corners.end());
  return true;
}

cv::Mat drawBoard(const BoardSpec& board, int square_px) {
  const int cols = board.inner.width + 3, rows = board.inner.height + 3;  // + outer squares + margin
  cv::Mat img(rows * square_px, cols * square_px, CV_8UC1, cv::Scalar(255));
  // Square (i, j) of the board (i = 0 right of the first inner corner) is black when i + j is even.
  for (int j = -1; j <= board.inner.height - 1; ++j)
    for (int i = -1; i <= board.inner.width - 1; ++i)
      if (((i + j) % 2 + 2) % 2 == 0)
        img(cv::Rect((i + 2) * square_px, (j + 2) * square_px, square_px, square_px)).setTo(0);
  return img;
}

}  // namespace saccade::calib
