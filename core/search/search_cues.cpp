// The search's appearance cues (docs/model.md, "Appearance cues"): the sample's and the verified
// targets' exemplars' template scores, their strongest unexplained peak, and candidates made of it.
#include <algorithm>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "attention/object_map.h"
#include "search/search_impl.h"
#include "verify/appearance.h"

namespace saccade::search {

// ---- Appearance cues ----
// The widths an exemplar is matched at, around its own.
std::vector<double> SearchMachine::Impl::exemplarWidths(const Exemplar& e) const {
  const double w = e.grey.cols;
  return verify::widthsBetween(w / params.exemplar_range, w * params.exemplar_range, 1.12);
}

void SearchMachine::Impl::addExemplar(const Exemplar& e, cv::Mat& into) const {
  if (left_grey.empty() || left_grey.type() != CV_8UC1) return;
  const cv::Mat score = verify::templateScoreMap(left_grey, e.grey, exemplarWidths(e), into.size());
  if (score.empty()) return;
  // Scaled so that exemplar_min counts as cue_min: one threshold for both cues.
  cv::max(into, score * (params.cue_min / params.exemplar_min), into);
}

// The cue map now: appearance and exemplar scores where nothing was fixated (0..).
cv::Mat SearchMachine::Impl::cueMap() const {
  cv::Mat c = cv::Mat::zeros(maps->saliency.size(), CV_32F);
  if (!appearance.empty()) cv::max(c, appearance, c);
  if (!exemplar.empty()) cv::max(c, exemplar, c);
  if (object_map.inhibition().size() == c.size()) c.setTo(0, object_map.inhibition());
  return c;
}

// The strongest cue of at least cue_min not inhibited in world directions; 0 when none. With
// at: its map cell.
double SearchMachine::Impl::bestCue(cv::Point* at) {
  if (!maps) return 0;
  cv::Mat c = cueMap();
  for (int guard = 0; guard < 64; ++guard) {
    double v = 0;
    cv::Point p;
    cv::minMaxLoc(c, nullptr, &v, nullptr, &p);
    if (!(v >= params.cue_min)) return 0;
    const cv::Point2d px = attention::mapToInput(p, maps->scaleX(), maps->scaleY());
    if (!inhibitedAt(px, heading)) {
      if (at) *at = p;
      return v;
    }
    clearCue(c, p, 1);
  }
  return 0;
}

void SearchMachine::Impl::clearCue(cv::Mat& c, cv::Point p, int r) {
  c(cv::Rect(p.x - r, p.y - r, 2 * r + 1, 2 * r + 1) & cv::Rect({0, 0}, c.size())).setTo(0);
}

// A candidate made from a cue peak: a box of the target's likely size around it.
attention::Candidate SearchMachine::Impl::cueCandidate(cv::Point p, double value) const {
  attention::Candidate c;
  const cv::Size ms = maps->saliency.size();
  c.band = -1;
  c.bbox = cv::Rect(p.x - 1, p.y - 1, 3, 3) & cv::Rect({0, 0}, ms);
  c.mask = cv::Mat::zeros(ms, CV_8U);
  c.mask(c.bbox).setTo(255);
  c.area = c.bbox.area();
  c.peak = c.mean = std::min(255.0, 255.0 * value);
  c.peak_location = p;
  c.centroid = p;
  c.peak_input = c.centroid_input = attention::mapToInput(p, maps->scaleX(), maps->scaleY());
  c.bbox_input = cv::Rect2d(c.bbox.x * maps->scaleX(), c.bbox.y * maps->scaleY(), c.bbox.width * maps->scaleX(),
                            c.bbox.height * maps->scaleY());
  c.area_input = c.bbox_input.area();
  return c;
}

// After a fixation: its region explains the cues there.
void SearchMachine::Impl::clearCuesAround(const attention::Candidate& c) {
  cv::Mat grown;
  cv::dilate(c.mask, grown, cv::Mat());
  for (cv::Mat* m : {&appearance, &exemplar}) {
    if (!m->empty() && m->size() == grown.size()) m->setTo(0, grown);
  }
}

// A verified target's wide-image crop becomes an exemplar: matched on this view now, and on
// every other view seen so far to tell the cue pass where to look.
void SearchMachine::Impl::takeExemplar(const std::vector<cv::Point2f>& poly) {
  if (!useCues() || poly.size() != 4 || left_grey.empty() || !maps) return;
  const cv::Rect box = cv::boundingRect(poly) & cv::Rect({0, 0}, left_grey.size());
  if (box.width < 8 || box.height < 8 || box.width > left_grey.cols / 2 || box.height > left_grey.rows / 2) return;
  Exemplar e{left_grey(box).clone()};
  exemplars.push_back(e);
  ++stats.exemplars;
  if (exemplar.empty()) exemplar = cv::Mat::zeros(maps->saliency.size(), CV_32F);
  addExemplar(e, exemplar);
  // Other views: their best exemplar peak outside what was fixated there, for the cue pass.
  for (std::size_t v = 0; v < view_grey.size(); ++v) {
    if (static_cast<int>(v) == view || view_grey[v].empty()) continue;
    const cv::Mat score = verify::templateScoreMap(view_grey[v], e.grey, exemplarWidths(e), maps->saliency.size());
    if (score.empty()) continue;
    cv::Mat c = score * (params.cue_min / params.exemplar_min);
    for (int guard = 0; guard < 64; ++guard) {
      double val = 0;
      cv::Point p;
      cv::minMaxLoc(c, nullptr, &val, nullptr, &p);
      if (!(val >= params.cue_min)) break;
      if (!inhibitedAt(attention::mapToInput(p, maps->scaleX(), maps->scaleY()), request.views[v])) {
        cue_left[v] = std::max(cue_left[v], val);
        break;
      }
      clearCue(c, p, 1);
    }
  }
}

}  // namespace saccade::search
