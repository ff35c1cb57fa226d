// The search state machine; see search.h and docs/model.md ("Search").
#include "search/search.h"

#include <algorithm>
#include <cmath>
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
void SearchMachine::Impl::beginView(double rotated_to, double rotate_s, std::vector<Action>& out) {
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

void SearchMachine::Impl::viewDone(std::vector<Action>& out) {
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
bool SearchMachine::Impl::nextPass() {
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

}  // namespace saccade::search
