#include "sim_runner.h"

#include <chrono>
#include <deque>
#include <filesystem>
#include <optional>
#include <set>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "saliency/saliency.h"
#include "sim/world.h"

namespace saccade::bench {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

template <class... Ts>
struct Overloaded : Ts... {
  using Ts::operator()...;
};
template <class... Ts>
Overloaded(Ts...) -> Overloaded<Ts...>;

double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

// The paper's Fig. 5: the saliency map and the object map with the fixations numbered in order
// and "yes" where the target was verified.
std::vector<std::string> drawView(const std::string& dir, int view, const cv::Mat& left,
                                  const saliency::SaliencyMaps* maps, const cv::Mat& object_map,
                                  const std::vector<FixationRecord>& log) {
  std::vector<std::string> files;
  if (dir.empty() || left.empty() || !maps || maps->saliency.empty()) return files;
  std::error_code ec;
  fs::create_directories(dir, ec);
  const std::string stem = (fs::path(dir) / ("view" + std::to_string(view + 1))).string();
  cv::Mat sal8, sal, heat;
  double mx = 0;
  cv::minMaxLoc(maps->saliency, nullptr, &mx);
  maps->saliency.convertTo(sal8, CV_8U, mx > 0 ? 255.0 / mx : 0);
  cv::resize(sal8, sal, left.size(), 0, 0, cv::INTER_NEAREST);
  cv::cvtColor(sal, heat, cv::COLOR_GRAY2BGR);
  cv::Mat obj8, obj, objc;
  object_map.convertTo(obj8, CV_8U);
  cv::resize(obj8, obj, left.size(), 0, 0, cv::INTER_NEAREST);
  cv::applyColorMap(obj, objc, cv::COLORMAP_JET);
  cv::Mat overlay;
  cv::addWeighted(left, 0.5, objc, 0.5, 0, overlay);
  for (const auto& r : log) {
    if (r.fixation.view != view) continue;
    const cv::Point p(static_cast<int>(r.fixation.wide_px.x), static_cast<int>(r.fixation.wide_px.y));
    const std::string text = std::to_string(r.fixation.number) + (r.fixation.is_target ? " yes" : "");
    for (cv::Mat* img : {&overlay, &heat}) {
      cv::circle(*img, p, 5, r.fixation.is_target ? cv::Scalar(0, 255, 0) : cv::Scalar(0, 0, 255), 2);
      cv::putText(*img, text, p + cv::Point(7, -7), cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(0, 0, 0), 3,
                  cv::LINE_AA);
      cv::putText(*img, text, p + cv::Point(7, -7), cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(255, 255, 255), 1,
                  cv::LINE_AA);
    }
  }
  const std::pair<std::string, cv::Mat> out[] = {{stem + "_saliency.png", heat}, {stem + "_objectmap.png", overlay}};
  for (const auto& [path, img] : out) {
    if (cv::imwrite(path, img)) files.push_back(path);
  }
  return files;
}

}  // namespace

RunResult runSearch(const sim::Scene& scene, const RunOptions& options, const FixationPrinter& print) {
  const auto wall0 = Clock::now();
  RunResult result;
  result.scene = scene.name;
  result.seed = scene.seed;
  result.strategy = std::string(attention::toString(options.strategy));
  result.targets = static_cast<int>(scene.targets.size());

  auto made = verify::Verifier::create(scene.sample, options.verify);
  if (!made) {
    result.end_reason = "verifier: " + made.error();
    return result;
  }
  verify::Verifier verifier = std::move(made).value();
  // The sample-evidence map (SearchParams::sample_evidence); a sample SIFT cannot locate leaves
  // the search on saliency alone, as the daemon does.
  std::optional<verify::Locator> locator;
  if (auto loc = verify::Locator::create(scene.sample, options.locate)) locator = std::move(loc).value();
  sim::SimHead head(scene);
  saliency::SaliencyEngine engine(options.saliency);
  search::SearchMachine machine(options.search, head.world().stereoRig(), head.world().ptuKinematics());

  double t = 0;  // the virtual clock, seconds
  cv::Mat left, right, left_grey, right_grey, tele;
  cv::Mat view_left;
  std::deque<search::Event> events;
  search::SearchRequest req;
  req.count = result.targets;
  req.strategy = options.strategy;
  req.views = scene.views;
  req.max_fixations = options.max_fixations;
  events.emplace_back(search::Start{req});
  int drawn_view = -1, maps_view = -1;
  // Drawn when the view is finished (the base turns away, or the search ends).
  auto drawCurrent = [&] {
    const int v = maps_view;
    if (v < 0 || v == drawn_view || options.out_dir.empty()) return;
    drawn_view = v;
    auto files = drawView(options.out_dir, v, view_left, machine.maps().get(), machine.objectMap(), result.log);
    result.pictures.insert(result.pictures.end(), files.begin(), files.end());
  };

  while (!events.empty()) {
    const search::Event ev = std::move(events.front());
    events.pop_front();
    for (auto& action : machine.handle(ev)) {
      std::visit(
          Overloaded{
              [&](const search::RequestMaps& a) {
                head.grabStereo(t, left, right);
                view_left = left.clone();
                maps_view = machine.view();
                const auto t0 = Clock::now();
                auto maps = std::make_shared<saliency::SaliencyMaps>();
                engine.compute(left, a.weights, *maps);
                cv::cvtColor(left, left_grey, cv::COLOR_BGR2GRAY);
                cv::cvtColor(right, right_grey, cv::COLOR_BGR2GRAY);
                verify::Evidence found;
                if (a.evidence && locator) found = locator->locate(left, maps->saliency.size());
                const double ms = msSince(t0);
                t += ms / 1000.0;
                events.emplace_back(
                    search::MapsReady{maps, left_grey, right_grey, a.heading_deg, ms, found.votes, found.appearance});
              },
              [&](const search::MovePtu& a) {
                head.ptu().commandTarget(a.target.pan_deg, a.target.tilt_deg, t);
                const double arrive = std::max(t, head.ptu().arrivalTime());
                const double saccade = arrive - t;
                t = arrive;
                const auto target = head.ptu().target();
                events.emplace_back(search::PtuArrived{{target.first, target.second}, saccade});
                t += a.stabilisation_s;
                events.emplace_back(search::PtuSettled{a.stabilisation_s});
              },
              [&](const search::StopPtu&) { head.ptu().stop(t); },
              [&](const search::Verify& a) {
                search::VerdictReady v;
                double ms_total = 0;
                for (int i = 0; i < a.attempts; ++i) {
                  head.grabTelephoto(t, tele);
                  const auto t0 = Clock::now();
                  const verify::Verdict verdict = verifier.verify(tele, a.hint);
                  const double ms = msSince(t0);
                  ms_total += ms;
                  t += ms / 1000.0;
                  ++v.attempts;
                  if (verdict.is_target || i == 0 || verdict.inliers > v.inliers) {
                    v.is_target = verdict.is_target;
                    v.inliers = verdict.inliers;
                    v.quad = verdict.quad;
                  }
                  if (verdict.is_target) break;
                  // After the stabilisation wait a fresh frame differs from this one by
                  // sensor noise: with almost no descriptor matches it would fail too.
                  if (options.early_negative_matches > 0 && verdict.good_matches < options.early_negative_matches) {
                    break;
                  }
                }
                v.compute_ms = ms_total;
                if (!options.out_dir.empty()) {
                  // The last telephoto frame of each fixation, half size, for a person to check.
                  std::error_code ec;
                  fs::create_directories(options.out_dir, ec);
                  cv::Mat small;
                  cv::resize(tele, small, cv::Size(), 0.5, 0.5, cv::INTER_AREA);
                  const std::string path =
                      (fs::path(options.out_dir) /
                       ("fixation" + std::to_string(machine.stats().fixations + 1) + "_telephoto.png"))
                          .string();
                  if (cv::imwrite(path, small)) result.pictures.push_back(path);
                }
                events.emplace_back(v);
              },
              [&](const search::RotateBase& a) {
                drawCurrent();
                const double arrive = head.base().rotateTo(a.heading_deg, t);
                const double dt = std::max(0.0, arrive - t);
                t = std::max(t, arrive);
                events.emplace_back(search::BaseRotated{a.heading_deg, dt});
              },
              [&](const search::Notice& n) {
                if (n.kind == search::Notice::Kind::Fixation && n.fixation) {
                  FixationRecord r;
                  r.fixation = *n.fixation;
                  const sim::Sighting s = head.world().telephotoSees(n.fixation->pan_tilt, n.fixation->heading_deg);
                  const auto& f = *n.fixation;
                  r.truth_target = f.is_target ? head.world().judgeVerified(f.pan_tilt, f.heading_deg, f.quadCentre())
                                               : head.world().targetSeen(f.pan_tilt, f.heading_deg);
                  r.truth_distractor = s.distractor;
                  result.log.push_back(r);
                  if (print) print(r);
                } else if (n.kind == search::Notice::Kind::Done || n.kind == search::Notice::Kind::Fault) {
                  drawCurrent();
                }
              },
          },
          action);
    }
  }

  std::set<int> true_targets;
  for (const auto& r : result.log) {
    if (!r.fixation.is_target || r.fixation.duplicate) continue;
    if (r.truth_target >= 0) {
      true_targets.insert(r.truth_target);
    } else {
      ++result.false_positives;
    }
  }
  const search::SearchStats& st = machine.stats();
  result.found = static_cast<int>(true_targets.size());
  result.fixations = st.fixations;
  result.recombinations = st.recombinations;
  result.saliency_maps = st.saliency_full + st.recombinations;
  result.sift_runs = st.sift_runs;
  result.modeled_time_s = st.modeledTimeS();
  result.stats = st;
  result.end_reason = search::toString(machine.endReason());
  result.wall_s = msSince(wall0) / 1000.0;
  return result;
}

}  // namespace saccade::bench
