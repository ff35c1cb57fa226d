// saccade-bench sweep: the verifier against a plate turned away from the telephoto (issue 26). The
// simulated world renders the sample as a plate at yaw 0..75 degrees, at several scales (the
// plate's width in the frame over the sample's) and lighting gains; each frame goes through the
// fast verifier, its second look (verifyAffine on a near miss's outline), OpenCV's default SIFT
// pipeline and cv::AffineFeature over SIFT. --negatives adds the calibration set: the negatives
// of `perf verify` and the sample of every held-out scene against each of its image distractors.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <time.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "bench_paths.h"
#include "registry.h"
#include "sim/scene.h"
#include "sim/world.h"
#include "verify/geometry_check.h"
#include "verify/perturb.h"
#include "verify/reference.h"
#include "verify/verifier.h"

namespace saccade::bench {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using verify::Verdict;

// cv::AffineFeature over SIFT as OpenCV ships it (5 tilts, rotation step 72/t) on the frame,
// downscaled to long_side, against the sample's plain SIFT features; 2-NN ratio 0.75, RANSAC 3 px
// and the verifier's sanity checks and min_inliers.
class AffineFeatureBaseline {
 public:
  AffineFeatureBaseline(const cv::Mat& sample, int long_side) : long_side_(long_side) {
    cv::cvtColor(sample, sample_grey_, cv::COLOR_BGR2GRAY);
    cv::SIFT::create()->detectAndCompute(sample_grey_, cv::noArray(), sample_kp_, sample_desc_);
    matcher_ = cv::BFMatcher::create(cv::NORM_L2);
  }
  Verdict verify(const cv::Mat& frame) {
    const auto t0 = std::chrono::steady_clock::now();
    cv::Mat grey, work;
    cv::cvtColor(frame, grey, cv::COLOR_BGR2GRAY);
    const double s = std::min(1.0, static_cast<double>(long_side_) / std::max(grey.cols, grey.rows));
    cv::resize(grey, work, cv::Size(), s, s, cv::INTER_AREA);
    std::vector<cv::KeyPoint> kp;
    cv::Mat desc;
    cv::AffineFeature::create(cv::SIFT::create())->detectAndCompute(work, cv::noArray(), kp, desc);
    std::vector<cv::Point2f> sp, wp;
    if (!kp.empty()) {
      std::vector<std::vector<cv::DMatch>> knn;
      matcher_->knnMatch(desc, sample_desc_, knn, 2);
      for (const auto& k : knn) {
        if (k.size() == 2 && k[0].distance < 0.75f * k[1].distance) {
          sp.push_back(sample_kp_[static_cast<std::size_t>(k[0].trainIdx)].pt);
          wp.push_back(kp[static_cast<std::size_t>(k[0].queryIdx)].pt);
        }
      }
    }
    const double sx = static_cast<double>(grey.cols) / work.cols, sy = static_cast<double>(grey.rows) / work.rows;
    const cv::Matx33d w2f(sx, 0, 0.5 * sx - 0.5, 0, sy, 0.5 * sy - 0.5, 0, 0, 1);
    Verdict v = verify::decide(sp, wp, sample_grey_.size(), w2f, verify::VerifierParams{});
    v.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return v;
  }

 private:
  int long_side_;
  cv::Mat sample_grey_, sample_desc_;
  std::vector<cv::KeyPoint> sample_kp_;
  cv::Ptr<cv::BFMatcher> matcher_;
};

struct SweepOpts {
  std::string sample = defaultFile("tests/data/box.png", "images/box.png");
  std::string panorama = defaultFile("tests/data/pmndrs_hall.exr", "images/pmndrs_hall.exr");
  int yaw_step = 5, yaw_max = 75, asift_side = 640, asift_every = 15, threads = 1;
  std::vector<double> scales{0.5, 1.0, 2.0}, gains{0.5, 1.0, 1.5};
  bool full_grid = false, asift = true, negatives = false, json = false;
  std::string out, heldout = defaultFile("tests/scenes", "scenes");
  verify::VerifierParams params;  // the fast verifier's and its affine look's
};

// One frame through every method.
struct Row {
  json j;
  bool fast = false, second = false, found = false;
  double second_ms = 0;
};

json verdictJson(const Verdict& v) {
  return {{"target", v.is_target}, {"inliers", v.inliers}, {"reason", verify::toString(v.reason)}, {"ms", v.ms}};
}

// CPU time of the whole process (every OpenCV worker included): unlike wall time it does not grow
// when other processes share the cores.
double processCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

cv::Rect quadBox(const Verdict& v) { return cv::boundingRect(std::vector<cv::Point2f>(v.quad.begin(), v.quad.end())); }

// hint: the candidate's region, as the search passes it (here the plate's true outline).
Row runFrame(const cv::Mat& frame, std::optional<cv::Rect> hint, verify::Verifier& fast, verify::ReferenceVerifier& ref,
             AffineFeatureBaseline* asift) {
  Row r;
  const Verdict f = fast.verify(frame, hint);
  r.fast = f.is_target;
  r.j["fast"] = verdictJson(f);
  r.j["fast"]["near_miss"] = f.near_miss;
  if (f.near_miss) {
    const double c0 = processCpuMs();
    const Verdict s = fast.verifyAffine(frame, quadBox(f));
    const double cpu = processCpuMs() - c0;
    r.second = s.is_target;
    r.second_ms = s.ms;
    r.j["second_look"] = verdictJson(s);
    r.j["second_look"]["cpu_ms"] = cpu;
  }
  r.found = r.fast || r.second;
  const double c1 = processCpuMs();
  const Verdict a = fast.verifyAffine(frame, hint);
  r.j["affine_look"] = verdictJson(a);
  r.j["affine_look"]["cpu_ms"] = processCpuMs() - c1;
  r.j["opencv_default"] = verdictJson(ref.verify(frame));
  if (asift != nullptr) r.j["affine_feature"] = verdictJson(asift->verify(frame));
  r.j["found"] = r.found;
  return r;
}

std::string sceneYaml(const SweepOpts& o, double yaw, double scale, double gain, cv::Size sample_px) {
  // Telephoto focal length (1280 px at 12 degrees, the default head): the plate's width in the
  // frame at yaw 0 is f * width / distance = scale * the sample's width.
  const double f = 640.0 / std::tan(6.0 * CV_PI / 180.0);
  const double width_m = 0.5;
  const double distance = f * width_m / (scale * sample_px.width);
  std::ostringstream y;
  y << "name: sweep\nroom: {panorama: " << o.panorama << "}\nsample: " << o.sample
    << "\ntargets:\n  - {image: " << o.sample << ", width_m: " << width_m
    << ", azimuth_deg: 0, elevation_deg: 0, distance_m: " << distance << ", yaw_deg: " << yaw
    << "}\nviews: [0]\nlighting: [{gain: " << gain << ", offset: 0}]\nnoise_sigma: 2\nseed: 26\n";
  return y.str();
}

void drawChart(const std::string& path, const json& rows, const std::vector<std::pair<double, double>>& combos) {
  const int pw = 560, ph = 260, cols = 2;
  const int n = static_cast<int>(combos.size());
  const int W = cols * pw, H = ((n + cols - 1) / cols) * ph + 40;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  const std::pair<const char*, cv::Scalar> methods[] = {{"fast", {200, 110, 40}},
                                                        {"affine_look", {60, 160, 230}},
                                                        {"opencv_default", {120, 120, 120}},
                                                        {"affine_feature", {80, 190, 90}}};
  cv::putText(img, "inliers vs yaw (deg), log scale; filled dot: found (fast or second look), ring: missed", {10, 24},
              cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  for (int c = 0; c < n; ++c) {
    const int x0 = (c % cols) * pw + 50, y0 = 40 + (c / cols) * ph + 25, x1 = x0 + pw - 80, y1 = y0 + ph - 60;
    cv::rectangle(img, {x0, y0}, {x1, y1}, cv::Scalar(0, 0, 0), 1);
    char title[64];
    std::snprintf(title, sizeof title, "scale %.2g, gain %.2g", combos[static_cast<std::size_t>(c)].first,
                  combos[static_cast<std::size_t>(c)].second);
    cv::putText(img, title, {x0, y0 - 6}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    auto X = [&](double yaw) { return x0 + static_cast<int>((x1 - x0) * yaw / 75.0); };
    auto Y = [&](double inl) { return y1 - static_cast<int>((y1 - y0) * std::log10(1.0 + inl) / std::log10(1001.0)); };
    for (int tick : {1, 10, 100, 1000}) {
      cv::putText(img, std::to_string(tick), {x0 - 40, Y(tick) + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.35,
                  cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    }
    for (int yaw = 0; yaw <= 75; yaw += 15)
      cv::putText(img, std::to_string(yaw), {X(yaw) - 6, y1 + 14}, cv::FONT_HERSHEY_SIMPLEX, 0.35, cv::Scalar(0, 0, 0),
                  1, cv::LINE_AA);
    for (const auto& [name, colour] : methods) {
      cv::Point prev(-1, -1);
      for (const auto& r : rows) {
        if (r["scale"] != combos[static_cast<std::size_t>(c)].first ||
            r["gain"] != combos[static_cast<std::size_t>(c)].second || !r.contains(name))
          continue;
        const cv::Point p(X(r["yaw_deg"].get<double>()), Y(r[name]["inliers"].get<double>()));
        if (prev.x >= 0) cv::line(img, prev, p, colour, 2, cv::LINE_AA);
        prev = p;
      }
    }
    for (const auto& r : rows) {
      if (r["scale"] != combos[static_cast<std::size_t>(c)].first ||
          r["gain"] != combos[static_cast<std::size_t>(c)].second)
        continue;
      const cv::Point p(X(r["yaw_deg"].get<double>()), y1 - 8);
      cv::circle(img, p, 4, cv::Scalar(0, 0, 200), r["found"].get<bool>() ? cv::FILLED : 1, cv::LINE_AA);
    }
  }
  int lx = 10;
  for (const auto& [name, colour] : methods) {
    cv::line(img, {lx, H - 12}, {lx + 20, H - 12}, colour, 2);
    cv::putText(img, name, {lx + 24, H - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    lx += 200;
  }
  cv::imwrite(path, img);
}

// The calibration negatives: perf verify's (box.png against graf1, scenetext01 and noise, each with
// its five perturbations) and each held-out scene's sample against its image distractors.
struct Negative {
  std::string sample, frame, variant;
  cv::Mat sample_img, frame_img;
};

std::vector<Negative> negatives(const SweepOpts& o) {
  std::vector<Negative> out;
  const cv::Size tele(1280, 960);
  const std::string data = fs::path(o.sample).parent_path().string();
  const cv::Mat box = cv::imread(data + "/box.png", cv::IMREAD_COLOR);
  for (const char* name : {"graf1.png", "scenetext01.jpg", "noise"}) {
    const cv::Mat frame = std::string(name) == "noise" ? verify::uniformNoiseImage(tele, CV_8UC3, 7)
                                                       : verify::placeInto(cv::imread(data + "/" + name), tele);
    for (const auto& v : verify::robustnessVariants(frame, 3)) out.push_back({"box.png", name, v.name, box, v.image});
  }
  std::vector<fs::path> scenes;
  for (const auto& d : fs::directory_iterator(o.heldout)) {
    if (!d.is_directory() || d.path().filename().string().rfind("heldout", 0) != 0) continue;
    for (const auto& f : fs::directory_iterator(d.path()))
      if (f.path().extension() == ".yaml") scenes.push_back(f.path());
  }
  std::sort(scenes.begin(), scenes.end());
  for (const auto& path : scenes) {
    const sim::Scene s = sim::loadScene(path);
    for (const auto& d : s.distractors) {
      if (d.image_path.empty() || fs::path(d.image_path).filename() == fs::path(s.sample_path).filename()) continue;
      out.push_back({fs::path(s.sample_path).filename().string(), fs::path(d.image_path).filename().string(),
                     path.parent_path().filename().string() + "/" + path.stem().string(), s.sample,
                     verify::placeInto(d.image, tele)});
    }
  }
  return out;
}

void sweep(const SweepOpts& o) {
  cv::setNumThreads(o.threads);
  const cv::Mat sample = cv::imread(o.sample, cv::IMREAD_COLOR);
  auto fast = verify::Verifier::create(sample, o.params);
  auto ref = verify::ReferenceVerifier::create(sample);
  if (sample.empty() || !fast || !ref) {
    std::cerr << "saccade-bench sweep: cannot build the verifiers from " << o.sample << "\n";
    setExitCode(66);
    return;
  }
  AffineFeatureBaseline asift(sample, o.asift_side);
  std::vector<std::pair<double, double>> combos;
  for (double s : o.scales)
    for (double g : o.gains)
      if (o.full_grid || s == 1.0 || g == 1.0) combos.emplace_back(s, g);
  json rows = json::array();
  int missed_to_60 = 0, frames = 0;
  double second_ms_max = 0;
  for (const auto& [scale, gain] : combos) {
    for (int yaw = 0; yaw <= o.yaw_max; yaw += o.yaw_step) {
      sim::World world(sim::parseScene(sceneYaml(o, yaw, scale, gain, sample.size()), fs::path(o.sample)));
      const sim::Plate& p = world.scene().targets[0];
      const auto pt = world.pointAt(p.centreWorld(), 0.0);
      if (!pt) continue;
      cv::Mat tele;
      world.renderTelephoto({pt->pan_deg, pt->tilt_deg, 0, 0, false, false}, 0.0, static_cast<std::uint64_t>(yaw),
                            tele);
      const bool with_asift = o.asift && o.asift_every > 0 && yaw % o.asift_every == 0;
      std::optional<cv::Rect> hint;
      for (const auto& seen : world.telephotoSees(*pt, 0.0).plates)
        if (seen.kind == sim::PlateKind::kTarget) hint = cv::Rect(seen.bbox);
      Row r = runFrame(tele, hint, fast.value(), ref.value(), with_asift ? &asift : nullptr);
      r.j["yaw_deg"] = yaw;
      r.j["scale"] = scale;
      r.j["gain"] = gain;
      ++frames;
      if (yaw <= 60 && !r.found) ++missed_to_60;
      second_ms_max = std::max(second_ms_max, r.second_ms);
      if (!o.json) {
        auto cell = [&](const char* m) -> std::string {
          if (!r.j.contains(m)) return "             -";
          char b[32];
          std::snprintf(b, sizeof b, "%4d %s %4.0fms", r.j[m]["inliers"].get<int>(),
                        r.j[m]["target"].get<bool>() ? "Y" : "n", r.j[m]["ms"].get<double>());
          return b;
        };
        std::printf(
            "yaw %2d scale %.2g gain %.2g | fast %s%s | second %s | affine %s | default %s | AffineFeature %s\n", yaw,
            scale, gain, cell("fast").c_str(), r.j["fast"]["near_miss"].get<bool>() ? " near" : "     ",
            cell("second_look").c_str(), cell("affine_look").c_str(), cell("opencv_default").c_str(),
            cell("affine_feature").c_str());
        std::fflush(stdout);
      }
      rows.push_back(r.j);
    }
  }
  json neg = json::array();
  int false_positives = 0, near_misses = 0, highest_sane = 0;
  json highest = {{"fast", 0}, {"second_look", 0}, {"affine_look", 0}, {"opencv_default", 0}};
  if (o.negatives) {
    for (const auto& n : negatives(o)) {
      auto fv = verify::Verifier::create(n.sample_img, o.params);
      auto rv = verify::ReferenceVerifier::create(n.sample_img);
      if (!fv || !rv) continue;
      Row r = runFrame(n.frame_img, std::nullopt, fv.value(), rv.value(), nullptr);
      r.j["sample"] = n.sample;
      r.j["frame"] = n.frame;
      r.j["variant"] = n.variant;
      for (const char* m : {"fast", "second_look", "affine_look", "opencv_default"}) {
        if (!r.j.contains(m)) continue;
        highest[m] = std::max(highest[m].get<int>(), r.j[m]["inliers"].get<int>());
        if (r.j[m]["target"].get<bool>()) ++false_positives;
      }
      if (r.j["fast"]["near_miss"].get<bool>()) ++near_misses;
      if (r.j["fast"]["reason"] == verify::toString(verify::Reason::kTooFewInliers))
        highest_sane = std::max(highest_sane, r.j["fast"]["inliers"].get<int>());
      if (!o.json)
        std::printf("negative %-18s %-22s %-36s fast %3d (%s)%s second %3d affine %3d default %3d\n", n.sample.c_str(),
                    n.frame.c_str(), n.variant.c_str(), r.j["fast"]["inliers"].get<int>(),
                    r.j["fast"]["reason"].get<std::string>().c_str(),
                    r.j["fast"]["near_miss"].get<bool>() ? " near" : "     ",
                    r.j.contains("second_look") ? r.j["second_look"]["inliers"].get<int>() : -1,
                    r.j["affine_look"]["inliers"].get<int>(), r.j["opencv_default"]["inliers"].get<int>());
      neg.push_back(r.j);
    }
  }
  const json out = {{"sample", o.sample},
                    {"affine_sample_views", fast->affineSampleViews()},
                    {"affine_sample_features", fast->affineSampleFeatures()},
                    {"frames", frames},
                    {"missed_up_to_60_deg", missed_to_60},
                    {"second_look_ms_max", second_ms_max},
                    {"rows", rows},
                    {"negatives", neg},
                    {"negative_false_positives", false_positives},
                    {"negative_near_misses", near_misses},
                    {"negative_highest_fast_inliers_with_a_sane_outline", highest_sane},
                    {"negative_highest_inliers", highest},
                    {"affine_min_inliers", fast->params().affine_min_inliers},
                    {"near_miss_min_inliers", fast->params().near_miss_min_inliers}};
  if (!o.out.empty()) {
    fs::create_directories(o.out);
    drawChart((fs::path(o.out) / "sweep.png").string(), rows, combos);
    std::ofstream(fs::path(o.out) / "sweep.json") << out.dump(1) << "\n";
  }
  if (o.json) {
    std::cout << out.dump() << "\n";
  } else {
    std::printf(
        "%d frames, %d missed up to 60 deg; second look at most %.0f ms; negatives: %zu, %d false positives, "
        "%d near misses, highest inliers %s\n",
        frames, missed_to_60, second_ms_max, neg.size(), false_positives, near_misses, highest.dump().c_str());
  }
  setExitCode(missed_to_60 == 0 && false_positives == 0 ? 0 : 1);
}

std::vector<double> parseList(const std::string& s) {
  std::vector<double> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) v.push_back(std::stod(item));
  return v;
}

const Registrar sweep_cmd{
    {"", "sweep", "the verifier on a plate turned 0..75 deg at several scales and gains (issue 26)", [](CLI::App& sub) {
       auto o = std::make_shared<SweepOpts>();
       auto scales = std::make_shared<std::string>("0.5,1,2");
       auto gains = std::make_shared<std::string>("0.5,1,1.5");
       sub.add_option("--sample", o->sample, "sample image (rendered as the plate)");
       sub.add_option("--panorama", o->panorama, "room panorama behind the plate");
       sub.add_option("--yaw-step", o->yaw_step, "yaw step, degrees")->check(CLI::Range(1, 75));
       sub.add_option("--yaw-max", o->yaw_max, "largest yaw, degrees")->check(CLI::Range(0, 85));
       sub.add_option("--scales", *scales, "plate width in the frame over the sample's, comma-separated");
       sub.add_option("--gains", *gains, "lighting gains, comma-separated");
       sub.add_flag("--full-grid", o->full_grid, "every scale with every gain (default: gains at scale 1 only)");
       sub.add_flag("!--no-affine-feature", o->asift, "leave out the cv::AffineFeature baseline");
       sub.add_option("--affine-feature-side", o->asift_side, "the baseline's frame long side");
       sub.add_option("--affine-feature-every", o->asift_every, "the baseline at yaws that are multiples of this");
       sub.add_flag("--negatives", o->negatives, "also the calibration negatives (perf verify's and held-out pairs)");
       sub.add_option("--heldout", o->heldout, "folder holding the heldout*/ scene folders");
       sub.add_option("--threads", o->threads, "OpenCV threads");
       sub.add_option("--near-miss-min-inliers", o->params.near_miss_min_inliers, "verify.near_miss_min_inliers");
       sub.add_option("--affine-min-inliers", o->params.affine_min_inliers, "verify.affine_min_inliers");
       sub.add_option("--affine-long-side", o->params.affine_long_side, "verify.affine_long_side");
       sub.add_option("--affine-max-tilt-index", o->params.affine_max_tilt_index, "verify.affine_max_tilt_index");
       sub.add_option("--out", o->out, "write sweep.png and sweep.json here");
       sub.add_flag("--json", o->json, "print one JSON object");
       sub.callback([o, scales, gains] {
         o->scales = parseList(*scales);
         o->gains = parseList(*gains);
         try {
           sweep(*o);
         } catch (const sim::SceneError& e) {
           std::cerr << "saccade-bench sweep: " << e.what() << "\n";
           setExitCode(78);
         }
       });
     }}};

}  // namespace
}  // namespace saccade::bench
