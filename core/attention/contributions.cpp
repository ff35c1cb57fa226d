#include "attention/contributions.h"

#include <algorithm>
#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "attention/object_map.h"

namespace saccade::attention {

using saliency::Group;
using saliency::groupRange;
using saliency::kNumGroups;
using saliency::kNumWeights;

std::string toString(RegionError e) {
  switch (e) {
    case RegionError::NoMaps:
      return "saliency maps missing or of different sizes";
    case RegionError::WrongMask:
      return "region mask has the wrong size or type";
    case RegionError::TooFewPoints:
      return "region polygon has fewer than 3 vertices";
    case RegionError::Empty:
      return "region covers no part of the saliency map";
  }
  return "unknown region error";
}

namespace {

constexpr int kSubRows = 4;  // polygon rasterisation: sampled rows per map pixel

// Share of each map pixel of roi inside the polygon (continuous map coordinates, a pixel spans
// [x, x + 1)), even-odd rule: kSubRows scan lines per pixel row, exact overlap along each line.
cv::Mat polygonCoverage(const std::vector<cv::Point2d>& poly, cv::Rect roi) {
  cv::Mat cov = cv::Mat::zeros(roi.size(), CV_32F);
  std::vector<double> xs;
  const std::size_t n = poly.size();
  for (int r = 0; r < roi.height * kSubRows; ++r) {
    const double yc = roi.y + (r + 0.5) / kSubRows;
    xs.clear();
    for (std::size_t i = 0; i < n; ++i) {
      const cv::Point2d& p = poly[i];
      const cv::Point2d& q = poly[(i + 1) % n];
      if ((p.y <= yc) != (q.y <= yc)) xs.push_back(p.x + (yc - p.y) * (q.x - p.x) / (q.y - p.y));
    }
    std::sort(xs.begin(), xs.end());
    float* row = cov.ptr<float>(r / kSubRows);
    for (std::size_t j = 0; j + 1 < xs.size(); j += 2) {
      const double a = std::max(xs[j], static_cast<double>(roi.x));
      const double b = std::min(xs[j + 1], static_cast<double>(roi.x + roi.width));
      for (int x = static_cast<int>(std::floor(a)); x < b; ++x) {
        const double overlap = std::min(b, x + 1.0) - std::max(a, static_cast<double>(x));
        if (overlap > 0) row[x - roi.x] += static_cast<float>(overlap / kSubRows);
      }
    }
  }
  return cov;
}

bool mapsUsable(const saliency::SaliencyMaps& maps) {
  if (maps.saliency.empty()) return false;
  for (int i = 0; i < kNumWeights; ++i) {
    const cv::Mat& m = maps.map(i);
    if (m.size() != maps.saliency.size() || m.type() != CV_32FC1) return false;
  }
  return true;
}

// V_i for every map over roi, weighted by coverage (CV_32F, roi size).
Result<Contributions, RegionError> fromRoiCoverage(const saliency::SaliencyMaps& maps, cv::Rect roi,
                                                   const cv::Mat& coverage, CmMeasurement cm) {
  const double total = cv::sum(coverage)[0];
  if (!(total > 0)) return Result<Contributions, RegionError>::failure(RegionError::Empty);
  Contributions k;
  k.coverage = total;
  for (int i = saliency::kNumConspicuity; i < kNumWeights; ++i) {
    k.v[static_cast<std::size_t>(i)] = maps.map(i)(roi).dot(coverage) / total;
  }
  if (cm == CmMeasurement::AsGiven) {
    for (int i = 0; i < saliency::kNumConspicuity; ++i) {
      k.v[static_cast<std::size_t>(i)] = maps.map(i)(roi).dot(coverage) / total;
    }
  } else {
    // Eq. 3 and eq. 5 for the FM groups first; then the CMs those FM weights make (eq. 1), shared
    // feature maps and fresh CM buffers so that the caller's maps stay untouched.
    normaliseContributions(k);
    saliency::Weights tuned;
    for (int g = 1; g < kNumGroups; ++g) {
      const auto range = groupRange(static_cast<Group>(g));
      for (int i = range.begin; i < range.begin + range.size; ++i)
        tuned[i] = range.size * k.c[static_cast<std::size_t>(i)];
    }
    saliency::SaliencyMaps retuned;
    retuned.input_size = maps.input_size;
    retuned.output_level = maps.output_level;
    retuned.feature = maps.feature;  // headers only: recombine reads the FMs, writes the CMs
    retuned.joint_orientation = maps.joint_orientation;
    saliency::recombine(retuned, tuned);
    for (int i = 0; i < saliency::kNumConspicuity; ++i) {
      k.v[static_cast<std::size_t>(i)] = retuned.conspicuity[static_cast<std::size_t>(i)](roi).dot(coverage) / total;
    }
  }
  normaliseContributions(k);
  return k;
}

}  // namespace

void normaliseContributions(Contributions& k) {
  for (int g = 0; g < kNumGroups; ++g) {
    const auto range = groupRange(static_cast<Group>(g));
    double sum = 0;
    for (int i = range.begin; i < range.begin + range.size; ++i) {
      sum += std::max(0.0, k.v[static_cast<std::size_t>(i)]);
    }
    const bool informative = sum > 0 && std::isfinite(sum);
    k.informative[static_cast<std::size_t>(g)] = informative;
    for (int i = range.begin; i < range.begin + range.size; ++i) {
      const auto ii = static_cast<std::size_t>(i);
      // Eqs. 2 and 3: a map's share of its group's total. A group without evidence keeps the
      // bottom-up share 1/n, so eq. 5 gives it all ones.
      k.c[ii] = informative ? std::max(0.0, k.v[ii]) / sum : 1.0 / range.size;
    }
  }
}

Result<Contributions, RegionError> contributionsFromCoverage(const saliency::SaliencyMaps& maps,
                                                             const cv::Mat& coverage, CmMeasurement cm) {
  using R = Result<Contributions, RegionError>;
  if (!mapsUsable(maps)) return R::failure(RegionError::NoMaps);
  if (coverage.size() != maps.saliency.size() || coverage.channels() != 1 ||
      (coverage.depth() != CV_32F && coverage.depth() != CV_8U)) {
    return R::failure(RegionError::WrongMask);
  }
  cv::Mat cov;
  if (coverage.depth() == CV_8U) {
    cv::Mat nz;
    cv::compare(coverage, 0, nz, cv::CMP_GT);
    nz.convertTo(cov, CV_32F, 1.0 / 255.0);
  } else {
    cov = coverage;
  }
  cv::Mat nz;
  cv::compare(cov, 0, nz, cv::CMP_GT);
  const cv::Rect roi = cv::boundingRect(nz);
  if (roi.area() == 0) return R::failure(RegionError::Empty);
  return fromRoiCoverage(maps, roi, cov(roi), cm);
}

Result<Contributions, RegionError> contributionsFromMask(const saliency::SaliencyMaps& maps, const cv::Mat& input_mask,
                                                         CmMeasurement cm) {
  using R = Result<Contributions, RegionError>;
  if (!mapsUsable(maps)) return R::failure(RegionError::NoMaps);
  if (input_mask.size() != maps.input_size || input_mask.type() != CV_8UC1) {
    return R::failure(RegionError::WrongMask);
  }
  cv::Mat inside, insidef, cov;
  cv::compare(input_mask, 0, inside, cv::CMP_GT);
  inside.convertTo(insidef, CV_32F, 1.0 / 255.0);
  // INTER_AREA from input size to map size is the exact share of each map pixel's input block.
  cv::resize(insidef, cov, maps.saliency.size(), 0, 0, cv::INTER_AREA);
  return contributionsFromCoverage(maps, cov, cm);
}

Result<Contributions, RegionError> contributionsFromPolygon(const saliency::SaliencyMaps& maps,
                                                            std::span<const cv::Point2f> polygon, CmMeasurement cm) {
  using R = Result<Contributions, RegionError>;
  if (!mapsUsable(maps)) return R::failure(RegionError::NoMaps);
  if (polygon.size() < 3) return R::failure(RegionError::TooFewPoints);
  const double sx = maps.scaleX();
  const double sy = maps.scaleY();
  // Input pixel-centre coordinates -> continuous map coordinates (a map pixel spans [x, x+1)).
  std::vector<cv::Point2d> m(polygon.size());
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    if (!std::isfinite(polygon[i].x) || !std::isfinite(polygon[i].y)) return R::failure(RegionError::Empty);
    m[i] = {(polygon[i].x + 0.5) / sx, (polygon[i].y + 0.5) / sy};
    x0 = std::min(x0, m[i].x), y0 = std::min(y0, m[i].y);
    x1 = std::max(x1, m[i].x), y1 = std::max(y1, m[i].y);
  }
  const cv::Rect map_rect({0, 0}, maps.saliency.size());
  const cv::Rect roi = cv::Rect(cv::Point(static_cast<int>(std::floor(std::max(x0, -1.0))),
                                          static_cast<int>(std::floor(std::max(y0, -1.0)))),
                                cv::Point(static_cast<int>(std::ceil(std::min(x1, map_rect.width + 1.0))),
                                          static_cast<int>(std::ceil(std::min(y1, map_rect.height + 1.0))))) &
                       map_rect;
  if (roi.area() == 0) return R::failure(RegionError::Empty);
  const cv::Mat cov = polygonCoverage(m, roi);
  return fromRoiCoverage(maps, roi, cov, cm);
}

Result<Contributions, RegionError> contributionsFromCandidate(const saliency::SaliencyMaps& maps,
                                                              const Candidate& candidate, CmMeasurement cm) {
  return contributionsFromCoverage(maps, candidate.mask, cm);
}

}  // namespace saccade::attention
