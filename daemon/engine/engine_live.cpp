// Engine::liveFrame: what the live stream shows of the search (live_stream.h), taken on the
// controller thread. Only copies: the drawing and the encoding run on the live thread.
#include <chrono>
#include <ctime>

#include "engine/engine_impl.h"
#include "geometry/camera.h"
#include "output/pictures.h"

namespace saccade::daemon::engine {

using nlohmann::json;

namespace {

json point(double x, double y) { return json::array({x, y}); }

json quadJson(const std::array<cv::Point2f, 4>& q) {
  json a = json::array();
  for (const auto& p : q) a.push_back(point(p.x, p.y));
  return a;
}

std::int64_t realtimeNs() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace

bool Engine::liveFrame(LiveFrame& out) {
  out.stamp_ns = realtimeNs();
  {
    MutexLock lock(tele_mutex_);
    if (!last_tele_.empty()) out.tele = last_tele_.clone();  // written in place by the tele thread
  }
  out.wide = last_view_;  // each grab's own copy: never written again
  json& m = out.meta;
  {
    MutexLock lock(ptu_status_mutex_);
    m["ptu"] = {{"pan", ptu_status_.pose.pan_deg}, {"tilt", ptu_status_.pose.tilt_deg}, {"state", ptu_status_.state}};
  }
  m["heading"] = heading_deg_.load();
  if (!machine_) return true;
  const search::SearchMachine& sm = *machine_;
  if (auto maps = sm.maps(); maps && !maps->saliency.empty()) out.saliency = maps->saliency;  // immutable
  out.object_map = sm.objectMap();
  const auto& st = sm.stats();
  m["search"] = {{"machine_state", search::toString(sm.state())},
                 {"end_reason", search::toString(sm.endReason())},
                 {"view", sm.view() + 1},
                 {"views", log_.request().value("views", 0)},
                 {"count", log_.request().value("count", 0)},
                 {"found", st.found},
                 {"fixations", st.fixations},
                 {"modeled_time_s", st.modeledTimeS()}};
  json names = json::array(), values = json::array();
  for (int i = 0; i < saliency::kNumWeights; ++i) {
    names.push_back(saliency::Weights::name(i));
    values.push_back(sm.weights()[i]);
  }
  m["weights"] = {{"names", std::move(names)}, {"values", std::move(values)}};
  json cands = json::array();
  if (!last_view_.empty()) {
    for (const auto& c : pictures::candidatesOf(out.object_map, last_view_.size(), sm.params().attention))
      cands.push_back({{"band", c.band + 1},
                       {"rank", c.id},
                       {"box", {c.bbox_input.x, c.bbox_input.y, c.bbox_input.width, c.bbox_input.height}}});
  }
  m["candidates"] = std::move(cands);
  json fix = json::array();
  for (const auto& f : pictures::fixationsOfView(sm.fixations(), sm.view()))
    fix.push_back({{"fixation", f.number},
                   {"wide_px", point(f.wide_px.x, f.wide_px.y)},
                   {"verdict", pictures::toString(pictures::verdictOf(f))},
                   {"inliers", f.inliers}});
  m["fixations"] = std::move(fix);
  // Each detection where stereo placed it: the robot's frame, metres, x forward (heading 0),
  // y left, z up (the core's directions are x right, y down, z forward).
  json dets = json::array();
  int n = 0;
  for (const auto& d : sm.detections()) {
    ++n;
    json dj = {{"target", n},
               {"fixation", d.fixation},
               {"azimuth", d.direction.azimuth_deg},
               {"elevation", d.direction.elevation_deg},
               {"inliers", d.inliers},
               {"position", nullptr}};
    for (const auto& f : sm.fixations()) {
      if (f.number != d.fixation || !f.distance_m) continue;
      const Eigen::Vector3d p =
          *f.distance_m * geometry::directionFromAzEl(d.direction.azimuth_deg, d.direction.elevation_deg);
      dj["position"] = {{"x", p.z()}, {"y", -p.x()}, {"z", -p.y()}};
      dj["distance_m"] = *f.distance_m;
    }
    dets.push_back(std::move(dj));
  }
  m["detections"] = std::move(dets);
  if (!sm.fixations().empty()) {
    const auto& f = sm.fixations().back();
    const auto v = pictures::verdictOf(f);
    json t = {{"fixation", f.number}, {"verdict", pictures::toString(v)}, {"inliers", f.inliers}};
    if (v != pictures::Verdict::NotTarget) t["quad"] = quadJson(f.quad);
    m["telephoto"] = std::move(t);
  }
  return true;
}

}  // namespace saccade::daemon::engine
