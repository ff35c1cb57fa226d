// saccade-bench saliency IMAGE --out DIR, and saccade-bench perf saliency [--json].
#include <filesystem>
#include <iostream>
#include <memory>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#ifdef SACCADE_HAVE_OPENCV_SALIENCY
#include <opencv2/saliency.hpp>
#endif

#include "bench_paths.h"
#include "registry.h"
#include "saliency/saliency.h"
#include "timing.h"

namespace saccade::bench {
namespace {

namespace fs = std::filesystem;
using saliency::SaliencyEngine;
using saliency::SaliencyMaps;
using saliency::Weights;

cv::Mat toGrey8(const cv::Mat& map, cv::Size size) {
  cv::Mat scaled, out;
  double mx = 0;
  cv::minMaxLoc(map, nullptr, &mx);
  map.convertTo(scaled, CV_8U, mx > 0 ? 255.0 / mx : 0.0);
  cv::resize(scaled, out, size, 0, 0, cv::INTER_NEAREST);
  return out;
}

int writeMaps(const std::string& image_path, const std::string& out_dir) {
  const cv::Mat img = cv::imread(image_path, cv::IMREAD_COLOR);
  if (img.empty()) {
    std::cerr << "saccade-bench saliency: cannot read image '" << image_path << "'\n";
    return 66;  // EX_NOINPUT
  }
  SaliencyEngine engine;
  auto r = engine.compute(img);
  if (!r) {
    std::cerr << "saccade-bench saliency: " << image_path << ": " << saliency::toString(r.error()) << "\n";
    return 65;  // EX_DATAERR
  }
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) {
    std::cerr << "saccade-bench saliency: cannot create '" << out_dir << "': " << ec.message() << "\n";
    return 73;  // EX_CANTCREAT
  }
  const SaliencyMaps& m = r.value();
  cv::Mat sal = toGrey8(m.saliency, img.size());
  cv::Mat heat, overlay;
  cv::Mat smooth;
  cv::resize(m.saliency, smooth, img.size(), 0, 0, cv::INTER_CUBIC);
  cv::applyColorMap(toGrey8(smooth, img.size()), heat, cv::COLORMAP_JET);
  cv::addWeighted(img, 0.55, heat, 0.45, 0, overlay);
  cv::Point peak;
  cv::minMaxLoc(smooth, nullptr, nullptr, nullptr, &peak);
  cv::circle(overlay, peak, 12, cv::Scalar(255, 255, 255), 2);
  const std::pair<std::string, cv::Mat> files[] = {
      {"saliency.png", sal},
      {"cm_intensity.png", toGrey8(m.conspicuity[0], img.size())},
      {"cm_colour.png", toGrey8(m.conspicuity[1], img.size())},
      {"cm_orientation.png", toGrey8(m.conspicuity[2], img.size())},
      {"overlay.png", overlay},
  };
  for (const auto& [name, mat] : files) {
    const std::string path = (fs::path(out_dir) / name).string();
    if (!cv::imwrite(path, mat)) {
      std::cerr << "saccade-bench saliency: cannot write '" << path << "'\n";
      return 74;  // EX_IOERR
    }
    std::cout << path << "\n";
  }
  return 0;
}

int perfSaliency(const std::string& image_path, int reps, bool json) {
  const cv::Mat img = cv::imread(image_path, cv::IMREAD_COLOR);
  if (img.empty()) {
    std::cerr << "saccade-bench perf saliency: cannot read image '" << image_path << "'\n";
    return 66;
  }
  cv::setNumThreads(1);  // the saliency map's budget is for one thread
  SaliencyEngine engine;
  SaliencyMaps maps;
  Weights w;
  w.cm(saliency::Channel::Colour) = 2.0;
  w.cm(saliency::Channel::Intensity) = 0.5;
  w.cm(saliency::Channel::Orientation) = 0.5;
  const Weights w2;
#ifdef SACCADE_HAVE_OPENCV_SALIENCY
  auto fg = cv::saliency::StaticSaliencyFineGrained::create();
  auto sr = cv::saliency::StaticSaliencySpectralResidual::create();
#endif
  cv::Mat baseline_out;
  // Interleaved rounds, so that every pipeline sees the same machine load: per round, 10 full
  // maps, 40 re-combinations and one run of each OpenCV baseline.
  std::vector<double> full, recomb, fgt, srt, full_cpu, fg_cpu;
  const int rounds = std::max(1, reps / 10);
  timeRuns(20, 0, [&] { engine.compute(img, Weights{}, maps); });
  for (int r = 0; r < rounds; ++r) {
    auto f = timeRuns(0, 10, [&] { engine.compute(img, Weights{}, maps); });
    full.insert(full.end(), f.begin(), f.end());
    auto fc = cpuRuns(0, 2, [&] { engine.compute(img, Weights{}, maps); });
    full_cpu.insert(full_cpu.end(), fc.begin(), fc.end());
    bool flip = false;
    auto c = timeRuns(0, 40, [&] {
      saliency::recombine(maps, flip ? w : w2);
      flip = !flip;
    });
    recomb.insert(recomb.end(), c.begin(), c.end());
#ifdef SACCADE_HAVE_OPENCV_SALIENCY
    auto a = timeRuns(r == 0 ? 1 : 0, 1, [&] { fg->computeSaliency(img, baseline_out); });
    auto ac = cpuRuns(0, 1, [&] { fg->computeSaliency(img, baseline_out); });
    fg_cpu.insert(fg_cpu.end(), ac.begin(), ac.end());
    auto b = timeRuns(r == 0 ? 1 : 0, 1, [&] { sr->computeSaliency(img, baseline_out); });
    fgt.insert(fgt.end(), a.begin(), a.end());
    srt.insert(srt.end(), b.begin(), b.end());
#endif
  }
  nlohmann::json out;
  out["image"] = image_path;
  out["width"] = img.cols;
  out["height"] = img.rows;
  out["threads"] = 1;
  out["reps"] = static_cast<int>(full.size());
  out["saliency_ms_median"] = median(full);
  out["saliency_ms_p90"] = percentile(full, 0.9);
  out["recombine_ms_median"] = median(recomb);
  out["map_size"] = {maps.saliency.cols, maps.saliency.rows};
#ifdef SACCADE_HAVE_OPENCV_SALIENCY
  out["opencv_fine_grained_ms_median"] = median(fgt);
  out["opencv_spectral_residual_ms_median"] = median(srt);
  out["speedup_vs_fine_grained"] = median(fgt) / median(full);
  // CPU time is what load cannot inflate: the fairer ratio on a shared machine.
  out["saliency_cpu_ms_median"] = median(full_cpu);
  out["opencv_fine_grained_cpu_ms_median"] = median(fg_cpu);
  out["cpu_speedup_vs_fine_grained"] = median(fg_cpu) / median(full_cpu);
  out["speedup_vs_spectral_residual"] = median(srt) / median(full);
#else
  out["opencv_fine_grained_ms_median"] = nullptr;
  out["opencv_spectral_residual_ms_median"] = nullptr;
#endif
  if (json) {
    std::cout << out.dump() << "\n";
  } else {
    std::cout << out.dump(2) << "\n";
  }
  return 0;
}

const Registrar saliency_cmd{
    {"", "saliency", "write the saliency map, the 3 CMs and an overlay as PNGs", [](CLI::App& sub) {
       auto image = std::make_shared<std::string>();
       auto out = std::make_shared<std::string>("out/saliency");
       sub.add_option("image", *image, "input image (8-bit colour)")->required();
       sub.add_option("--out", *out, "output directory");
       sub.callback([image, out] { setExitCode(writeMaps(*image, *out)); });
     }}};

const Registrar perf_saliency{
    {"perf", "saliency", "saliency map, re-combination and OpenCV baselines", [](CLI::App& sub) {
       auto json = std::make_shared<bool>(false);
       auto image = std::make_shared<std::string>(bench::benchImage());
       auto reps = std::make_shared<int>(200);
       sub.add_flag("--json", *json, "print one JSON object");
       sub.add_option("--image", *image, "input image");
       sub.add_option("--reps", *reps, "timed repetitions")->check(CLI::Range(1, 100000));
       sub.callback([=] { setExitCode(perfSaliency(*image, *reps, *json)); });
     }}};

}  // namespace
}  // namespace saccade::bench
