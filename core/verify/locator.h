// Where in the wide-angle image the sample may be (beyond the paper, docs/model.md "Sample
// evidence"): SIFT features of the wide image matched against the sample's, each match voting for
// the place and size of the sample's centre (a Hough transform over position and scale). The
// result is a top-down evidence map that the search adds to the saliency map. A Locator is
// immutable after create(): locate() is const and may run on several threads at once.
#pragma once

#include <memory>
#include <string>

#include <opencv2/core.hpp>

#include "common/error.h"
#include "common/result.h"

namespace saccade::verify {

struct LocatorParams {
  double ratio = 0.8;                // Lowe's ratio test, against the best match elsewhere in the sample
  int max_sample_features = 0;       // strongest sample keypoints kept (0: all)
  int max_frame_features = 4000;     // strongest wide-image keypoints kept (0: all)
  double contrast_threshold = 0.03;  // SIFT's, on the contrast-stretched wide image
  // Plausible size of the sample in the wide image, as the width of its bounding box in pixels.
  double min_width_px = 12;
  double max_width_frac = 0.8;     // of the wide image's width
  double max_angle_deg = 30;       // in-plane rotation of a match vs the sample (objects upright)
  double scale_bin_octaves = 0.5;  // width of the Hough scale bins
  // The appearance cue (verify/appearance.h): the sample's normalised cross-correlation with the
  // wide image at widths from appearance_min_px to appearance_max_px, each appearance_ratio times
  // the previous. false: no appearance map.
  bool appearance = true;
  double appearance_min_px = 20;
  double appearance_max_px = 160;
  double appearance_ratio = 1.1;

  Status validate() const;  // Ok, or invalid_argument: "locate.<field>: <why>"
};

struct Evidence {
  cv::Mat votes;       // CV_32F, the requested size: the most votes of any one scale per cell
  cv::Mat appearance;  // CV_32F, the requested size: the sample's best NCC per cell, 0..1 (empty: off)
  int frame_keypoints = 0;
  int matches = 0;  // ratio-test matches of a plausible scale and rotation (the votes cast)
  double peak = 0;  // the largest value of votes
  double ms = 0;
};

class Locator {
 public:
  // Refuses an empty image, an unsupported type or one with fewer than 10 SIFT keypoints.
  static Result<Locator, std::string> create(const cv::Mat& sample, const LocatorParams& params = {});
  // Same, reading the sample from an image file.
  static Result<Locator, std::string> fromFile(const std::string& path, const LocatorParams& params = {});
  Locator(Locator&&) noexcept;
  Locator& operator=(Locator&&) noexcept;
  ~Locator();

  // frame: CV_8UC1 or CV_8UC3 (BGR). out_size: the evidence map's size (e.g. the saliency map's);
  // one cell covers frame.cols / out_size.width pixels. A vote is smoothed over about one cell.
  Evidence locate(const cv::Mat& frame, cv::Size out_size) const;

  int sampleFeatures() const;
  const LocatorParams& params() const;

 private:
  template <typename, typename>
  friend class saccade::Result;
  Locator();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace saccade::verify
