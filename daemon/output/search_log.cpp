#include "output/search_log.h"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <string>

#include "sim/world.h"

namespace saccade::daemon {

using nlohmann::json;

namespace {

std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

void SearchLog::begin(json request) {
  request_ = std::move(request);
  detections_ = json::array();
  found_truth_.clear();
  false_positives_ = 0;
  fixations_.clear();
}

void SearchLog::fixation(const search::Fixation& f, const EngineSink& sink) {
  int truth_target = -1, truth_distractor = -1;
  std::string truth;
  if (truth_) {
    // A verified view counts as the target its outline's centre lies on; otherwise the axis hit
    // or the target mostly in frame.
    const sim::Sighting s = truth_->telephotoSees(f.pan_tilt, f.heading_deg);
    truth_target = f.is_target ? truth_->judgeVerified(f.pan_tilt, f.heading_deg, f.quadCentre())
                               : truth_->targetSeen(f.pan_tilt, f.heading_deg);
    truth_distractor = s.distractor;
    truth = truth_target >= 0 ? " [truth: target]" : s.distractor >= 0 ? " [truth: distractor]" : "";
  }
  fixations_.push_back({f, truth_target, truth_distractor});
  char line[256];
  std::snprintf(
      line, sizeof(line), "fixation %d: view %d band %d rank %d, pan %.2f tilt %.2f -> %s (%d inliers, %d tries)%s",
      f.number, f.view + 1, f.band, f.rank, f.pan_tilt.pan_deg, f.pan_tilt.tilt_deg,
      f.is_target ? (f.duplicate ? "target again" : "TARGET") : "no target", f.inliers, f.attempts, truth.c_str());
  json fields = {{"fixation", f.number},
                 {"pass", search::toString(f.pass)},
                 {"view", f.view + 1},  // views count from 1 for people, everywhere
                 {"band", f.band},
                 {"rank", f.rank},
                 {"pan", f.pan_tilt.pan_deg},
                 {"tilt", f.pan_tilt.tilt_deg},
                 {"target", f.is_target ? 1 : 0},
                 {"duplicate", f.duplicate},
                 {"inliers", f.inliers},
                 {"attempts", f.attempts}};
  if (truth_) fields["truth_target"] = truth_target;
  std::string text = line;
  if (f.second_look) {
    fields["second_look"] = true;
    fields["first_inliers"] = f.first_inliers;
    text += " after a second look (" + std::to_string(f.first_inliers) + " inliers at first)";
  }
  sink.event("fixation", fields, text);
  if (truth_ && f.is_target && !f.duplicate) {
    if (truth_target >= 0)
      found_truth_.insert(truth_target);
    else
      ++false_positives_;
  }
}

void SearchLog::notice(const search::Notice& n, const search::SearchMachine& machine, const EngineSink& sink) {
  using K = search::Notice::Kind;
  switch (n.kind) {
    case K::StateChanged: {
      std::string state = "searching";
      if (n.state == search::State::Paused)
        state = "paused";
      else if (n.state == search::State::Idle)
        state = "idle";
      else if (n.state == search::State::Done)
        state = machine.endReason() == search::EndReason::Stopped ? "stopped" : "done";
      else if (n.state == search::State::Fault)
        state = "failed";
      const std::string detail = state == "searching" ? lower(search::toString(n.state)) : n.message;
      sink.state(state, detail);
      return;
    }
    case K::Fixation:
      if (n.fixation) fixation(*n.fixation, sink);
      return;
    case K::Detection: {
      if (!n.detection) return;
      const auto& d = *n.detection;
      detections_.push_back({{"fixation", d.fixation},
                             {"azimuth", d.direction.azimuth_deg},
                             {"elevation", d.direction.elevation_deg},
                             {"heading", d.heading_deg},
                             {"inliers", d.inliers}});
      char line[192];
      std::snprintf(line, sizeof(line), "detection %d at azimuth %.1f elevation %.1f (fixation %d, %d inliers)",
                    static_cast<int>(detections_.size()), d.direction.azimuth_deg, d.direction.elevation_deg,
                    d.fixation, d.inliers);
      sink.event("detection",
                 {{"target", static_cast<int>(detections_.size())},
                  {"fixation", d.fixation},
                  {"azimuth", d.direction.azimuth_deg},
                  {"elevation", d.direction.elevation_deg},
                  {"inliers", d.inliers}},
                 line);
      return;
    }
    case K::Verdict:
      sink.event("verdict", {{"detail", n.message}}, n.message.empty() ? "verdict" : n.message);
      return;
    case K::WeightsUpdated:
      sink.event("weights", {{"detail", n.message}}, n.message.empty() ? "weights updated" : n.message);
      return;
    case K::ViewStarted:
      sink.event("view", {{"view", machine.view() + 1}}, n.message.empty() ? "view started" : n.message);
      return;
    case K::Done: {
      const auto& st = machine.stats();
      char line[512];
      int len;
      if (truth_)
        len = std::snprintf(line, sizeof(line),
                            "search done (%s): %d of %d found (%d true, %d false) in %d fixations, modelled %.1f s",
                            search::toString(machine.endReason()), st.found, request_.value("count", 0), foundTrue(),
                            false_positives_, st.fixations, st.modeledTimeS());
      else
        len = std::snprintf(line, sizeof(line), "search done (%s): %d of %d found in %d fixations, modelled %.1f s",
                            search::toString(machine.endReason()), st.found, request_.value("count", 0), st.fixations,
                            st.modeledTimeS());
      const json cov = coverageReport(machine);
      if (len > 0 && static_cast<std::size_t>(len) < sizeof(line)) {
        // The split of the robot's time, and what the telephoto did not cover.
        std::string views;
        for (const auto& v : cov["covered"])
          views += (views.empty() ? "" : " ") + std::to_string(std::lround(v.get<double>() * 100)) + "%";
        std::snprintf(line + len, sizeof(line) - static_cast<std::size_t>(len),
                      " (turn %.1f, saccade %.1f, stabilise %.1f, compute %.1f s); views covered %s, tiles %d of %d "
                      "planned, %d left",
                      st.rotate_s, st.saccade_s, st.stabilise_s, st.compute_s, views.c_str(), st.tiles,
                      st.tiles_planned, cov.value("tiles_left", 0));
      }
      json fields = {{"found", st.found},
                     {"fixations", st.fixations},
                     {"end_reason", search::toString(machine.endReason())},
                     {"time_s", timeSplit(machine)},
                     {"coverage", cov}};
      if (truth_) fields["found_true"] = foundTrue();
      sink.event("done", fields, line);
      return;
    }
    case K::Fault:
      sink.event("fault", {{"message", n.message}}, "fault: " + n.message);
      return;
  }
}

json SearchLog::timeSplit(const search::SearchMachine& machine) {
  const auto& st = machine.stats();
  return {{"turn", st.rotate_s},
          {"saccade", st.saccade_s},
          {"stabilise", st.stabilise_s},
          {"compute", st.compute_s},
          {"total", st.modeledTimeS()}};
}

json SearchLog::coverageReport(const search::SearchMachine& machine) {
  const auto& st = machine.stats();
  return {{"covered", machine.coveredShares()},
          {"tiles_planned", st.tiles_planned},
          {"tiles_fixated", st.tiles},
          {"tiles_left", machine.tilesLeft()}};
}

}  // namespace saccade::daemon
