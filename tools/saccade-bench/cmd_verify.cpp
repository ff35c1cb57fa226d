// saccade-bench verify: the SIFT verifier on any pair of image files, and `perf verify`, its speed
// and decisions side by side with the OpenCV-default pipeline on the real pairs of issue 4.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <time.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "bench_paths.h"
#include "registry.h"
#include "timing.h"
#include "verify/perturb.h"
#include "verify/reference.h"
#include "verify/verifier.h"

namespace saccade::bench {
namespace {

using nlohmann::json;
using verify::Verdict;

json quadJson(const Verdict& v) {
  json q = json::array();
  for (const auto& p : v.quad) q.push_back({p.x, p.y});
  return q;
}

json verdictJson(const Verdict& v) {
  json h = json::array();
  for (int r = 0; r < 3; ++r) h.push_back({v.homography(r, 0), v.homography(r, 1), v.homography(r, 2)});
  return {{"is_target", v.is_target},
          {"reason", verify::toString(v.reason)},
          {"inliers", v.inliers},
          {"good_matches", v.good_matches},
          {"quad", quadJson(v)},
          {"homography", h},
          {"ms", v.ms}};
}

const Registrar verify_pair{
    {"", "verify", "verify one frame image against one sample image", [](CLI::App& sub) {
       struct Opts {
         std::string sample, frame;
         std::vector<int> hint;
         int threads = 2;
         bool json = false;
       };
       auto o = std::make_shared<Opts>();
       sub.add_option("--sample", o->sample, "sample image file (grey or colour)")->required();
       sub.add_option("--frame", o->frame, "frame image file")->required();
       sub.add_option("--hint", o->hint, "region hint x y w h in frame pixels")->expected(4);
       sub.add_option("--threads", o->threads, "OpenCV threads");
       sub.add_flag("--json", o->json, "print one JSON object");
       sub.callback([o] {
         cv::setNumThreads(o->threads);
         auto v = verify::Verifier::fromFile(o->sample);
         if (!v) {
           std::cerr << "saccade-bench verify: " << v.error() << "\n";
           setExitCode(66);  // EX_NOINPUT
           return;
         }
         const cv::Mat frame = cv::imread(o->frame, cv::IMREAD_COLOR);
         if (frame.empty()) {
           std::cerr << "saccade-bench verify: cannot read the frame image '" << o->frame << "'\n";
           setExitCode(66);
           return;
         }
         std::optional<cv::Rect> hint;
         if (o->hint.size() == 4) hint = cv::Rect(o->hint[0], o->hint[1], o->hint[2], o->hint[3]);
         const Verdict d = v->verify(frame, hint);
         if (o->json) {
           std::cout << verdictJson(d).dump() << "\n";
         } else {
           std::printf("%s: %s, %d inliers of %d matches, %.1f ms\n", d.is_target ? "target" : "not target",
                       verify::toString(d.reason), d.inliers, d.good_matches, d.ms);
           for (const auto& p : d.quad) std::printf("  (%.1f, %.1f)\n", p.x, p.y);
         }
         setExitCode(0);
       });
     }}};

// CPU time of the whole process (every OpenCV worker included): unlike wall time it does not grow
// when other processes share the cores, so it bounds the quiet-machine wall time from above.
double processCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

double loadAverage() {
  std::ifstream f("/proc/loadavg");
  double l = -1;
  f >> l;
  return l;
}

struct Pair {
  const char* sample;
  const char* frame;  // "noise": a uniform noise frame
  bool expect;        // what the issue says the answer is
};
// Every real pair of issue 4, in the order it lists them.
constexpr Pair kPairs[] = {
    {"box.png", "box_in_scene.png", true}, {"box.png", "graf1.png", false},
    {"box.png", "scenetext01.jpg", false}, {"box.png", "noise", false},
    {"graf1.png", "graf3.png", true},      {"tracking_box1.png", "tracking_box2.png", true},
};

struct VerifyOpts {
  int threads = 2, reps = 5, ref_reps = 1;
  bool variants = true, json = false;
  std::string data = bench::defaultFile("tests/data", "images");
};

void perfVerify(const VerifyOpts& o) {
  cv::setNumThreads(o.threads);
  const cv::Size tele(1280, 960);
  std::vector<double> fast_ms, ref_ms, fast_cpu, ref_cpu;
  const double load_before = loadAverage();
  json rows = json::array();
  bool same = true, fast_correct = true, ref_correct = true;
  for (const Pair& pr : kPairs) {
    const std::string sample_path = o.data + "/" + pr.sample;
    const cv::Mat sample = cv::imread(sample_path, cv::IMREAD_COLOR);
    cv::Mat frame;
    if (std::string(pr.frame) == "noise") {
      frame = verify::uniformNoiseImage(tele, CV_8UC3, 7);
    } else {
      const cv::Mat raw = cv::imread(o.data + "/" + pr.frame, cv::IMREAD_COLOR);
      if (raw.empty()) {
        std::cerr << "perf verify: cannot read " << o.data << "/" << pr.frame << "\n";
        setExitCode(66);
        return;
      }
      frame = verify::placeInto(raw, tele);
    }
    auto fast = verify::Verifier::create(sample);
    auto ref = verify::ReferenceVerifier::create(sample);
    if (!fast || !ref) {
      std::cerr << "perf verify: " << (fast ? ref.error() : fast.error()) << " (" << sample_path << ")\n";
      setExitCode(66);
      return;
    }
    std::vector<verify::Variant> variants =
        o.variants ? verify::robustnessVariants(frame, 3) : std::vector<verify::Variant>{{"original", frame}};
    for (const auto& var : variants) {
      Verdict vf, vr;
      // Interleaved, so that load on the machine hits both pipelines alike.
      for (int r = 0; r < std::max(o.reps, o.ref_reps); ++r) {
        if (r < o.reps) {
          const double c0 = processCpuMs();
          vf = fast->verify(var.image);
          fast_cpu.push_back(processCpuMs() - c0);
          fast_ms.push_back(vf.ms);
        }
        if (r < o.ref_reps) {
          const double c0 = processCpuMs();
          vr = ref->verify(var.image);
          ref_cpu.push_back(processCpuMs() - c0);
          ref_ms.push_back(vr.ms);
        }
      }
      same = same && vf.is_target == vr.is_target;
      fast_correct = fast_correct && vf.is_target == pr.expect;
      ref_correct = ref_correct && vr.is_target == pr.expect;
      rows.push_back(
          {{"sample", pr.sample},
           {"frame", pr.frame},
           {"variant", var.name},
           {"expect", pr.expect},
           {"verify", {{"is_target", vf.is_target}, {"inliers", vf.inliers}, {"reason", verify::toString(vf.reason)}}},
           {"opencv_default",
            {{"is_target", vr.is_target}, {"inliers", vr.inliers}, {"reason", verify::toString(vr.reason)}}}});
    }
  }
  const double fm = median(fast_ms), rm = median(ref_ms);
  const json out = {{"verify_ms_median", fm},
                    {"verify_ms_p90", percentile(fast_ms, 0.9)},
                    {"opencv_default_ms_median", rm},
                    {"speedup", fm > 0 ? rm / fm : 0.0},
                    {"verify_cpu_ms_median", median(fast_cpu)},
                    {"opencv_default_cpu_ms_median", median(ref_cpu)},
                    {"load_average_1min", {load_before, loadAverage()}},
                    {"same_decisions", same},
                    {"verify_all_expected", fast_correct},
                    {"opencv_default_all_expected", ref_correct},
                    {"frames", rows.size()},
                    {"frame_size", "1280x960"},
                    {"threads", o.threads},
                    {"pairs", rows}};
  if (o.json) {
    std::cout << out.dump() << "\n";
  } else {
    std::printf("verify %.1f ms median (p90 %.1f), OpenCV default %.1f ms, same decisions: %s over %zu frames\n", fm,
                percentile(fast_ms, 0.9), rm, same ? "yes" : "NO", rows.size());
    std::printf("process CPU per frame: verify %.1f ms, OpenCV default %.1f ms; load average %.2f -> %.2f\n",
                median(fast_cpu), median(ref_cpu), load_before, loadAverage());
    for (const auto& r : rows)
      std::printf("  %-18s %-18s %-10s expect %d  verify %d (%3d)  default %d (%3d)\n",
                  r["sample"].get<std::string>().c_str(), r["frame"].get<std::string>().c_str(),
                  r["variant"].get<std::string>().c_str(), r["expect"].get<bool>() ? 1 : 0,
                  r["verify"]["is_target"].get<bool>() ? 1 : 0, r["verify"]["inliers"].get<int>(),
                  r["opencv_default"]["is_target"].get<bool>() ? 1 : 0, r["opencv_default"]["inliers"].get<int>());
  }
  setExitCode(same && fast_correct ? 0 : 1);
}

const Registrar perf_verify{
    {"perf", "verify", "verifier vs the OpenCV-default SIFT pipeline on 1280x960 frames", [](CLI::App& sub) {
       auto o = std::make_shared<VerifyOpts>();
       sub.add_option("--threads", o->threads, "OpenCV threads (both pipelines)");
       sub.add_option("--reps", o->reps, "timed runs of the verifier per frame");
       sub.add_option("--ref-reps", o->ref_reps, "timed runs of the OpenCV default per frame");
       sub.add_flag("!--no-variants", o->variants, "only the original frames, not the five perturbations");
       sub.add_option("--data", o->data, "folder with the test images");
       sub.add_flag("--json", o->json, "print one JSON object");
       sub.callback([o] { perfVerify(*o); });
     }}};

}  // namespace
}  // namespace saccade::bench
