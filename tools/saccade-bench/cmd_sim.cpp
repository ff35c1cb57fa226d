// saccade-bench render SCENE --out DIR: the simulated world's images (wide pair per view, the
// telephoto view of every target, a contact sheet); perf render: rendering speed.
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "bench_paths.h"
#include "registry.h"
#include "sim/world.h"
#include "timing.h"

namespace saccade::bench {
namespace {
namespace fs = std::filesystem;

std::optional<sim::Scene> load(const std::string& path) {
  try {
    return sim::loadScene(path);
  } catch (const sim::SceneError& e) {
    std::cerr << "saccade-bench: " << e.what() << "\n";
    setExitCode(78);  // EX_CONFIG
    return std::nullopt;
  }
}

// Process CPU time (all threads), so that a loaded machine can be told from a slow renderer.
double processCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

double loadAverage() {
  std::ifstream f("/proc/loadavg");
  double l = -1;
  f >> l;
  return l;
}

// Wall-clock and CPU milliseconds of each run.
template <typename Fn>
std::pair<std::vector<double>, std::vector<double>> timeWallCpu(int warmup, int reps, Fn&& fn) {
  for (int i = 0; i < warmup; ++i) fn();
  std::vector<double> cpu;
  const auto wall = timeRuns(0, reps, [&] {
    const double c0 = processCpuMs();
    fn();
    cpu.push_back(processCpuMs() - c0);
  });
  return {wall, cpu};
}

sim::PtuSample atRest(const geometry::PanTilt& pt) { return {pt.pan_deg, pt.tilt_deg, 0, 0, false, false}; }

void label(cv::Mat& img, const std::string& text) {
  cv::putText(img, text, {8, 22}, cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
  cv::putText(img, text, {8, 22}, cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
}

// A plain SIFT check of a render against the sample (ratio test 0.75, RANSAC homography inliers at
// 5 px): shows that settled telephoto frames are sharp enough to verify. The real verifier is
// core/verify's.
int siftInliers(const cv::Mat& sample, const cv::Mat& frame) {
  cv::Mat a, b, da, db;
  cv::cvtColor(sample, a, cv::COLOR_BGR2GRAY);
  cv::cvtColor(frame, b, cv::COLOR_BGR2GRAY);
  auto sift = cv::SIFT::create();
  std::vector<cv::KeyPoint> ka, kb;
  sift->detectAndCompute(a, cv::noArray(), ka, da);
  sift->detectAndCompute(b, cv::noArray(), kb, db);
  if (da.empty() || db.empty()) return 0;
  std::vector<std::vector<cv::DMatch>> knn;
  cv::BFMatcher(cv::NORM_L2).knnMatch(da, db, knn, 2);
  std::vector<cv::Point2f> pa, pb;
  for (const auto& k : knn)
    if (k.size() == 2 && k[0].distance < 0.75f * k[1].distance) {
      pa.push_back(ka[static_cast<std::size_t>(k[0].queryIdx)].pt);
      pb.push_back(kb[static_cast<std::size_t>(k[0].trainIdx)].pt);
    }
  if (pa.size() < 4) return 0;
  cv::Mat mask;
  cv::findHomography(pa, pb, cv::RANSAC, 5.0, mask);
  return mask.empty() ? 0 : cv::countNonZero(mask);
}

int render(const std::string& scene_path, const std::string& out_dir, bool boxes, bool sift) {
  auto scene = load(scene_path);
  if (!scene) return 78;
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) {
    std::cerr << "saccade-bench: cannot create " << out_dir << ": " << ec.message() << "\n";
    return 73;  // EX_CANTCREAT
  }
  const sim::World world(std::move(*scene));
  const auto& views = world.scene().views;
  std::vector<cv::Mat> rows;
  cv::Mat left, right, tele;
  const cv::Size cell(320, 240);
  for (std::size_t v = 0; v < views.size(); ++v) {
    world.renderStereo(views[v], v, left, right);
    const std::string stem = out_dir + "/view" + std::to_string(v);
    cv::imwrite(stem + "_left.png", left);
    cv::imwrite(stem + "_right.png", right);
    cv::Mat l = left.clone();
    if (boxes)
      for (const auto& p : world.platesInWide(views[v])) {
        const cv::Scalar c = p.kind == sim::PlateKind::kTarget ? cv::Scalar(0, 255, 0) : cv::Scalar(0, 0, 255);
        cv::rectangle(l, cv::Rect(p.bbox), c, 2);
      }
    cv::Mat a, b, row;
    cv::resize(l, a, cell, 0, 0, cv::INTER_AREA);
    cv::resize(right, b, cell, 0, 0, cv::INTER_AREA);
    label(a, "view " + std::to_string(v) + " (" + std::to_string(static_cast<int>(views[v])) + " deg) left");
    label(b, "right");
    cv::hconcat(a, b, row);
    rows.push_back(row);
  }
  std::vector<cv::Mat> teles;
  int sharp_ok = 0;
  for (std::size_t t = 0; t < world.scene().targets.size(); ++t) {
    const sim::Plate& p = world.scene().targets[t];
    const double heading = world.bestViewFor(p);
    const auto pt = world.pointAt(p.centreWorld(), heading);
    if (!pt) {
      std::cerr << "saccade-bench: target " << t << " cannot be reached by the PTU\n";
      continue;
    }
    world.renderTelephoto(atRest(*pt), heading, t, tele);
    cv::imwrite(out_dir + "/target" + std::to_string(t) + "_telephoto.png", tele);
    const sim::Sighting s = world.telephotoSees(*pt, heading);
    if (s.target == static_cast<int>(t)) ++sharp_ok;
    cv::Mat small;
    cv::resize(tele, small, cell, 0, 0, cv::INTER_AREA);
    char buf[96];
    std::snprintf(buf, sizeof buf, "target %zu: pan %.1f tilt %.1f", t, pt->pan_deg, pt->tilt_deg);
    label(small, buf);
    teles.push_back(small);
    std::cout << out_dir << "/target" << t << "_telephoto.png (heading " << heading << ", pan " << pt->pan_deg
              << ", tilt " << pt->tilt_deg << ", sees target " << s.target;
    if (sift) std::cout << ", SIFT inliers vs sample " << siftInliers(world.scene().sample, tele);
    std::cout << ")\n";
  }
  // Telephoto cells two per row, under the wide pairs.
  for (std::size_t i = 0; i < teles.size(); i += 2) {
    cv::Mat second = i + 1 < teles.size() ? teles[i + 1] : cv::Mat(cell, CV_8UC3, cv::Scalar::all(0));
    cv::Mat row;
    cv::hconcat(teles[i], second, row);
    rows.push_back(row);
  }
  cv::Mat sheet;
  cv::vconcat(rows, sheet);
  cv::imwrite(out_dir + "/contact_sheet.png", sheet, {cv::IMWRITE_PNG_COMPRESSION, 9});
  std::cout << out_dir << "/contact_sheet.png: " << views.size() << " views, " << teles.size() << " telephoto views, "
            << sharp_ok << " centred on their target\n";
  return sharp_ok == static_cast<int>(world.scene().targets.size()) ? 0 : 1;
}

const Registrar render_cmd{
    {"", "render", "render a scene: wide pairs, telephoto view of each target, contact sheet", [](CLI::App& sub) {
       auto scene = std::make_shared<std::string>(defaultScene());
       auto out = std::make_shared<std::string>("render-out");
       auto boxes = std::make_shared<bool>(false);
       auto sift = std::make_shared<bool>(false);
       sub.add_option("scene", *scene, "scene file (YAML)");
       sub.add_option("--out", *out, "output folder");
       sub.add_flag("--boxes", *boxes, "outline targets (green) and distractors (red) on the sheet");
       sub.add_flag("--sift", *sift, "report SIFT inliers of each telephoto view against the sample");
       sub.callback([=] { setExitCode(render(*scene, *out, *boxes, *sift)); });
     }}};

const Registrar perf_render{
    {"perf", "render", "rendering speed: wide stereo pair and telephoto frame", [](CLI::App& sub) {
       auto json = std::make_shared<bool>(false);
       auto scene = std::make_shared<std::string>(defaultScene());
       auto reps = std::make_shared<int>(60);
       sub.add_flag("--json", *json, "print one JSON object");
       sub.add_option("--scene", *scene, "scene file");
       sub.add_option("--reps", *reps, "timed repetitions")->check(CLI::Range(1, 100000));
       sub.callback([=] {
         auto sc = load(*scene);
         if (!sc) return;
         const sim::World world(std::move(*sc));
         cv::Mat left, right, tele;
         const double heading = world.scene().views.front();
         std::uint64_t frame = 0;
         const double load_before = loadAverage();
         const auto [stereo, stereo_cpu] =
             timeWallCpu(5, *reps, [&] { world.renderStereo(heading, frame++, left, right); });
         // Telephoto settled on the first target (sharp, the plate fills most of the frame) and
         // while slewing (blurred).
         const sim::Plate& p =
             world.scene().targets.empty() ? world.scene().distractors.front() : world.scene().targets.front();
         const double h = world.bestViewFor(p);
         const geometry::PanTilt pt = world.pointAt(p.centreWorld(), h).value_or(geometry::PanTilt{});
         const sim::PtuSample rest{pt.pan_deg, pt.tilt_deg, 0, 0, false, false};
         const sim::PtuSample slewing{pt.pan_deg, pt.tilt_deg, 120, 40, true, false};
         const auto [tele_ms, tele_cpu] = timeWallCpu(3, *reps, [&] { world.renderTelephoto(rest, h, frame++, tele); });
         const auto blur_ms = timeRuns(3, *reps, [&] { world.renderTelephoto(slewing, h, frame++, tele); });
         nlohmann::json j{{"scene", world.scene().name},
                          {"reps", *reps},
                          {"stereo_pair_ms_median", median(stereo)},
                          {"stereo_pair_ms_p90", percentile(stereo, 0.9)},
                          {"telephoto_ms_median", median(tele_ms)},
                          {"telephoto_ms_p90", percentile(tele_ms, 0.9)},
                          {"telephoto_moving_ms_median", median(blur_ms)},
                          {"stereo_pair_cpu_ms_median", median(stereo_cpu)},
                          {"telephoto_cpu_ms_median", median(tele_cpu)},
                          {"load_average_before", load_before},
                          {"load_average_after", loadAverage()},
                          {"wide_size", {left.cols, left.rows}},
                          {"telephoto_size", {tele.cols, tele.rows}}};
         if (*json)
           std::cout << j.dump() << "\n";
         else
           std::cout << j.dump(2) << "\n";
         setExitCode(0);
       });
     }}};

}  // namespace
}  // namespace saccade::bench
