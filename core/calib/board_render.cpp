#include "calib/board_render.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace saccade::calib {
namespace {

// Integral of the unit square wave (+1 on [0,1), -1 on [1,2), period 2): a triangle wave.
double squareWaveIntegral(double u) {
  const double m = u - 2.0 * std::floor(u / 2.0);
  return m <= 1.0 ? m : 2.0 - m;
}

// The square wave box-filtered over width w centred on u.
double filteredSquareWave(double u, double w) {
  if (w < 1e-6) return (u - 2.0 * std::floor(u / 2.0)) < 1.0 ? 1.0 : -1.0;
  return (squareWaveIntegral(u + 0.5 * w) - squareWaveIntegral(u - 0.5 * w)) / w;
}

}  // namespace

BoardRenderer::BoardRenderer(PinholeCamera camera) : camera_(std::move(camera)) {
  const int W = camera_.size.width, H = camera_.size.height;
  // Every pixel centre, undistorted to normalised image coordinates.
  std::vector<cv::Point2f> pix;
  pix.reserve(static_cast<std::size_t>(W) * H);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) pix.emplace_back(static_cast<float>(x), static_cast<float>(y));
  cv::undistortPoints(pix, rays_, camera_.K, camera_.D, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 50, 1e-10));
}

cv::Mat renderBoard(const PinholeCamera& camera, const BoardSpec& board, const cv::Matx33d& R, const cv::Vec3d& t,
                    const RenderOptions& options) {
  return BoardRenderer(camera).render(board, R, t, options);
}

cv::Mat BoardRenderer::render(const BoardSpec& board, const cv::Matx33d& R, const cv::Vec3d& t,
                              const RenderOptions& options) const {
  const int W = camera_.size.width, H = camera_.size.height;
  const std::vector<cv::Point2f>& norm = rays_;
  // The ray (x, y, 1) meets the board plane where s (x, y, 1) = R (u, v, 0) + t, i.e.
  // (u, v, 1) ~ Hinv (x, y, 1) with H = [r1 r2 t].
  const cv::Matx33d Hm(R(0, 0), R(0, 1), t[0], R(1, 0), R(1, 1), t[1], R(2, 0), R(2, 1), t[2]);
  const cv::Matx33d Hinv = Hm.inv();
  cv::Mat u(H, W, CV_64F), v(H, W, CV_64F), valid(H, W, CV_8U);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const cv::Point2f& n = norm[static_cast<std::size_t>(y) * W + x];
      const cv::Vec3d b = Hinv * cv::Vec3d(n.x, n.y, 1.0);
      // In front of the camera when the ray's depth s = 1 / b[2] (for H's scale) is positive.
      valid.at<std::uint8_t>(y, x) = b[2] > 0 ? 1 : 0;
      u.at<double>(y, x) = b[0] / b[2] / board.square;  // in squares; inner corners at integers
      v.at<double>(y, x) = b[1] / b[2] / board.square;
    }
  const double u_lo = -1, u_hi = board.inner.width, v_lo = -1, v_hi = board.inner.height;  // outer squares
  const double margin = 1;
  cv::Mat img(H, W, CV_32F);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const double uu = u.at<double>(y, x), vv = v.at<double>(y, x);
      const int xn = x + 1 < W ? x + 1 : x - 1, yn = y + 1 < H ? y + 1 : y - 1;
      const double wu = std::abs(u.at<double>(y, xn) - uu) + std::abs(u.at<double>(yn, x) - uu);
      const double wv = std::abs(v.at<double>(y, xn) - vv) + std::abs(v.at<double>(yn, x) - vv);
      float value = static_cast<float>(options.background);
      if (valid.at<std::uint8_t>(y, x)) {
        if (uu >= u_lo && uu <= u_hi && vv >= v_lo && vv <= v_hi) {
          // Square (i, j) with i = floor(u) is black when i + j is even; corner (0, 0) joins the
          // black square (0, 0) and the white (-1, 0).
          const double s = filteredSquareWave(uu, wu) * filteredSquareWave(vv, wv);  // +1 black
          value = static_cast<float>(20.0 + (235.0 - 20.0) * 0.5 * (1.0 - s));
        } else if (uu >= u_lo - margin && uu <= u_hi + margin && vv >= v_lo - margin && vv <= v_hi + margin) {
          value = 235.f;
        }
      }
      img.at<float>(y, x) = value;
    }
  if (options.blur_sigma_px > 0) cv::GaussianBlur(img, img, cv::Size(0, 0), options.blur_sigma_px);
  if (options.noise_sigma > 0) {
    cv::Mat noise(H, W, CV_32F);
    cv::RNG rng(options.seed);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, options.noise_sigma);
    img += noise;
  }
  cv::Mat out;
  img.convertTo(out, CV_8U);  // saturating
  return out;
}

std::vector<cv::Point2f> projectBoard(const PinholeCamera& camera, const BoardSpec& board, const cv::Matx33d& R,
                                      const cv::Vec3d& t) {
  cv::Vec3d rvec;
  cv::Rodrigues(R, rvec);
  std::vector<cv::Point2f> out;
  cv::projectPoints(boardPoints(board), rvec, t, camera.K, camera.D, out);
  return out;
}

}  // namespace saccade::calib
