// The search state machine; see search.h and docs/model.md ("Search").
#include "search/search.h"

#include <algorithm>
#include <cmath>
#include <deque>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "attention/contributions.h"
#include "attention/object_map.h"
#include "attention/top_down.h"
#include "common/overloaded.h"
#include "geometry/stereo_match.h"
#include "verify/appearance.h"

namespace saccade::search {

namespace {
constexpr double kRadToDeg = 180.0 / M_PI;
}  // namespace

const char* toString(State s) {
  switch (s) {
    case State::Idle:
      return "idle";
    case State::Predicting:
      return "predicting";
    case State::Saccading:
      return "saccading";
    case State::Stabilising:
      return "stabilising";
    case State::Verifying:
      return "verifying";
    case State::Adapting:
      return "adapting";
    case State::Rotating:
      return "rotating";
    case State::Paused:
      return "paused";
    case State::Done:
      return "done";
    case State::Fault:
      return "fault";
  }
  return "?";
}

const char* toString(EndReason r) {
  switch (r) {
    case EndReason::None:
      return "none";
    case EndReason::AllFound:
      return "all_found";
    case EndReason::ViewsExhausted:
      return "views_exhausted";
    case EndReason::RoomCovered:
      return "room_covered";
    case EndReason::BudgetSpent:
      return "budget_spent";
    case EndReason::Stopped:
      return "stopped";
    case EndReason::Fault:
      return "fault";
  }
  return "?";
}

const char* toString(Pass p) {
  switch (p) {
    case Pass::Evidence:
      return "evidence";
    case Pass::WeakEvidence:
      return "weak_evidence";
    case Pass::Cues:
      return "cues";
    case Pass::Candidates:
      return "candidates";
    case Pass::Coverage:
      return "coverage";
  }
  return "?";
}

const char* toString(Device d) {
  switch (d) {
    case Device::Cameras:
      return "cameras";
    case Device::Ptu:
      return "ptu";
    case Device::Verifier:
      return "verifier";
    case Device::Base:
      return "base";
  }
  return "?";
}

const char* toString(Notice::Kind k) {
  switch (k) {
    case Notice::Kind::StateChanged:
      return "state";
    case Notice::Kind::Fixation:
      return "fixation";
    case Notice::Kind::Verdict:
      return "verdict";
    case Notice::Kind::Detection:
      return "detection";
    case Notice::Kind::WeightsUpdated:
      return "weights";
    case Notice::Kind::ViewStarted:
      return "view";
    case Notice::Kind::Done:
      return "done";
    case Notice::Kind::Fault:
      return "fault";
  }
  return "?";
}

std::optional<std::string> SearchParams::validate(const std::string& prefix) const {
  if (auto e = attention.validate(prefix + ".attention")) return e;
  auto bad = [&](const char* field, const std::string& why) { return prefix + "." + field + ": " + why; };
  if (!(stabilisation_s >= 0 && stabilisation_s <= 60)) return bad("stabilisation_s", "must be in [0, 60] s");
  if (verify_attempts < 1 || verify_attempts > 100) return bad("verify_attempts", "must be in [1, 100]");
  if (max_fixations < 0) return bad("max_fixations", "must be >= 0 (0 = unlimited)");
  if (!(ior_radius_deg > 0 && ior_radius_deg <= 45)) return bad("ior_radius_deg", "must be in (0, 45]");
  if (!(same_target_deg > 0 && same_target_deg <= 45)) return bad("same_target_deg", "must be in (0, 45]");
  if (!(default_distance_m > 0.2 && default_distance_m <= 100))
    return bad("default_distance_m", "must be in (0.2, 100] m");
  if (!(evidence_weight >= 0 && evidence_weight < 1)) return bad("evidence_weight", "must be in [0, 1)");
  if (!(evidence_full > 0 && evidence_full <= 1000)) return bad("evidence_full", "must be in (0, 1000] votes");
  if (!(evidence_min >= 0 && evidence_min <= 1000)) return bad("evidence_min", "must be in [0, 1000] votes");
  if (!(evidence_weak >= 0 && evidence_weak <= evidence_min))
    return bad("evidence_weak", "must be in [0, evidence_min] votes");
  if (!(cue_min > 0 && cue_min <= 1)) return bad("cue_min", "must be in (0, 1]");
  if (cue_per_view < 1 || cue_per_view > 100) return bad("cue_per_view", "must be in [1, 100]");
  if (!(exemplar_min > 0 && exemplar_min <= 1)) return bad("exemplar_min", "must be in (0, 1]");
  if (!(exemplar_range >= 1 && exemplar_range <= 4)) return bad("exemplar_range", "must be in [1, 4]");
  if (!(max_modelled_s >= 0 && max_modelled_s <= 1e6)) return bad("max_modelled_s", "must be in [0, 1e6] s (0 = none)");
  if (auto e = coverage.validate(prefix + ".coverage")) return e;
  return std::nullopt;
}

struct SearchMachine::Impl : attention::InhibitionHook {
  SearchParams params;
  geometry::StereoRig rig;
  geometry::PanTiltKinematics kin;

  SearchRequest request;
  State state = State::Idle;
  State paused_from = State::Idle;
  std::deque<Event> held;  // completions that arrived while paused, replayed on resume
  EndReason end = EndReason::None;
  std::string last_fault;

  attention::ObjectMap object_map;
  std::unique_ptr<attention::TopDown> top_down;
  saliency::Weights weights;
  std::shared_ptr<saliency::SaliencyMaps> maps;
  cv::Mat left_grey, right_grey;
  double heading = 0;
  // The current view's sample evidence (votes, map size; empty: none) and the candidates' ground
  // for the first pass's gate. Votes explained by a verified target or a fixated region are
  // cleared, so that they neither gate nor lift another candidate.
  cv::Mat evidence;
  // The current view's appearance cues (map size, 0..1): the sample's (MapsReady::appearance) and
  // the exemplars' (best NCC of any verified target's wide-image crop). Cleared where fixated.
  cv::Mat appearance, exemplar;
  struct Exemplar {
    cv::Mat grey;  // the verified target's crop of the left wide image (CV_8U)
  };
  std::vector<Exemplar> exemplars;
  std::vector<cv::Mat> view_grey;  // per view: the last left wide image seen there (for exemplars)
  std::vector<double> cue_left;    // per view: the strongest cue no fixation explained yet

  // The passes of this search, in order (Pass), and where we are.
  std::vector<Pass> passes;
  std::size_t pass_index = 0;
  Pass pass = Pass::Candidates;
  std::vector<int> order;  // view indices of this pass, in visiting order
  std::size_t order_pos = 0;
  std::vector<double> leftover;  // per view: the most votes left unexplained when it was last done
  bool coverage_done = false;    // the coverage pass visited every view it had to

  int view = 0;
  int band = 0;
  int in_band = 0;             // fixations made in the current band (at most max_per_band)
  bool found_in_pass = false;  // a target was verified since the bands were last restarted
  bool first_rotation = true;

  // The fixation in flight.
  Fixation current;
  attention::Candidate candidate;
  bool have_candidate = false;
  std::optional<Eigen::Vector3d> aim_point;  // head frame

  // The coverage pass's tiles of the current view, in the order they are offered.
  CoverageMap coverage;
  std::vector<Tile> tiles;
  std::size_t next_tile = 0;

  struct Inhibited {
    geometry::AzEl dir;
    double radius_deg;
  };
  std::vector<Inhibited> world_ior;
  std::vector<Fixation> fixations;
  std::vector<Detection> detections;
  SearchStats stats;

  Impl(SearchParams p, geometry::StereoRig r, geometry::PanTiltKinematics k)
      : params(std::move(p)),
        rig(std::move(r)),
        kin(std::move(k)),
        object_map(params.attention),
        coverage(params.coverage, rig, kin) {}

  // attention::InhibitionHook: a candidate whose world direction is near an earlier fixation or
  // detection (in this view or an earlier one) is not offered again.
  bool isInhibited(const attention::Candidate& c) const override { return inhibitedAt(c.peak_input, heading); }
  bool inhibitedAt(cv::Point2d wide_px, double at_heading) const {
    const geometry::AzEl d =
        geometry::worldDirectionOfWidePixel(rig, Eigen::Vector2d(wide_px.x, wide_px.y), at_heading);
    for (const auto& i : world_ior) {
      if (geometry::angularDistanceDeg(d, i.dir) < i.radius_deg) return true;
    }
    return false;
  }

  bool active() const { return state != State::Idle && state != State::Done && state != State::Fault; }

  void notify(std::vector<Action>& out, Notice::Kind kind, std::string message = {}) {
    Notice n;
    n.kind = kind;
    n.state = state;
    n.message = std::move(message);
    out.emplace_back(std::move(n));
  }

  void setState(State s, std::vector<Action>& out) {
    if (s == state) return;
    state = s;
    notify(out, Notice::Kind::StateChanged);
  }

  void finish(EndReason reason, std::vector<Action>& out, const std::string& message = {}) {
    end = reason;
    have_candidate = false;
    setState(reason == EndReason::Fault ? State::Fault : State::Done, out);
    notify(out, reason == EndReason::Fault ? Notice::Kind::Fault : Notice::Kind::Done,
           message.empty() ? std::string(toString(reason)) : message);
  }

  int budget() const { return request.max_fixations >= 0 ? request.max_fixations : params.max_fixations; }
  bool budgetSpent() const {
    return (budget() > 0 && stats.fixations >= budget()) ||
           (params.max_modelled_s > 0 && stats.modeledTimeS() >= params.max_modelled_s);
  }

  bool useEvidence() const { return params.sample_evidence && attention::usesTopDown(request.strategy); }
  bool useCues() const { return useEvidence() && params.cues; }

  // ---- Start ----
  void start(const SearchRequest& req, std::vector<Action>& out) {
    if (active()) {
      notify(out, Notice::Kind::Fault, "a search is already running");
      return;
    }
    request = req;
    attention::AttentionParams ap = params.attention;
    ap.strategy = req.strategy;
    object_map = attention::ObjectMap(ap);
    object_map.setInhibitionHook(this);
    top_down = std::make_unique<attention::TopDown>(ap);
    weights = saliency::Weights{};
    maps.reset();
    held.clear();
    world_ior.clear();
    fixations.clear();
    detections.clear();
    stats = SearchStats{};
    end = EndReason::None;
    last_fault.clear();
    passes.clear();
    if (attention::usesSaliency(request.strategy)) {
      if (useEvidence()) passes.insert(passes.end(), {Pass::Evidence, Pass::WeakEvidence});
      if (useCues()) passes.push_back(Pass::Cues);
      passes.push_back(Pass::Candidates);
      if (params.complete) passes.push_back(Pass::Coverage);
    } else {
      passes.push_back(Pass::Coverage);  // B0T0K0: the exhaustive scan is the coverage pass
    }
    pass_index = 0;
    pass = passes.front();
    order.clear();
    for (int i = 0; i < static_cast<int>(request.views.size()); ++i) order.push_back(i);
    order_pos = 0;
    view = 0;
    leftover.assign(request.views.size(), 0.0);
    cue_left.assign(request.views.size(), 0.0);
    view_grey.assign(request.views.size(), cv::Mat());
    exemplars.clear();
    coverage_done = false;
    coverage.clear();
    evidence.release();
    appearance.release();
    exemplar.release();
    first_rotation = true;
    have_candidate = false;
    if (request.views.empty() || request.count < 1) {
      state = State::Idle;
      finish(EndReason::ViewsExhausted, out, "nothing to search: no views or count < 1");
      return;
    }
    setState(State::Rotating, out);
    out.emplace_back(RotateBase{request.views[0]});
  }

  // ---- Views ----
  void beginView(double rotated_to, double rotate_s, std::vector<Action>& out) {
    heading = rotated_to;
    stats.rotate_s += rotate_s;
    if (!first_rotation) ++stats.rotations;
    first_rotation = false;
    band = 0;
    in_band = 0;
    found_in_pass = false;
    if (order_pos == 0) ++stats.passes;
    std::string what = "view " + std::to_string(view + 1) + "/" + std::to_string(request.views.size()) + " heading " +
                       std::to_string(static_cast<int>(std::lround(heading)));
    static constexpr const char* kPassText[] = {"",
                                                " (pass: sample evidence)",
                                                " (pass: weak sample evidence)",
                                                " (pass: appearance cues)",
                                                " (pass: every candidate)",
                                                " (pass: coverage tiles)"};
    if (passes.size() > 1) what += kPassText[static_cast<int>(pass)];
    notify(out, Notice::Kind::ViewStarted, what);
    if (pass == Pass::Coverage && !attention::usesSaliency(request.strategy)) {
      // B0T0K0 has no prior: its tiles go in raster order, without maps.
      maps.reset();
      buildTiles();
      nextCandidate(out);
      return;
    }
    setState(State::Predicting, out);
    out.emplace_back(RequestMaps{heading, weights, useEvidence()});
  }

  // The evidence passes offer only candidates the sample's features vote for.
  bool gated() const { return pass == Pass::Evidence || pass == Pass::WeakEvidence; }
  double gate() const { return pass == Pass::Evidence ? params.evidence_min : params.evidence_weak; }

  // The object map of the current maps: the saliency map, plus the evidence term when there is
  // evidence (SearchParams::sample_evidence).
  void updateObjectMap() {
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

  double evidenceOf(const attention::Candidate& c) const {
    if (evidence.empty() || c.mask.size() != evidence.size()) return 0;
    double e = 0;
    cv::minMaxLoc(evidence, nullptr, &e, nullptr, nullptr, c.mask);
    return e;
  }

  void viewDone(std::vector<Action>& out) {
    ++stats.views_searched;
    if (gated()) {
      // The votes no fixation explained, for the next pass's choice of views.
      double rest = 0;
      if (!evidence.empty() && object_map.inhibition().size() == evidence.size()) {
        cv::minMaxLoc(evidence, nullptr, &rest, nullptr, nullptr, object_map.inhibition() == 0);
      }
      leftover[static_cast<std::size_t>(view)] = rest;
    }
    if (useCues() && maps) cue_left[static_cast<std::size_t>(view)] = bestCue(nullptr);
    ++order_pos;
    while (order_pos >= order.size()) {
      if (!nextPass()) {
        finish(coverage_done ? EndReason::RoomCovered : EndReason::ViewsExhausted, out);
        return;
      }
    }
    view = order[order_pos];
    setState(State::Rotating, out);
    out.emplace_back(RotateBase{request.views[static_cast<std::size_t>(view)]});
  }

  // Targets are missing after a pass: the next pass that has views to visit, or false when none
  // has. Every pass starts at the view the head is at when it has something to do there (no turn).
  // The world-direction inhibition keeps every earlier fixation out of later passes.
  bool nextPass() {
    const int n = static_cast<int>(request.views.size());
    const int here = view;
    if (pass == Pass::Coverage) coverage_done = true;
    while (pass_index + 1 < passes.size()) {
      pass = passes[++pass_index];
      order.clear();
      order_pos = 0;
      std::vector<double> score(static_cast<std::size_t>(n), 0.0);
      for (int k = 0; k < n; ++k) {
        const int i = (here + k) % n;
        const auto ii = static_cast<std::size_t>(i);
        switch (pass) {
          case Pass::WeakEvidence:
            if (leftover[ii] >= params.evidence_weak && leftover[ii] > 0) order.push_back(i), score[ii] = leftover[ii];
            break;
          case Pass::Cues:
            if (cue_left[ii] > 0) order.push_back(i), score[ii] = cue_left[ii];
            break;
          case Pass::Coverage:
            if (!coverage.needed(request.views[ii]).empty()) order.push_back(i);
            break;
          default:
            order.push_back(i);
        }
      }
      if (pass == Pass::WeakEvidence || pass == Pass::Cues) {
        // Strongest first, but no turn for the view the head is at.
        std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
          if ((a == here) != (b == here)) return a == here;
          return score[static_cast<std::size_t>(a)] > score[static_cast<std::size_t>(b)];
        });
      }
      if (!order.empty()) return true;
      if (pass == Pass::Coverage) coverage_done = true;  // nothing left to cover
    }
    return false;
  }

  void mapsReady(const MapsReady& m, std::vector<Action>& out) {
    if (!m.maps || m.maps->saliency.empty()) {
      fault(Fault{Device::Cameras, "saliency maps missing from the frame", false}, out);
      return;
    }
    maps = m.maps;
    left_grey = m.left_grey;
    right_grey = m.right_grey;
    if (!left_grey.empty()) view_grey[static_cast<std::size_t>(view)] = left_grey;
    evidence.release();
    if (useEvidence() && !m.evidence.empty() && m.evidence.size() == maps->saliency.size() &&
        m.evidence.type() == CV_32FC1) {
      evidence = m.evidence.clone();  // cleared in places as targets are found
      cv::patchNaNs(evidence, 0);
    }
    appearance.release();
    exemplar.release();
    if (useCues()) {
      if (!m.appearance.empty() && m.appearance.size() == maps->saliency.size() && m.appearance.type() == CV_32FC1) {
        appearance = m.appearance.clone();
        cv::patchNaNs(appearance, 0);
      }
      exemplar = cv::Mat::zeros(maps->saliency.size(), CV_32F);
      for (const auto& e : exemplars) addExemplar(e, exemplar);
    }
    ++stats.saliency_full;
    stats.compute_s += m.compute_ms / 1000.0;
    object_map.clearInhibition();
    updateObjectMap();
    auto nothingHere = [&] {
      return (gated() && evidence.empty()) || (pass == Pass::Cues && appearance.empty() && exemplars.empty());
    };
    if (nothingHere()) {
      // The sample gives no evidence or appearance map (it cannot be located): those passes have
      // nothing to offer anywhere. Go on with the next pass from this view, without a turn.
      while (nothingHere() && pass_index + 1 < passes.size()) pass = passes[++pass_index];
      order.clear();
      const int n = static_cast<int>(request.views.size());
      for (int k = 0; k < n; ++k) order.push_back((view + k) % n);
      order_pos = 0;
    }
    if (pass == Pass::Coverage) buildTiles();
    nextCandidate(out);
  }

  // ---- Appearance cues ----
  // The widths an exemplar is matched at, around its own.
  std::vector<double> exemplarWidths(const Exemplar& e) const {
    const double w = e.grey.cols;
    return verify::widthsBetween(w / params.exemplar_range, w * params.exemplar_range, 1.12);
  }
  void addExemplar(const Exemplar& e, cv::Mat& into) const {
    if (left_grey.empty() || left_grey.type() != CV_8UC1) return;
    const cv::Mat score = verify::templateScoreMap(left_grey, e.grey, exemplarWidths(e), into.size());
    if (score.empty()) return;
    // Scaled so that exemplar_min counts as cue_min: one threshold for both cues.
    cv::max(into, score * (params.cue_min / params.exemplar_min), into);
  }
  // The cue map now: appearance and exemplar scores where nothing was fixated (0..).
  cv::Mat cueMap() const {
    cv::Mat c = cv::Mat::zeros(maps->saliency.size(), CV_32F);
    if (!appearance.empty()) cv::max(c, appearance, c);
    if (!exemplar.empty()) cv::max(c, exemplar, c);
    if (object_map.inhibition().size() == c.size()) c.setTo(0, object_map.inhibition());
    return c;
  }
  // The strongest cue of at least cue_min not inhibited in world directions; 0 when none. With
  // at: its map cell.
  double bestCue(cv::Point* at) {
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
  static void clearCue(cv::Mat& c, cv::Point p, int r) {
    c(cv::Rect(p.x - r, p.y - r, 2 * r + 1, 2 * r + 1) & cv::Rect({0, 0}, c.size())).setTo(0);
  }
  // A candidate made from a cue peak: a box of the target's likely size around it.
  attention::Candidate cueCandidate(cv::Point p, double value) const {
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
  void clearCuesAround(const attention::Candidate& c) {
    cv::Mat grown;
    cv::dilate(c.mask, grown, cv::Mat());
    for (cv::Mat* m : {&appearance, &exemplar}) {
      if (!m->empty() && m->size() == grown.size()) m->setTo(0, grown);
    }
  }
  // A verified target's wide-image crop becomes an exemplar: matched on this view now, and on
  // every other view seen so far to tell the cue pass where to look.
  void takeExemplar(const std::vector<cv::Point2f>& poly) {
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

  // ---- Candidates ----
  void nextCandidate(std::vector<Action>& out) {
    if (budgetSpent()) {
      finish(EndReason::BudgetSpent, out);
      return;
    }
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
        viewDone(out);
        return;
      case Pass::Cues: {
        cv::Point p;
        if (const double v = in_band < params.cue_per_view ? bestCue(&p) : 0.0; v > 0) {
          band = -1;
          ++stats.cue_fixations;
          aimAt(cueCandidate(p, v), out);
          return;
        }
        viewDone(out);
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
          viewDone(out);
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
  void aimAt(const attention::Candidate& c, std::vector<Action>& out) {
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
  // The tiles of the current view still worth a fixation, ordered by the prior: with maps, the
  // strongest cue (sample evidence, appearance, exemplars) and, less, the saliency inside the
  // tile's box; B0T0K0 has none and scans in raster order.
  void buildTiles() {
    tiles = coverage.needed(heading);
    next_tile = 0;
    if (!maps || maps->saliency.empty() || !attention::usesSaliency(request.strategy)) return;
    cv::Mat prior;
    double smax = 0;
    cv::minMaxLoc(maps->saliency, nullptr, &smax);
    maps->saliency.convertTo(prior, CV_32F, smax > 0 && std::isfinite(smax) ? 0.25 / smax : 0.0);
    if (useCues()) prior += cueMap();
    if (!evidence.empty()) {
      cv::Mat e;
      cv::min(evidence * (1.0 / params.evidence_full), 1.0, e);
      prior += e;
    }
    const geometry::Pose left_inv = rig.left_in_head.inverse();
    const double half_az = kin.telephoto.horizontalFovDeg() * (1.0 - params.coverage.target_fraction) / 2;
    const double half_el = kin.telephoto.verticalFovDeg() * (1.0 - params.coverage.target_fraction) / 2;
    for (auto& t : tiles) {
      // The tile's box in the wide image, from two opposite corners' projections.
      std::vector<cv::Point> corners;
      for (int k = 0; k < 4; ++k) {
        const Eigen::Vector3d d =
            geometry::directionFromAzEl(t.head_dir.azimuth_deg + ((k & 1) ? half_az : -half_az),
                                        t.head_dir.elevation_deg + ((k & 2) ? half_el : -half_el));
        if (auto px = rig.intrinsics.project(left_inv * (d * 100.0))) {
          const cv::Point2d m = attention::inputToMap({px->x(), px->y()}, maps->scaleX(), maps->scaleY());
          corners.emplace_back(static_cast<int>(std::lround(m.x)), static_cast<int>(std::lround(m.y)));
        }
      }
      if (corners.empty()) continue;
      const cv::Rect box = (cv::boundingRect(corners) + cv::Size(1, 1)) & cv::Rect({0, 0}, prior.size());
      if (box.area() == 0) continue;
      double best = 0;
      cv::minMaxLoc(prior(box), nullptr, &best);
      t.prior = best;
    }
    std::stable_sort(tiles.begin(), tiles.end(), [](const Tile& a, const Tile& b) { return a.prior > b.prior; });
  }

  void nextTile(std::vector<Action>& out) {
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

  // ---- Saccade, stabilisation, verification ----
  void arrived(const PtuArrived& a, std::vector<Action>& out) {
    stats.saccade_s += a.saccade_s;
    current.pan_tilt = a.reached;
    setState(State::Stabilising, out);
  }

  void settled(const PtuSettled& s, std::vector<Action>& out) {
    stats.stabilise_s += s.waited_s;
    setState(State::Verifying, out);
    Verify v;
    v.attempts = params.verify_attempts;
    if (params.verify_hint && aim_point) {
      // Where the candidate's box should appear: its angular size at the telephoto focal length.
      const double f_ratio = kin.telephoto.fx / rig.intrinsics.fx;
      const double w = std::max(32.0, candidate.bbox_input.width * f_ratio);
      const double h = std::max(32.0, candidate.bbox_input.height * f_ratio);
      if (auto c = kin.projectToTelephoto(current.pan_tilt, *aim_point)) {
        v.hint = cv::Rect(static_cast<int>(c->x() - w / 2), static_cast<int>(c->y() - h / 2), static_cast<int>(w),
                          static_cast<int>(h)) &
                 cv::Rect(0, 0, kin.telephoto.width, kin.telephoto.height);
        if (v.hint->area() == 0) v.hint.reset();
      }
    }
    out.emplace_back(v);
  }

  // The target outline in the wide left image: each telephoto quad corner's ray, at the fixated
  // distance, projected into the left camera.
  std::vector<cv::Point2f> quadInWide(const std::array<cv::Point2f, 4>& quad) const {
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

  void verdict(const VerdictReady& v, std::vector<Action>& out) {
    stats.sift_runs += v.attempts;
    stats.compute_s += v.compute_ms / 1000.0;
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
  void adapt(bool target, const VerdictReady& v, std::vector<Action>& out) {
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

  // ---- Commands and faults ----
  void pause(std::vector<Action>& out) {
    if (!active() || state == State::Paused) return;
    paused_from = state;
    setState(State::Paused, out);
  }

  void resume(std::vector<Action>& out);

  void stop(std::vector<Action>& out) {
    if (!active()) return;
    const State was = state == State::Paused ? paused_from : state;
    held.clear();
    if (was == State::Saccading || was == State::Stabilising) out.emplace_back(StopPtu{});
    finish(EndReason::Stopped, out);
  }

  void fault(const Fault& f, std::vector<Action>& out) {
    ++stats.faults;
    last_fault = std::string(toString(f.device)) + ": " + f.message;
    if (!active()) return;
    const State now = state == State::Paused ? paused_from : state;
    if (f.device == Device::Verifier && f.recoverable && now == State::Verifying) {
      // A failed verification is a candidate that was not verified: report it and move on.
      notify(out, Notice::Kind::Fault, last_fault + " (candidate skipped)");
      if (state == State::Paused) {
        held.emplace_back(VerdictReady{});
      } else {
        verdict(VerdictReady{}, out);
      }
      return;
    }
    held.clear();
    if (now == State::Saccading || now == State::Stabilising) out.emplace_back(StopPtu{});
    finish(EndReason::Fault, out, last_fault);
  }

  void dispatch(const Event& e, std::vector<Action>& out);
};

void SearchMachine::Impl::resume(std::vector<Action>& out) {
  if (state != State::Paused) return;
  setState(paused_from, out);
  // Re-send what the pause interrupted; completions that arrived meanwhile are replayed.
  std::deque<Event> replay;
  replay.swap(held);
  for (const auto& e : replay) {
    if (state == State::Paused || !active()) {
      held.push_back(e);
      continue;
    }
    dispatch(e, out);
  }
}

void SearchMachine::Impl::dispatch(const Event& event, std::vector<Action>& out) {
  const bool hold = state == State::Paused;
  std::visit(Overloaded{
                 [&](const Start& s) { start(s.request, out); },
                 [&](const MapsReady& m) {
                   if (hold)
                     held.emplace_back(m);
                   else if (state == State::Predicting)
                     mapsReady(m, out);
                 },
                 [&](const PtuArrived& a) {
                   if (hold)
                     held.emplace_back(a);
                   else if (state == State::Saccading)
                     arrived(a, out);
                 },
                 [&](const PtuSettled& s) {
                   if (hold)
                     held.emplace_back(s);
                   else if (state == State::Stabilising)
                     settled(s, out);
                 },
                 [&](const VerdictReady& v) {
                   if (hold)
                     held.emplace_back(v);
                   else if (state == State::Verifying)
                     verdict(v, out);
                 },
                 [&](const BaseRotated& b) {
                   if (hold)
                     held.emplace_back(b);
                   else if (state == State::Rotating)
                     beginView(b.heading_deg, b.rotate_s, out);
                 },
                 [&](const Pause&) { pause(out); },
                 [&](const Resume&) { resume(out); },
                 [&](const Stop&) { stop(out); },
                 [&](const Timeout& t) {
                   const State now = hold ? paused_from : state;
                   const bool waiting =
                       (t.device == Device::Ptu && (now == State::Saccading || now == State::Stabilising)) ||
                       (t.device == Device::Cameras && now == State::Predicting) ||
                       (t.device == Device::Verifier && now == State::Verifying) ||
                       (t.device == Device::Base && now == State::Rotating);
                   if (waiting) fault(Fault{t.device, "timed out", t.device == Device::Verifier}, out);
                 },
                 [&](const Fault& f) { fault(f, out); },
             },
             event);
}

SearchMachine::SearchMachine(SearchParams params, geometry::StereoRig rig, geometry::PanTiltKinematics kinematics)
    : impl_(std::make_unique<Impl>(std::move(params), std::move(rig), std::move(kinematics))) {}
SearchMachine::~SearchMachine() = default;
SearchMachine::SearchMachine(SearchMachine&&) noexcept = default;
SearchMachine& SearchMachine::operator=(SearchMachine&&) noexcept = default;

std::vector<Action> SearchMachine::handle(const Event& event) {
  std::vector<Action> out;
  impl_->dispatch(event, out);
  return out;
}

State SearchMachine::state() const { return impl_->state; }
EndReason SearchMachine::endReason() const { return impl_->end; }
const SearchStats& SearchMachine::stats() const { return impl_->stats; }
const std::vector<Fixation>& SearchMachine::fixations() const { return impl_->fixations; }
const std::vector<Detection>& SearchMachine::detections() const { return impl_->detections; }
const saliency::Weights& SearchMachine::weights() const { return impl_->weights; }
const SearchRequest& SearchMachine::request() const { return impl_->request; }
const SearchParams& SearchMachine::params() const { return impl_->params; }
int SearchMachine::view() const { return impl_->view; }
std::shared_ptr<const saliency::SaliencyMaps> SearchMachine::maps() const { return impl_->maps; }
cv::Mat SearchMachine::objectMap() const { return impl_->object_map.scaled(); }
std::string SearchMachine::lastFault() const { return impl_->last_fault; }
const CoverageMap& SearchMachine::coverage() const { return impl_->coverage; }

}  // namespace saccade::search
