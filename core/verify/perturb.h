// Image perturbations for the verifier's robustness checks (unit tests and `perf verify`):
// brightness, sensor noise, rotation, motion blur, and the placement of a frame into the
// telephoto size. Reentrant (pure functions; noise takes its seed).
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace saccade::verify {

cv::Mat scaleBrightness(const cv::Mat& img, double factor);  // saturating
cv::Mat addGaussianNoise(const cv::Mat& img, double sigma, unsigned seed);
cv::Mat rotateAboutCentre(const cv::Mat& img, double degrees);      // same size, black fill
cv::Mat motionBlur(const cv::Mat& img, int length_px);              // horizontal box kernel
cv::Mat uniformNoiseImage(cv::Size size, int type, unsigned seed);  // a frame with no object
// Scales img by the largest factor that fits size (keeping its aspect) and centres it on black.
cv::Mat placeInto(const cv::Mat& img, cv::Size size);

struct Variant {
  std::string name;  // "original", "bright0.5", "bright1.5", "noise8", "rot20", "blur5"
  cv::Mat image;
};
// The robustness set of issue 4: the image itself and its five perturbations.
std::vector<Variant> robustnessVariants(const cv::Mat& img, unsigned seed = 1);

}  // namespace saccade::verify
