// The search state machine; see search.h and docs/model.md ("Search").
#include "search/search.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <string>

#include <opencv2/core.hpp>

#include "attention/object_map.h"
#include "attention/top_down.h"
#include "common/overloaded.h"
#include "search/search_impl.h"

namespace saccade::search {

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
    case EndReason::TimeBudget:
      return "time_budget";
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

const char* toString(LapPasses l) {
  switch (l) {
    case LapPasses::Evidence:
      return "evidence";
    case LapPasses::Votes:
      return "votes";
    case LapPasses::Cues:
      return "cues";
    case LapPasses::All:
      return "all";
  }
  return "?";
}

const std::vector<std::string>& lapNames() {
  static const std::vector<std::string> names = {"evidence", "votes", "cues", "all"};
  return names;
}

std::optional<LapPasses> lapFromString(const std::string& name) {
  for (LapPasses l : {LapPasses::Evidence, LapPasses::Votes, LapPasses::Cues, LapPasses::All}) {
    if (name == toString(l)) return l;
  }
  return std::nullopt;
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

Status SearchParams::validate() const {
  const std::string prefix = "search";
  if (Status s = attention.validate(); !s) return invalidArgument(prefix + "." + s.error().message);
  auto bad = [&](const char* field, const std::string& why) { return prefix + "." + field + ": " + why; };
  if (!(stabilisation_s >= 0 && stabilisation_s <= 60))
    return invalidArgument(bad("stabilisation_s", "must be in [0, 60] s"));
  if (verify_attempts < 1 || verify_attempts > 100)
    return invalidArgument(bad("verify_attempts", "must be in [1, 100]"));
  if (max_fixations < 0) return invalidArgument(bad("max_fixations", "must be >= 0 (0 = unlimited)"));
  if (!(ior_radius_deg > 0 && ior_radius_deg <= 45))
    return invalidArgument(bad("ior_radius_deg", "must be in (0, 45]"));
  if (!(same_target_deg > 0 && same_target_deg <= 45))
    return invalidArgument(bad("same_target_deg", "must be in (0, 45]"));
  if (!(default_distance_m > 0.2 && default_distance_m <= 100))
    return invalidArgument(bad("default_distance_m", "must be in (0.2, 100] m"));
  // Where the configuration has the key, the same range (daemon/config/schema_search.cpp).
  if (!(evidence_weight >= 0 && evidence_weight <= 0.99))
    return invalidArgument(bad("evidence_weight", "must be in [0, 0.99]"));
  if (!(evidence_full >= 0.01 && evidence_full <= 1000))
    return invalidArgument(bad("evidence_full", "must be in [0.01, 1000] votes"));
  if (!(evidence_min >= 0 && evidence_min <= 1000))
    return invalidArgument(bad("evidence_min", "must be in [0, 1000] votes"));
  if (!(evidence_weak >= 0 && evidence_weak <= evidence_min))
    return invalidArgument(bad("evidence_weak", "must be in [0, evidence_min] votes"));
  if (!(cue_min >= 0.01 && cue_min <= 1)) return invalidArgument(bad("cue_min", "must be in [0.01, 1]"));
  if (cue_per_view < 1 || cue_per_view > 100) return invalidArgument(bad("cue_per_view", "must be in [1, 100]"));
  if (!(exemplar_min >= 0.01 && exemplar_min <= 1)) return invalidArgument(bad("exemplar_min", "must be in [0.01, 1]"));
  if (!(exemplar_range >= 1 && exemplar_range <= 4)) return invalidArgument(bad("exemplar_range", "must be in [1, 4]"));
  if (!(max_time_s >= 0 && max_time_s <= 1e6))
    return invalidArgument(bad("max_time_s", "must be in [0, 1e6] s (0 = none)"));
  if (Status s = coverage.validate(); !s) return invalidArgument(prefix + "." + s.error().message);
  return Ok{};
}
// ---- Start ----
void SearchMachine::Impl::start(const SearchRequest& req, std::vector<Action>& out) {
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
  visits.clear();
  if (attention::usesSaliency(request.strategy)) {
    // The lap and the returns (docs/model.md, "One lap"): which passes run in each visit. A pass
    // left out of the lap waits for a return, and the plain candidates (every band) for the last.
    if (!useEvidence()) {
      visits.push_back({Pass::Candidates});
    } else if (params.lap == LapPasses::All) {
      visits.push_back({Pass::Evidence, Pass::WeakEvidence});
      if (useCues()) visits.back().push_back(Pass::Cues);
      visits.back().push_back(Pass::Candidates);
    } else {
      if (params.lap == LapPasses::Cues) {
        visits.push_back({Pass::Evidence, Pass::WeakEvidence});
        if (useCues()) visits.back().push_back(Pass::Cues);
      } else if (params.lap == LapPasses::Votes) {
        visits.push_back({Pass::Evidence, Pass::WeakEvidence});
        if (useCues()) visits.push_back({Pass::Cues});
      } else {
        visits.push_back({Pass::Evidence});
        visits.push_back({Pass::WeakEvidence});
        if (useCues()) visits.push_back({Pass::Cues});
      }
      visits.push_back({Pass::Candidates});
    }
    if (params.complete) visits.push_back({Pass::Coverage});
  } else {
    visits.push_back({Pass::Coverage});  // B0T0K0: the exhaustive scan is the coverage pass
  }
  visit = 0;
  visit_pos = 0;
  pass = visits.front().front();
  order.clear();
  for (int i = 0; i < static_cast<int>(request.views.size()); ++i) order.push_back(i);
  order_pos = 0;
  view = 0;
  cue_left.assign(request.views.size(), 0.0);
  view_grey.assign(request.views.size(), cv::Mat());
  view_prior.assign(request.views.size(), cv::Mat());
  plan.assign(request.views.size(), {});
  candidates_done.assign(request.views.size(), false);
  leftover.assign(request.views.size(), 0.0);
  second_look_pending = false;
  exemplars.clear();
  coverage_done = false;
  coverage.clear();
  evidence.release();
  appearance.release();
  exemplar.release();
  first_rotation = true;
  have_candidate = false;
  if (pass == Pass::Coverage) planCoverage();  // B0T0K0: the tiles of every view, in raster order
  if (request.views.empty() || request.count < 1) {
    state = State::Idle;
    finish(EndReason::ViewsExhausted, out, "nothing to search: no views or count < 1");
    return;
  }
  setState(State::Rotating, out);
  out.emplace_back(RotateBase{request.views[0]});
}

// ---- Views ----
void SearchMachine::Impl::beginView(double rotated_to, double rotate_s, std::vector<Action>& out) {
  heading = rotated_to;
  stats.rotate_s += rotate_s;
  if (!first_rotation) ++stats.rotations;
  first_rotation = false;
  band = 0;
  in_band = 0;
  found_in_pass = false;
  visit_pos = 0;
  pass = visits[visit].front();
  if (order_pos == 0) ++stats.passes;  // the lap, the return and the coverage pass each count once
  if (visit > 0 && attention::usesSaliency(request.strategy)) ++stats.returns;
  std::string what = "view " + std::to_string(view + 1) + "/" + std::to_string(request.views.size()) + " heading " +
                     std::to_string(static_cast<int>(std::lround(heading)));
  if (visits.size() > 1) {
    what += pass == Pass::Coverage ? " (coverage tiles)" : visit == 0 ? " (the lap)" : " (the return)";
  }
  notify(out, Notice::Kind::ViewStarted, what);
  if (pass == Pass::Coverage) {
    // The coverage plan was made for every view when the pass began: the tiles need no maps.
    maps.reset();
    buildTiles();
    nextCandidate(out);
    return;
  }
  setState(State::Predicting, out);
  out.emplace_back(RequestMaps{heading, weights, useEvidence()});
}

bool SearchMachine::Impl::nothingFor(Pass p) const {
  switch (p) {
    case Pass::Evidence:
    case Pass::WeakEvidence:
      return evidence.empty();
    case Pass::Cues:
      return appearance.empty() && exemplars.empty();
    case Pass::Candidates:
      return candidates_done[static_cast<std::size_t>(view)];
    case Pass::Coverage:
      return false;
  }
  return false;
}

void SearchMachine::Impl::passDone(std::vector<Action>& out) {
  const std::size_t v = static_cast<std::size_t>(view);
  if (pass == Pass::Candidates) candidates_done[v] = true;
  const std::vector<Pass>& here = visits[visit];
  while (visit_pos + 1 < here.size()) {
    pass = here[++visit_pos];
    band = 0;
    in_band = 0;
    found_in_pass = false;
    // A pass with nothing to offer here (no sample evidence or appearance map) is skipped.
    if (nothingFor(pass)) continue;
    nextCandidate(out);
    return;
  }
  if (visit == 0 && evidence.empty() && appearance.empty() && exemplars.empty() && !candidates_done[v]) {
    // The sample gave this view no evidence or appearance map at all: no pass of the lap could
    // look, and nothing argues for another view first. Its candidates are searched now.
    pass = Pass::Candidates;
    band = 0;
    in_band = 0;
    found_in_pass = false;
    nextCandidate(out);
    return;
  }
  viewDone(out);
}

void SearchMachine::Impl::viewDone(std::vector<Action>& out) {
  ++stats.views_searched;
  const std::size_t v = static_cast<std::size_t>(view);
  if (!evidence.empty() && object_map.inhibition().size() == evidence.size()) {
    // The votes no fixation explained, for the return's choice of views.
    double rest = 0;
    cv::minMaxLoc(evidence, nullptr, &rest, nullptr, nullptr, object_map.inhibition() == 0);
    leftover[v] = rest;
  } else if (maps) {
    leftover[v] = 0;
  }
  if (useCues() && maps) cue_left[v] = bestCue(nullptr);
  if (maps && pass != Pass::Coverage) keepPrior();
  if (endIfSpent(out)) return;
  ++order_pos;
  while (order_pos >= order.size()) {
    if (!nextVisit()) {
      finish(coverage_done ? EndReason::RoomCovered : EndReason::ViewsExhausted, out);
      return;
    }
  }
  view = order[order_pos];
  setState(State::Rotating, out);
  out.emplace_back(RotateBase{request.views[static_cast<std::size_t>(view)]});
}

std::vector<int> SearchMachine::Impl::leastTurnRoute(const std::vector<int>& views) const {
  // On a circle, a route from the head's heading that visits every view once turns least going
  // one way to some view and then back the other way round to the rest (or one way only): try
  // each turning point, both ways round, and keep the shortest (the first found on ties).
  if (views.size() <= 1) return views;
  struct At {
    int view;
    double offset;  // degrees from the heading in the direction tried, [0, 360)
  };
  std::vector<int> best;
  double best_cost = 1e18;
  for (int dir = 0; dir < 2; ++dir) {
    std::vector<At> at;
    for (int v : views) {
      double d = std::fmod(request.views[static_cast<std::size_t>(v)] - heading, 360.0);
      if (d < 0) d += 360.0;
      if (dir == 1 && d > 0) d = 360.0 - d;  // the other way round
      if (d > 360.0 - 1e-9) d = 0;
      at.push_back({v, d});
    }
    std::stable_sort(at.begin(), at.end(), [](const At& a, const At& b) { return a.offset < b.offset; });
    const std::size_t n = at.size();
    // Out to at[k] this way, then back through the heading to at[k+1] the other way round.
    for (std::size_t k = 0; k < n; ++k) {
      const double out = at[k].offset;
      const double cost = k + 1 < n ? 2 * out + (360.0 - at[k + 1].offset) : out;
      if (cost < best_cost - 1e-9) {
        best_cost = cost;
        best.clear();
        for (std::size_t i = 0; i <= k; ++i) best.push_back(at[i].view);
        for (std::size_t i = n; i-- > k + 1;) best.push_back(at[i].view);
      }
    }
  }
  return best;
}

// Targets are missing after the lap or the return: the next visit of the views that has a view to
// go to, or false when none has. Its route starts at the view the head is at when that one has
// something left, and turns least. The return goes to the views with something left for its
// passes: the plain candidates not searched, weak votes or cues no fixation explained.
bool SearchMachine::Impl::nextVisit() {
  const int n = static_cast<int>(request.views.size());
  if (pass == Pass::Coverage) coverage_done = true;
  while (visit + 1 < visits.size()) {
    ++visit;
    visit_pos = 0;
    pass = visits[visit].front();
    order.clear();
    order_pos = 0;
    if (pass == Pass::Coverage) planCoverage();
    const auto has = [&](Pass p) {
      return std::find(visits[visit].begin(), visits[visit].end(), p) != visits[visit].end();
    };
    std::vector<int> want;
    for (int i = 0; i < n; ++i) {
      const auto ii = static_cast<std::size_t>(i);
      const bool something = pass == Pass::Coverage ? !plan[ii].empty()
                                                    : (has(Pass::Candidates) && !candidates_done[ii]) ||
                                                          (has(Pass::WeakEvidence) &&
                                                           leftover[ii] >= params.evidence_weak && leftover[ii] > 0) ||
                                                          (has(Pass::Cues) && cue_left[ii] > 0);
      if (something) want.push_back(i);
    }
    if (pass == Pass::WeakEvidence || pass == Pass::Cues) {
      // The views with the most left first (the votes or the cue no fixation explained), the one
      // the head is at before all (no turn): a return for a few strong places, where finding a
      // target sooner saves more than the shorter route (the order the engine parity and the
      // held-out sets were measured with).
      const int here = view;
      std::vector<double> score(static_cast<std::size_t>(n), 0.0);
      for (int i : want) {
        const auto ii = static_cast<std::size_t>(i);
        score[ii] = pass == Pass::Cues ? cue_left[ii] : leftover[ii];
      }
      order.clear();
      for (int k = 0; k < n; ++k) {
        const int i = (here + k) % n;
        if (std::find(want.begin(), want.end(), i) != want.end()) order.push_back(i);
      }
      std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
        if ((a == here) != (b == here)) return a == here;
        return score[static_cast<std::size_t>(a)] > score[static_cast<std::size_t>(b)];
      });
    } else {
      order = leastTurnRoute(want);
    }
    if (!order.empty()) return true;
    if (pass == Pass::Coverage) coverage_done = true;  // nothing left to cover
  }
  return false;
}

void SearchMachine::Impl::mapsReady(const MapsReady& m, std::vector<Action>& out) {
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
  if (nothingFor(pass)) {
    // The sample gives no evidence or appearance map here (it cannot be located): go on with the
    // visit's next pass in this view, without a turn.
    passDone(out);
    return;
  }
  nextCandidate(out);
}

// ---- Saccade, stabilisation, verification ----
void SearchMachine::Impl::arrived(const PtuArrived& a, std::vector<Action>& out) {
  stats.saccade_s += a.saccade_s;
  current.pan_tilt = a.reached;
  setState(State::Stabilising, out);
}

void SearchMachine::Impl::settled(const PtuSettled& s, std::vector<Action>& out) {
  stats.stabilise_s += s.waited_s;
  setState(State::Verifying, out);
  Verify v;
  v.attempts = pass == Pass::Coverage && !have_candidate ? params.coverage.verify_attempts : params.verify_attempts;
  if (second_look_pending) {
    // The outline was re-centred: the affine look on its region of one fresh frame.
    v.attempts = 1;
    v.affine = true;
    v.hint = second_look_hint;
    out.emplace_back(v);
    return;
  }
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

// ---- Commands and faults ----
void SearchMachine::Impl::pause(std::vector<Action>& out) {
  if (!active() || state == State::Paused) return;
  paused_from = state;
  setState(State::Paused, out);
}

void SearchMachine::Impl::stop(std::vector<Action>& out) {
  if (!active()) return;
  const State was = state == State::Paused ? paused_from : state;
  held.clear();
  if (was == State::Saccading || was == State::Stabilising) out.emplace_back(StopPtu{});
  finish(EndReason::Stopped, out);
}

void SearchMachine::Impl::fault(const Fault& f, std::vector<Action>& out) {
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
std::vector<double> SearchMachine::coveredShares() const {
  std::vector<double> out;
  for (double h : impl_->request.views) out.push_back(impl_->coverage.coveredShare(h));
  return out;
}
int SearchMachine::tilesLeft() const {
  int left = 0;
  for (std::size_t v = 0; v < impl_->plan.size() && v < impl_->request.views.size(); ++v) {
    for (const auto& t : impl_->plan[v]) {
      if (impl_->coverage.uncoveredShare(t.head_dir, impl_->request.views[v]) >= impl_->params.coverage.min_new) ++left;
    }
  }
  return left;
}

std::string SearchMachine::Impl::budgetMessage(EndReason r) const {
  char buf[160];
  if (r == EndReason::TimeBudget) {
    std::snprintf(buf, sizeof(buf), "time_budget: %.1f s of robot time spent (search.max_time_s %.0f)",
                  stats.modeledTimeS(), params.max_time_s);
  } else {
    std::snprintf(buf, sizeof(buf), "budget_spent: %d fixations (the fixation budget)", stats.fixations);
  }
  return buf;
}

}  // namespace saccade::search
