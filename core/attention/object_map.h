// The object map of sec. 3.1: the saliency map scaled to 0..255, cut into configured bands, whose
// connected regions are the fixation candidates, with inhibition of return. ObjectMap is
// thread-bound (it keeps the current view's inhibition mask and scratch buffers).
#pragma once

#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

#include "attention/params.h"
#include "saliency/saliency.h"

namespace saccade::attention {

// One connected region of a band. Map coordinates are saliency-map pixels (pixel centres at
// integers); input coordinates are pixels of the image the saliency was computed on.
struct Candidate {
  int id = 0;                // 1-based rank in the list it was returned in (descending saliency)
  int band = 0;              // index into AttentionParams::bands
  cv::Rect bbox;             // map coordinates
  cv::Mat mask;              // CV_8U, map size, 255 inside the region
  int area = 0;              // map pixels
  double peak = 0;           // highest scaled saliency (0..255) in the region
  double mean = 0;           // mean scaled saliency in the region
  cv::Point peak_location;   // map coordinates of the peak
  cv::Point2d centroid;      // map coordinates
  cv::Rect2d bbox_input;     // input coordinates, clipped to the image
  cv::Point2d centroid_input;
  cv::Point2d peak_input;
  double area_input = 0;     // input pixels
};

// Map pixel centre -> input pixel coordinates (the centre of the input block it covers).
cv::Point2d mapToInput(cv::Point2d map_px, double scale_x, double scale_y);
// Input pixel coordinates -> map pixel coordinates (inverse of mapToInput).
cv::Point2d inputToMap(cv::Point2d input_px, double scale_x, double scale_y);

// World-direction inhibition across robot rotations, implemented by the search: a candidate whose
// direction (candidate.centroid_input, seen through the current pose) was already fixated in an
// earlier view is not offered. Called on the ObjectMap's thread.
class InhibitionHook {
 public:
  virtual ~InhibitionHook() = default;
  virtual bool isInhibited(const Candidate& candidate) const = 0;
};

class ObjectMap {
 public:
  // params must have passed validate().
  explicit ObjectMap(AttentionParams params = {});

  // Takes a (re-)computed saliency map. Inhibition is kept when the map keeps its size, so
  // re-combination with new weights (saliency::recombine) offers no fixated region again; a
  // different size (another camera mode) clears it.
  void setSaliency(const saliency::SaliencyMaps& maps);
  // The same from a bare saliency map (CV_32F, >= 0) and the input size it was computed on.
  void setSaliency(const cv::Mat& saliency, cv::Size input_size);

  // Candidates of one band, at most max_candidates, not inhibited, ids 1..n by descending peak.
  std::vector<Candidate> candidates(int band) const;
  // Every band in order (band 0 first), ids continuing across bands: the order of offer.
  std::vector<Candidate> allCandidates() const;

  // Inhibition of return: the region (grown by inhibition_radius) is never offered again in this
  // view, in any band, nor after re-combination. Call it for every fixation, target or not.
  void markFixated(const Candidate& candidate);
  // A new view (new frame after a rotation): forget the map-coordinate inhibition.
  void clearInhibition();
  // Not owned; nullptr removes it.
  void setInhibitionHook(const InhibitionHook* hook) { hook_ = hook; }

  int numBands() const { return static_cast<int>(params_.bands.size()); }
  const AttentionParams& params() const { return params_; }
  // The 0..255 map (CV_32F) and the current inhibition mask (CV_8U, 255 = inhibited).
  const cv::Mat& scaled() const { return scaled_; }
  const cv::Mat& inhibition() const { return inhibited_; }

 private:
  void appendBand(int band, std::vector<Candidate>& out) const;

  AttentionParams params_;
  cv::Mat scaled_;       // CV_32F, 0..255
  cv::Mat local_max_;    // CV_8U, 255 where a pixel is >= its 8 neighbours and > 0
  cv::Mat inhibited_;    // CV_8U
  cv::Mat kernel_;       // dilation kernel for markFixated
  cv::Size input_size_;
  double scale_x_ = 1, scale_y_ = 1;
  const InhibitionHook* hook_ = nullptr;
  // Scratch reused across calls (candidates() is logically const).
  mutable cv::Mat binary_, labels_, stats_, centroids_;
};

}  // namespace saccade::attention
