#include "verify/perturb.h"

#include <algorithm>

#include <opencv2/imgproc.hpp>

namespace saccade::verify {

cv::Mat scaleBrightness(const cv::Mat& img, double factor) {
  cv::Mat out;
  img.convertTo(out, -1, factor, 0.0);
  return out;
}

cv::Mat addGaussianNoise(const cv::Mat& img, double sigma, unsigned seed) {
  cv::Mat noise(img.size(), CV_MAKETYPE(CV_32F, img.channels()));
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, sigma);
  cv::Mat f;
  img.convertTo(f, noise.type());
  f += noise;
  cv::Mat out;
  f.convertTo(out, img.type());  // rounds and saturates
  return out;
}

cv::Mat rotateAboutCentre(const cv::Mat& img, double degrees) {
  const cv::Point2f c(static_cast<float>(img.cols - 1) * 0.5f, static_cast<float>(img.rows - 1) * 0.5f);
  const cv::Mat r = cv::getRotationMatrix2D(c, degrees, 1.0);
  cv::Mat out;
  cv::warpAffine(img, out, r, img.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
  return out;
}

cv::Mat motionBlur(const cv::Mat& img, int length_px) {
  const cv::Mat k = cv::Mat::ones(1, std::max(1, length_px), CV_32F) / static_cast<float>(std::max(1, length_px));
  cv::Mat out;
  cv::filter2D(img, out, -1, k, cv::Point(-1, -1), 0.0, cv::BORDER_REFLECT);
  return out;
}

cv::Mat uniformNoiseImage(cv::Size size, int type, unsigned seed) {
  cv::Mat out(size, type);
  cv::RNG rng(seed);
  rng.fill(out, cv::RNG::UNIFORM, 0, 256);
  return out;
}

cv::Mat placeInto(const cv::Mat& img, cv::Size size) {
  const double s = std::min(static_cast<double>(size.width) / img.cols, static_cast<double>(size.height) / img.rows);
  cv::Mat scaled;
  cv::resize(img, scaled, cv::Size(), s, s, s > 1.0 ? cv::INTER_LINEAR : cv::INTER_AREA);
  scaled = scaled(cv::Rect(0, 0, std::min(scaled.cols, size.width), std::min(scaled.rows, size.height)));
  cv::Mat out(size, img.type(), cv::Scalar::all(0));
  scaled.copyTo(
      out(cv::Rect((size.width - scaled.cols) / 2, (size.height - scaled.rows) / 2, scaled.cols, scaled.rows)));
  return out;
}

std::vector<Variant> robustnessVariants(const cv::Mat& img, unsigned seed) {
  return {{"original", img},
          {"bright0.5", scaleBrightness(img, 0.5)},
          {"bright1.5", scaleBrightness(img, 1.5)},
          {"noise8", addGaussianNoise(img, 8.0, seed)},
          {"rot20", rotateAboutCentre(img, 20.0)},
          {"blur5", motionBlur(img, 5)}};
}

}  // namespace saccade::verify
