#include "sim_runner.h"

#include <filesystem>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "recording/bag_io.h"
#include "recording/recorder.h"
#include "saliency/saliency.h"

namespace saccade::bench {
namespace {

namespace fs = std::filesystem;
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

RunResult runSearch(const std::string& scene_name, std::uint64_t seed, const RunOptions& options,
                    const FixationPrinter& print) {
  RunResult result;
  result.scene = scene_name;
  result.seed = seed;
  daemon::VirtualSearchOptions vo;
  vo.strategy = options.strategy;
  vo.record = options.record;
  vo.on_fixation = [&](const FixationRecord& r, const cv::Mat& tele) {
    if (print) print(r);
    if (options.out_dir.empty() || tele.empty()) return;
    // The last telephoto frame of each fixation, half size, for a person to check.
    std::error_code ec;
    fs::create_directories(options.out_dir, ec);
    cv::Mat small;
    cv::resize(tele, small, cv::Size(), 0.5, 0.5, cv::INTER_AREA);
    const std::string path =
        (fs::path(options.out_dir) / ("fixation" + std::to_string(r.fixation.number) + "_telephoto.png")).string();
    if (cv::imwrite(path, small)) result.pictures.push_back(path);
  };
  if (!options.out_dir.empty()) {
    vo.on_view_done = [&](int view, const cv::Mat& left, const search::SearchMachine& machine,
                          const std::vector<FixationRecord>& log) {
      auto files = drawView(options.out_dir, view, left, machine.maps().get(), machine.objectMap(), log);
      result.pictures.insert(result.pictures.end(), files.begin(), files.end());
    };
  }
  const daemon::VirtualSearchResult r = daemon::runVirtualSearch(options.config, vo);
  result.error = r.error;
  result.strategy = r.strategy.empty() ? options.strategy : r.strategy;
  result.targets = r.targets;
  result.found = r.found_true;
  result.false_positives = r.false_positives;
  result.log = r.log;
  const search::SearchStats& st = r.stats;
  result.fixations = st.fixations;
  result.recombinations = st.recombinations;
  result.saliency_maps = st.saliency_full + st.recombinations;
  result.sift_runs = st.sift_runs;
  result.modeled_time_s = st.modeledTimeS();
  result.stats = st;
  result.end_reason = r.error.empty() ? r.end_reason : "error";
  result.wall_s = r.wall_s;
  result.record = r.record;
  return result;
}

std::string replayConfig(const std::string& file, daemon::Config& out, std::string& strategy) {
  std::vector<bag::Message> msgs;
  if (auto e = bag::readAll(
          file, msgs,
          [](const std::string& t) { return t == daemon::topics::kConfig || t == daemon::topics::kMetadata; });
      !e.empty())
    return e;
  std::string text;
  for (const auto& m : msgs) {
    if (m.topic == daemon::topics::kConfig && text.empty()) text = m.text;
    if (m.topic == daemon::topics::kMetadata && strategy.empty()) {
      const auto meta = nlohmann::json::parse(m.text, nullptr, false);
      if (meta.is_object() && meta.contains("request")) strategy = meta["request"].value("strategy", "");
    }
  }
  if (text.empty()) return file + ": no configuration in it (" + std::string(daemon::topics::kConfig) + ")";
  try {
    out = daemon::parseConfig(text, file + ":" + daemon::topics::kConfig, fs::path(file).parent_path().string());
  } catch (const daemon::ConfigError& e) {
    return e.what();
  }
  out.drivers.camera = "replay";
  out.replay.file = file;
  out.sim.mock_hardware = false;
  out.record.dir.clear();  // a replay records nothing by itself
  out.search.output_dir.clear();
  out.metrics.textfile.clear();
  out.faults = {};               // the recorded faults happened (or not) in the recording
  out.search.timeout_s = 86400;  // real seconds; the virtual clock decides
  // The recording holds the frames that were verified; the stabiliser waits its bound instead of
  // reading frames of its own (which would take the verifier's).
  out.ptu.driver.stabilisation.early_exit = false;
  return "";
}

}  // namespace saccade::bench
