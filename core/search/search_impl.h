// Private to the search module: the state of SearchMachine and its member functions, defined in
// search.cpp (events, views, passes, commands), search_candidates.cpp (candidate choice, aiming,
// coverage tiles), search_cues.cpp (appearance cues, exemplars) and search_verdict.cpp (verdicts,
// eqs. 2-10 adaptation). See search.h and docs/model.md ("Search").
#pragma once

#include <cstddef>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "attention/object_map.h"
#include "attention/top_down.h"
#include "geometry/pan_tilt.h"
#include "search/coverage.h"
#include "search/search.h"

namespace saccade::search {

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

  // The visits of the views (docs/model.md, "One lap"): the lap, the return (when the lap leaves
  // passes for it) and the coverage pass, each a list of the passes run in a view, one after the
  // other, before the base turns. The lap visits the views once each in the request's order; the
  // later visits go on a route that turns least from where the head is.
  std::vector<std::vector<Pass>> visits;
  std::size_t visit = 0;      // index into visits
  std::size_t visit_pos = 0;  // the pass within visits[visit]
  Pass pass = Pass::Candidates;
  std::vector<int> order;  // view indices of this visit, in visiting order
  std::size_t order_pos = 0;
  std::vector<double> leftover;  // per view: the most votes left unexplained when it was last done
  bool coverage_done = false;    // the coverage pass visited every view it had to
  // Per view: the coverage prior (map size, CV_32F; what the view's last visit left of saliency,
  // evidence and cues), kept for the coverage plan, which is made once for every view.
  std::vector<cv::Mat> view_prior;
  std::vector<std::vector<Tile>> plan;  // per view: the coverage plan's tiles, in visiting order
  std::vector<bool> candidates_done;    // per view: its plain candidate pass was searched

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

  // A near miss's second look in flight: the first look's verdict (its time and SIFT runs are
  // counted when it arrives; the fixation is counted once, with the second verdict).
  bool second_look_pending = false;
  int first_look_inliers = 0;
  std::optional<cv::Rect> second_look_hint;  // the outline's box once re-centred (telephoto pixels)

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
  // The budget that is spent (BudgetSpent: fixations, TimeBudget: robot time), else None.
  EndReason budgetSpent() const {
    if (budget() > 0 && stats.fixations >= budget()) return EndReason::BudgetSpent;
    if (params.max_time_s > 0 && stats.modeledTimeS() >= params.max_time_s) return EndReason::TimeBudget;
    return EndReason::None;
  }
  // Ends the search when a budget is spent; true then.
  bool endIfSpent(std::vector<Action>& out) {
    const EndReason r = budgetSpent();
    if (r == EndReason::None) return false;
    finish(r, out, budgetMessage(r));
    return true;
  }
  std::string budgetMessage(EndReason r) const;

  bool useEvidence() const { return params.sample_evidence && attention::usesTopDown(request.strategy); }
  bool useCues() const { return useEvidence() && params.cues; }

  // ---- Start, views and passes (search.cpp) ----
  void start(const SearchRequest& req, std::vector<Action>& out);
  void beginView(double rotated_to, double rotate_s, std::vector<Action>& out);
  // The current pass has nothing more in this view: the visit's next pass here, else viewDone().
  void passDone(std::vector<Action>& out);
  bool nothingFor(Pass p) const;  // the current view gives pass p nothing to look at
  void viewDone(std::vector<Action>& out);
  // Targets are missing after the lap or the return: the next visit that has views to go to, or
  // false when none has.
  bool nextVisit();
  // The views in an order that turns the base least from the heading it has (each once).
  std::vector<int> leastTurnRoute(const std::vector<int>& views) const;
  // The coverage plan, made once: every view's needed tiles, ordered within a view.
  void planCoverage();
  cv::Mat priorMap() const;  // the current view's coverage prior (map size)
  void keepPrior();          // stores priorMap() as the view's
  void mapsReady(const MapsReady& m, std::vector<Action>& out);

  // The evidence passes offer only candidates the sample's features vote for.
  bool gated() const { return pass == Pass::Evidence || pass == Pass::WeakEvidence; }
  double gate() const { return pass == Pass::Evidence ? params.evidence_min : params.evidence_weak; }

  // ---- The object map and candidates (search_candidates.cpp) ----
  // The object map of the current maps: the saliency map, plus the evidence term when there is
  // evidence (SearchParams::sample_evidence).
  void updateObjectMap();
  double evidenceOf(const attention::Candidate& c) const;
  void nextCandidate(std::vector<Action>& out);
  void aimAt(const attention::Candidate& c, std::vector<Action>& out);
  // The coverage pass (and B0T0K0): telephoto tiles over what was never seen.
  void buildTiles();
  void nextTile(std::vector<Action>& out);

  // ---- Appearance cues (search_cues.cpp) ----
  std::vector<double> exemplarWidths(const Exemplar& e) const;
  void addExemplar(const Exemplar& e, cv::Mat& into) const;
  cv::Mat cueMap() const;
  // The strongest cue of at least cue_min not inhibited in world directions; 0 when none. With
  // at: its map cell.
  double bestCue(cv::Point* at);
  static void clearCue(cv::Mat& c, cv::Point p, int r);
  attention::Candidate cueCandidate(cv::Point p, double value) const;
  void clearCuesAround(const attention::Candidate& c);
  void takeExemplar(const std::vector<cv::Point2f>& poly);

  // ---- Saccade, stabilisation (search.cpp), verification and adaptation (search_verdict.cpp) ----
  // A near miss: re-centre the telephoto on its outline for the second look; false when the
  // outline cannot be aimed at.
  bool secondLook(const VerdictReady& v, std::vector<Action>& out);
  void arrived(const PtuArrived& a, std::vector<Action>& out);
  void settled(const PtuSettled& s, std::vector<Action>& out);
  std::vector<cv::Point2f> quadInWide(const std::array<cv::Point2f, 4>& quad) const;
  void verdict(const VerdictReady& v, std::vector<Action>& out);
  // Eqs. 2-10: contributions of the verified region, the strategy's update, re-combination.
  void adapt(bool target, const VerdictReady& v, std::vector<Action>& out);

  // ---- Commands and faults (search.cpp) ----
  void pause(std::vector<Action>& out);
  void resume(std::vector<Action>& out);
  void stop(std::vector<Action>& out);
  void fault(const Fault& f, std::vector<Action>& out);
  void dispatch(const Event& e, std::vector<Action>& out);
};

}  // namespace saccade::search
