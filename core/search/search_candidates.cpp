// The search's candidates (search.h, search_impl.h): the object map with the sample evidence, the
// passes' choice of the next candidate, aiming the head at it (stereo distance, inverse
// kinematics), and the coverage pass's tiles ordered by the search's prior.
#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "attention/object_map.h"
#include "geometry/stereo_match.h"
#include "search/search_impl.h"

namespace saccade::search {

// The object map of the current maps: the saliency map, plus the evidence term when there is
// evidence (SearchParams::sample_evidence).
void SearchMachine::Impl::updateObjectMap() {
  if (evidence.empty()) {
    object_map.setSaliency(*maps);
    return;
  }
  double smax = 0;
  cv::minMaxLoc(maps->saliency, nullptr, &smax);
  const double t = params.evidence_weight;
  cv::Mat s_part, e_part;
  maps->saliency.convertTo(s_part, CV_32F, smax > 0 && std::isfinite(smax) ? (1.0 - t) / smax : 0.0);
  cv::min(evidence * (1.0 / params.evidence_full), 1.0, e_part);
  object_map.setSaliency(s_part + t * e_part, maps->input_size);
}

double SearchMachine::Impl::evidenceOf(const attention::Candidate& c) const {
  if (evidence.empty() || c.mask.size() != evidence.size()) return 0;
  double e = 0;
  cv::minMaxLoc(evidence, nullptr, &e, nullptr, nullptr, c.mask);
  return e;
}

// ---- Candidates ----
void SearchMachine::Impl::nextCandidate(std::vector<Action>& out) {
  if (endIfSpent(out)) return;
  switch (pass) {
    case Pass::Evidence:
    case Pass::WeakEvidence:
      // An evidence pass: the most salient candidate (of the combined map) with enough votes.
      for (const auto& c : object_map.allCandidates()) {
        if (evidenceOf(c) < gate() || !(evidenceOf(c) > 0)) continue;
        band = c.band;
        in_band = 0;
        aimAt(c, out);
        return;
      }
      passDone(out);
      return;
    case Pass::Cues: {
      cv::Point p;
      if (const double v = in_band < params.cue_per_view ? bestCue(&p) : 0.0; v > 0) {
        band = -1;
        ++stats.cue_fixations;
        aimAt(cueCandidate(p, v), out);
        return;
      }
      passDone(out);
      return;
    }
    case Pass::Coverage:
      nextTile(out);
      return;
    case Pass::Candidates:
      break;
  }
  const int max_per_band = params.attention.max_candidates > 0 ? params.attention.max_candidates : 1 << 30;
  while (true) {
    std::vector<attention::Candidate> cands;
    if (in_band < max_per_band) cands = object_map.candidates(band);
    if (cands.empty()) {
      // Sec. 3.1: a band that yielded no target hands over to the next, lower one; once a
      // target was found, the lower bands are less salient than it under the adapted weights.
      if (found_in_pass || band + 1 >= object_map.numBands() || !params.attention.lower_bands) {
        passDone(out);
        return;
      }
      ++band;
      in_band = 0;
      continue;
    }
    aimAt(cands.front(), out);
    return;
  }
}

void SearchMachine::Impl::aimAt(const attention::Candidate& c, std::vector<Action>& out) {
  candidate = c;
  have_candidate = true;
  ++in_band;
  // Aim at the region's most salient spot: a region can merge an object with a salient edge
  // beside it (its centroid then falls off the object), but its peak lies on what stood out.
  const Eigen::Vector2d px(c.peak_input.x, c.peak_input.y);
  std::optional<double> distance;
  Eigen::Vector3d p_head;
  if (!left_grey.empty() && !right_grey.empty()) {
    // Match a patch around the peak: the region's size, at most a telephoto field across.
    const double max_side = rig.intrinsics.fx * kin.telephoto.horizontalFovDeg() * M_PI / 180.0;
    const int w = static_cast<int>(std::clamp(c.bbox_input.width, 9.0, max_side));
    const int h = static_cast<int>(std::clamp(c.bbox_input.height, 9.0, max_side));
    const cv::Rect centred(static_cast<int>(px.x() - w / 2.0), static_cast<int>(px.y() - h / 2.0), w, h);
    auto match = geometry::matchDisparity(left_grey, right_grey, centred);
    if (match && match->ok) {
      if (auto p = geometry::triangulate(rig, px, match->disparity)) {
        p_head = *p;
        distance = p->norm();
      }
    }
  }
  if (!distance) {
    // No reliable disparity: point along the ray at the default distance.
    const Eigen::Vector3d ray = rig.left_in_head.linear() * rig.intrinsics.pixelToRay(px).normalized();
    p_head = rig.left_in_head.translation() + ray * params.default_distance_m;
  }
  aim_point = p_head;
  geometry::PanTilt pt;
  if (auto ik = kin.inverse(p_head)) {
    pt = kin.clamp(*ik);
  } else {
    pt = kin.clamp(kin.inverseDirection(p_head));
  }
  current = Fixation{};
  current.number = stats.fixations + 1;
  current.pass = pass;
  current.view = view;
  current.heading_deg = heading;
  current.band = band;
  current.rank = in_band;
  current.pan_tilt = pt;
  current.direction = geometry::worldDirectionOfPoint(p_head, heading);
  current.wide_px = c.peak_input;
  current.distance_m = distance;
  current.cm_weights = {weights[0], weights[1], weights[2]};
  setState(State::Saccading, out);
  out.emplace_back(MovePtu{pt, params.stabilisation_s});
}

// ---- The coverage pass (and B0T0K0): telephoto tiles over what was never seen ----
// The coverage prior of the current view: the strongest cue (sample evidence, appearance,
// exemplars) and, less, the saliency; what the view's fixations explained is cleared.
cv::Mat SearchMachine::Impl::priorMap() const {
  cv::Mat prior;
  if (!maps || maps->saliency.empty() || !attention::usesSaliency(request.strategy)) return prior;
  double smax = 0;
  cv::minMaxLoc(maps->saliency, nullptr, &smax);
  maps->saliency.convertTo(prior, CV_32F, smax > 0 && std::isfinite(smax) ? 0.25 / smax : 0.0);
  if (useCues()) prior += cueMap();
  if (!evidence.empty()) {
    cv::Mat e;
    cv::min(evidence * (1.0 / params.evidence_full), 1.0, e);
    prior += e;
  }
  // What a fixation already looked at is no reason to look near it again.
  if (object_map.inhibition().size() == prior.size()) prior.setTo(0, object_map.inhibition());
  return prior;
}

void SearchMachine::Impl::keepPrior() {
  cv::Mat p = priorMap();
  if (!p.empty()) view_prior[static_cast<std::size_t>(view)] = p;
}

// The plan of the coverage pass, made once when it begins: for every view, the tiles still worth
// a fixation. Within a view the likely tiles (a prior of at least half the view's best, from cue
// scores, sample evidence and saliency) go first, most likely first; the rest follow row by row,
// alternating direction (a short path for the pan-tilt unit), from the row of the last likely one.
void SearchMachine::Impl::planCoverage() {
  stats.tiles_planned = 0;
  const geometry::Pose left_inv = rig.left_in_head.inverse();
  const double half_az = kin.telephoto.horizontalFovDeg() * (1.0 - params.coverage.target_fraction) / 2;
  const double half_el = kin.telephoto.verticalFovDeg() * (1.0 - params.coverage.target_fraction) / 2;
  const double sy = 2 * half_el;
  for (std::size_t v = 0; v < request.views.size(); ++v) {
    std::vector<Tile> ts = coverage.needed(request.views[v]);
    const cv::Mat& prior = view_prior[v];
    double best = 0;
    if (!prior.empty()) {
      // Maps of the view's last visit: the saliency map's input is the wide image.
      const double kx = static_cast<double>(prior.cols) / rig.intrinsics.width;
      const double ky = static_cast<double>(prior.rows) / rig.intrinsics.height;
      for (auto& t : ts) {
        std::vector<cv::Point> corners;
        for (int k = 0; k < 4; ++k) {
          const Eigen::Vector3d d =
              geometry::directionFromAzEl(t.head_dir.azimuth_deg + ((k & 1) ? half_az : -half_az),
                                          t.head_dir.elevation_deg + ((k & 2) ? half_el : -half_el));
          if (auto px = rig.intrinsics.project(left_inv * (d * 100.0))) {
            corners.emplace_back(static_cast<int>(std::lround(px->x() * kx)),
                                 static_cast<int>(std::lround(px->y() * ky)));
          }
        }
        if (corners.empty()) continue;
        const cv::Rect box = (cv::boundingRect(corners) + cv::Size(1, 1)) & cv::Rect({0, 0}, prior.size());
        if (box.area() == 0) continue;
        cv::minMaxLoc(prior(box), nullptr, &t.prior);
        best = std::max(best, t.prior);
      }
    }
    std::vector<Tile> likely, rest;
    for (const auto& t : ts) (best > 0 && t.prior >= 0.5 * best ? likely : rest).push_back(t);
    std::stable_sort(likely.begin(), likely.end(), [](const Tile& a, const Tile& b) { return a.prior > b.prior; });
    // Rows from the top (raster order), each row reversed after the one before.
    auto row = [&](const Tile& t) { return static_cast<int>(std::lround(t.head_dir.elevation_deg / sy * 4)); };
    std::stable_sort(rest.begin(), rest.end(), [&](const Tile& a, const Tile& b) {
      if (row(a) != row(b)) return row(a) > row(b);
      return a.head_dir.azimuth_deg < b.head_dir.azimuth_deg;
    });
    std::vector<Tile> path = likely;
    bool reverse = false;
    for (std::size_t i = 0; i < rest.size();) {
      std::size_t j = i;
      while (j < rest.size() && std::abs(rest[j].head_dir.elevation_deg - rest[i].head_dir.elevation_deg) < sy / 4) ++j;
      if (reverse)
        std::reverse(rest.begin() + static_cast<std::ptrdiff_t>(i), rest.begin() + static_cast<std::ptrdiff_t>(j));
      path.insert(path.end(), rest.begin() + static_cast<std::ptrdiff_t>(i),
                  rest.begin() + static_cast<std::ptrdiff_t>(j));
      reverse = !reverse;
      i = j;
    }
    stats.tiles_planned += static_cast<int>(path.size());
    plan[v] = std::move(path);
  }
}

// The current view's planned tiles, in the plan's order.
void SearchMachine::Impl::buildTiles() {
  tiles = plan[static_cast<std::size_t>(view)];
  next_tile = 0;
}

void SearchMachine::Impl::nextTile(std::vector<Action>& out) {
  if (endIfSpent(out)) return;
  while (next_tile < tiles.size()) {
    Tile t = tiles[next_tile++];
    // Fixations since the list was made may have covered it.
    if (coverage.uncoveredShare(t.head_dir, heading) < params.coverage.min_new) continue;
    const Eigen::Vector3d dir = geometry::directionFromAzEl(t.head_dir.azimuth_deg, t.head_dir.elevation_deg);
    const geometry::PanTilt pt = coverage.aim(t.head_dir, params.default_distance_m);
    have_candidate = false;
    aim_point = dir * params.default_distance_m;
    current = Fixation{};
    current.number = stats.fixations + 1;
    current.pass = Pass::Coverage;
    current.view = view;
    current.heading_deg = heading;
    current.band = -1;
    current.rank = t.index;
    current.pan_tilt = pt;
    current.direction = geometry::worldDirectionOfPoint(dir, heading);
    if (auto px = rig.intrinsics.project(rig.left_in_head.inverse() * (dir * 100.0))) {
      current.wide_px = {px->x(), px->y()};
    }
    current.cm_weights = {weights[0], weights[1], weights[2]};
    ++stats.tiles;
    setState(State::Saccading, out);
    out.emplace_back(MovePtu{pt, params.stabilisation_s});
    return;
  }
  viewDone(out);
}

}  // namespace saccade::search
