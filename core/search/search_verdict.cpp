// The search's verdicts (search.h, search_impl.h): a verified or rejected fixation updates the
// inhibition, evidence, coverage and detections, and the strategy adapts the CM weights from the
// region's contributions (eqs. 2-10).
#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "attention/contributions.h"
#include "attention/object_map.h"
#include "attention/top_down.h"
#include "search/search_impl.h"

namespace saccade::search {

// The target outline in the wide left image: each telephoto quad corner's ray, at the fixated
// distance, projected into the left camera.
std::vector<cv::Point2f> SearchMachine::Impl::quadInWide(const std::array<cv::Point2f, 4>& quad) const {
  std::vector<cv::Point2f> poly;
  const double dist = current.distance_m.value_or(params.default_distance_m);
  const geometry::Pose tele = kin.forward(current.pan_tilt);
  const geometry::Pose left_inv = rig.left_in_head.inverse();
  for (const auto& q : quad) {
    const Eigen::Vector3d ray = tele.linear() * kin.telephoto.pixelToRay({q.x, q.y}).normalized();
    const Eigen::Vector3d p = tele.translation() + ray * dist;
    if (auto px = rig.intrinsics.project(left_inv * p)) {
      poly.emplace_back(static_cast<float>(px->x()), static_cast<float>(px->y()));
    }
  }
  return poly;
}

// A near miss: the telephoto turns to centre the outline, whose box is then verified with affine
// simulation (docs/model.md, "Second look"). The first look's frame counts as seen.
bool SearchMachine::Impl::secondLook(const VerdictReady& v, std::vector<Action>& out) {
  const cv::Point2f centre = (v.quad[0] + v.quad[1] + v.quad[2] + v.quad[3]) * 0.25f;
  const cv::Rect2f box = cv::boundingRect(std::vector<cv::Point2f>(v.quad.begin(), v.quad.end()));
  const geometry::Intrinsics& t = kin.telephoto;
  if (!(std::isfinite(centre.x) && std::isfinite(centre.y)) || box.width < 4 || box.height < 4) return false;
  const double dist = current.distance_m.value_or(params.default_distance_m);
  const geometry::Pose tele = kin.forward(current.pan_tilt);
  const Eigen::Vector3d ray = tele.linear() * t.pixelToRay({centre.x, centre.y}).normalized();
  const Eigen::Vector3d p = tele.translation() + ray * dist;
  geometry::PanTilt pt;
  if (auto ik = kin.inverse(p)) {
    pt = kin.clamp(*ik);
  } else {
    pt = kin.clamp(kin.inverseDirection(p));
  }
  coverage.markFixation(current.pan_tilt, heading, dist);
  // Once centred, the outline's box lies about the frame's centre (the frame when larger).
  const int w = static_cast<int>(std::min<double>(box.width, t.width));
  const int h = static_cast<int>(std::min<double>(box.height, t.height));
  second_look_hint = cv::Rect(static_cast<int>(t.cx - w / 2.0), static_cast<int>(t.cy - h / 2.0), w, h) &
                     cv::Rect(0, 0, t.width, t.height);
  if (second_look_hint->area() >= t.width * t.height * 0.9) second_look_hint.reset();
  second_look_pending = true;
  first_look_inliers = v.inliers;
  aim_point = p;
  ++stats.second_looks;
  setState(State::Saccading, out);
  out.emplace_back(MovePtu{pt, params.stabilisation_s});
  return true;
}

void SearchMachine::Impl::verdict(const VerdictReady& v, std::vector<Action>& out) {
  stats.sift_runs += v.attempts;
  stats.compute_s += v.compute_ms / 1000.0;
  if (second_look_pending) {
    second_look_pending = false;
    current.second_look = true;
    current.first_inliers = first_look_inliers;
  } else if (!v.is_target && v.near_miss && params.second_look && secondLook(v, out)) {
    return;
  }
  ++stats.fixations;
  current.is_target = v.is_target;
  current.inliers = v.inliers;
  current.attempts = v.attempts;
  if (v.is_target) current.quad = v.quad;
  if (have_candidate) {
    object_map.markFixated(candidate);
    clearCuesAround(candidate);
  }
  world_ior.push_back({current.direction, params.ior_radius_deg});
  coverage.markFixation(current.pan_tilt, heading, current.distance_m.value_or(params.default_distance_m));
  bool evidence_changed = false;
  if (!evidence.empty() && have_candidate) {
    evidence.setTo(0, candidate.mask);
    evidence_changed = true;
  }
  if (!evidence.empty() && v.is_target) {
    // The votes the target explains: its outline in the wide image, grown by a map cell.
    const std::vector<cv::Point2f> poly = quadInWide(v.quad);
    if (poly.size() == 4 && maps) {
      std::vector<cv::Point> cells;
      for (const auto& q : poly) {
        const cv::Point2d m = attention::inputToMap(q, maps->scaleX(), maps->scaleY());
        cells.emplace_back(static_cast<int>(std::lround(m.x)), static_cast<int>(std::lround(m.y)));
      }
      cv::Mat footprint = cv::Mat::zeros(evidence.size(), CV_8U);
      cv::fillConvexPoly(footprint, cells, cv::Scalar(255));
      cv::dilate(footprint, footprint, cv::Mat());
      evidence.setTo(0, footprint);
      evidence_changed = true;
    }
  }
  if (evidence_changed && maps) updateObjectMap();

  std::optional<Detection> detection;
  if (v.is_target) {
    cv::Point2f centre(0, 0);
    for (const auto& q : v.quad) centre += q * 0.25f;
    const geometry::AzEl dir =
        geometry::worldDirectionOfTelephotoPixel(kin, current.pan_tilt, {centre.x, centre.y}, heading);
    for (const auto& d : detections) {
      if (geometry::angularDistanceDeg(d.direction, dir) < params.same_target_deg) current.duplicate = true;
    }
    if (!current.duplicate) {
      Detection d;
      d.fixation = current.number;
      d.direction = dir;
      d.heading_deg = heading;
      d.pan_tilt = current.pan_tilt;
      d.inliers = v.inliers;
      d.quad = v.quad;
      detections.push_back(d);
      detection = d;
      takeExemplar(quadInWide(v.quad));
      // The whole target is inhibited, not just the fixated spot.
      world_ior.push_back({dir, std::max(params.ior_radius_deg, params.same_target_deg)});
      ++stats.found;
    } else {
      ++stats.duplicates;
    }
  }
  fixations.push_back(current);
  {
    Notice n;
    n.kind = Notice::Kind::Fixation;
    n.state = state;
    n.fixation = current;
    out.emplace_back(std::move(n));
  }
  if (detection) {
    Notice n;
    n.kind = Notice::Kind::Detection;
    n.state = state;
    n.fixation = current;
    n.detection = detection;
    out.emplace_back(std::move(n));
  }
  if (stats.found >= request.count) {
    finish(EndReason::AllFound, out);
    return;
  }
  if (!attention::usesSaliency(request.strategy)) {
    nextTile(out);
    return;
  }
  if (detection) {
    found_in_pass = true;
    adapt(true, v, out);
    // Continue with the new candidates, from the top band (the target itself is inhibited).
    band = 0;
    in_band = 0;
  } else if (!v.is_target && have_candidate && attention::learnsFromDistractors(request.strategy)) {
    adapt(false, v, out);
  }
  nextCandidate(out);
}

// Eqs. 2-10: contributions of the verified region, the strategy's update, re-combination.
void SearchMachine::Impl::adapt(bool target, const VerdictReady& v, std::vector<Action>& out) {
  if (!maps || !attention::usesTopDown(request.strategy)) return;
  setState(State::Adapting, out);
  Result<attention::Contributions, attention::RegionError> k =
      Result<attention::Contributions, attention::RegionError>::failure(attention::RegionError::Empty);
  const attention::CmMeasurement cms = params.contributions_measured_cms
                                           ? attention::CmMeasurement::AsGiven
                                           : attention::CmMeasurement::TunedFeatureWeights;
  if (target && !params.contributions_from_box) {
    const std::vector<cv::Point2f> poly = quadInWide(v.quad);
    if (poly.size() == 4) k = attention::contributionsFromPolygon(*maps, poly, cms);
  }
  if (!k && have_candidate) {
    if (params.contributions_from_box) {
      cv::Mat box = cv::Mat::zeros(maps->saliency.size(), CV_8U);
      box(candidate.bbox & cv::Rect({0, 0}, box.size())).setTo(255);
      k = attention::contributionsFromCoverage(*maps, box, cms);
    } else {
      k = attention::contributionsFromCandidate(*maps, candidate, cms);
    }
  }
  if (!k) return;
  if (params.contrast_contributions) {
    for (int i = 0; i < saliency::kNumWeights; ++i) {
      const double mean = cv::mean(maps->map(i))[0];
      k.value().v[static_cast<std::size_t>(i)] = mean > 1e-9 ? k.value().v[static_cast<std::size_t>(i)] / mean : 0.0;
    }
    attention::normaliseContributions(k.value());
  }
  const bool changed = target ? top_down->onTarget(k.value()) : top_down->onDistractor(k.value());
  if (!changed) return;
  weights = top_down->weights();
  saliency::recombine(*maps, weights);
  updateObjectMap();  // same size: the inhibition of return is kept
  ++stats.recombinations;
  Notice n;
  n.kind = Notice::Kind::WeightsUpdated;
  n.state = state;
  n.message = "CM weights I " + std::to_string(weights[0]) + " C " + std::to_string(weights[1]) + " O " +
              std::to_string(weights[2]);
  out.emplace_back(std::move(n));
}

}  // namespace saccade::search
