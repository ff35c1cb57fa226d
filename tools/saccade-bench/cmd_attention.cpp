// saccade-bench weights-demo --out DIR (the weights over successive detections with and without the
// Kalman filter, like Fig. 7 of the paper), and saccade-bench perf attention [--json].
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <random>
#include <sstream>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "attention/contributions.h"
#include "attention/object_map.h"
#include "attention/top_down.h"
#include "bench_paths.h"
#include "registry.h"
#include "saliency/saliency.h"
#include "timing.h"

namespace saccade::bench {
namespace {

namespace fs = std::filesystem;
using attention::AttentionParams;
using attention::Contributions;
using attention::Strategy;
using attention::TopDown;
using saliency::kNumWeights;

// ---- weights-demo -------------------------------------------------------------------------------

// The scripted sequence: a target whose true CM profile is (0.15, 0.60, 0.25) (a colour cue), seen
// through noisy measurements; detection 5 is a poor view (half occluded, lit from the side) that
// reads as intensity, and detection 9 a slightly off one. Every FM share gets the same treatment.
std::vector<Contributions> scriptedMeasurements(int count) {
  std::mt19937 rng(20240607);
  std::normal_distribution<double> noise(0.0, 0.05);
  std::uniform_real_distribution<double> fm(0.5, 1.5);
  std::vector<double> fm_profile(kNumWeights);
  for (double& v : fm_profile) v = fm(rng);
  std::vector<Contributions> out;
  for (int d = 1; d <= count; ++d) {
    Contributions k;
    std::array<double, 3> cm{0.15, 0.60, 0.25};
    if (d == 5) cm = {0.55, 0.20, 0.25};
    if (d == 9) cm = {0.30, 0.40, 0.30};
    for (int i = 0; i < 3; ++i)
      k.v[static_cast<std::size_t>(i)] = std::max(0.01, cm[static_cast<std::size_t>(i)] + noise(rng));
    for (int i = 3; i < kNumWeights; ++i) {
      k.v[static_cast<std::size_t>(i)] = std::max(0.01, fm_profile[static_cast<std::size_t>(i)] * (1.0 + noise(rng)));
    }
    attention::normaliseContributions(k);
    out.push_back(k);
  }
  return out;
}

struct Series {
  std::string label;
  cv::Scalar colour;
  bool dashed;
  std::vector<double> values;
};

void dashedLine(cv::Mat& img, cv::Point2d a, cv::Point2d b, cv::Scalar colour, int thickness) {
  const double len = std::hypot(b.x - a.x, b.y - a.y);
  const double dash = 9, gap = 6;
  for (double t = 0; t < len; t += dash + gap) {
    const double t1 = std::min(len, t + dash);
    const cv::Point2d p = a + (b - a) * (t / len), q = a + (b - a) * (t1 / len);
    cv::line(img, p, q, colour, thickness, cv::LINE_AA);
  }
}

cv::Mat plotWeights(const std::vector<Series>& series, int detections) {
  const int W = 960, H = 600, left = 80, right = 220, top = 50, bottom = 70;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  const double ymax = 3.0;
  const int pw = W - left - right, ph = H - top - bottom;
  auto X = [&](double d) { return left + pw * d / detections; };
  auto Y = [&](double w) { return top + ph * (1.0 - w / ymax); };
  const auto font = cv::FONT_HERSHEY_SIMPLEX;
  const cv::Scalar black(0, 0, 0), grid(225, 225, 225);
  for (int d = 0; d <= detections; ++d) {
    cv::line(img, {static_cast<int>(X(d)), top}, {static_cast<int>(X(d)), top + ph}, grid, 1);
    cv::line(img, {static_cast<int>(X(d)), top + ph}, {static_cast<int>(X(d)), top + ph + 6}, black, 1);
    const std::string t = std::to_string(d);
    cv::putText(img, t, {static_cast<int>(X(d)) - 5 * static_cast<int>(t.size()), top + ph + 24}, font, 0.5, black, 1,
                cv::LINE_AA);
  }
  for (int i = 0; i <= 6; ++i) {
    const double w = 0.5 * i;
    const int y = static_cast<int>(Y(w));
    cv::line(img, {left, y}, {left + pw, y}, grid, 1);
    cv::line(img, {left - 6, y}, {left, y}, black, 1);
    std::ostringstream s;
    s << std::fixed << std::setprecision(1) << w;
    cv::putText(img, s.str(), {left - 40, y + 5}, font, 0.5, black, 1, cv::LINE_AA);
  }
  cv::rectangle(img, cv::Rect(left, top, pw, ph), black, 1);
  cv::putText(img, "detection (verified target)", {left + pw / 2 - 120, H - 20}, font, 0.6, black, 1, cv::LINE_AA);
  // Rotated y label.
  cv::Mat label(30, 160, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::putText(label, "weight", {40, 22}, font, 0.6, black, 1, cv::LINE_AA);
  cv::Mat rotated;
  cv::rotate(label, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
  rotated.copyTo(img(cv::Rect(8, top + ph / 2 - 80, rotated.cols, rotated.rows)));
  cv::putText(img, "CM weights over successive detections: eq. 5 alone (dashed) vs. Kalman filter (solid)",
              {left - 20, 30}, font, 0.55, black, 1, cv::LINE_AA);
  for (const Series& s : series) {
    for (std::size_t d = 1; d < s.values.size(); ++d) {
      const cv::Point2d a(X(static_cast<double>(d - 1)), Y(s.values[d - 1]));
      const cv::Point2d b(X(static_cast<double>(d)), Y(s.values[d]));
      if (s.dashed) {
        dashedLine(img, a, b, s.colour, 2);
      } else {
        cv::line(img, a, b, s.colour, 2, cv::LINE_AA);
      }
    }
    for (std::size_t d = 0; d < s.values.size(); ++d) {
      const cv::Point c(static_cast<int>(X(static_cast<double>(d))), static_cast<int>(Y(s.values[d])));
      if (s.dashed) {
        cv::rectangle(img, cv::Rect(c.x - 3, c.y - 3, 7, 7), s.colour, cv::FILLED);
      } else {
        cv::circle(img, c, 4, s.colour, cv::FILLED, cv::LINE_AA);
      }
    }
  }
  // Legend.
  const int lx = left + pw + 20;
  int ly = top + 20;
  for (const Series& s : series) {
    const cv::Point2d a(lx, ly - 5), b(lx + 40, ly - 5);
    if (s.dashed) {
      dashedLine(img, a, b, s.colour, 2);
    } else {
      cv::line(img, a, b, s.colour, 2, cv::LINE_AA);
    }
    cv::putText(img, s.label, {lx + 50, ly}, font, 0.5, black, 1, cv::LINE_AA);
    ly += 28;
  }
  return img;
}

int weightsDemo(const std::string& out_dir, int detections) {
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) {
    std::cerr << "saccade-bench weights-demo: cannot create '" << out_dir << "': " << ec.message() << "\n";
    return 73;  // EX_CANTCREAT
  }
  const auto measurements = scriptedMeasurements(detections);
  AttentionParams p;
  p.strategy = Strategy::B1T1K0;
  TopDown one_shot(p);
  p.strategy = Strategy::B1T1K1;
  TopDown kalman(p);
  const std::array<const char*, 3> names{"CM-I", "CM-C", "CM-O"};
  const std::array<cv::Scalar, 3> colours{cv::Scalar(40, 40, 40), cv::Scalar(30, 30, 220), cv::Scalar(200, 110, 20)};
  std::vector<Series> series;
  for (int i = 0; i < 3; ++i) {
    series.push_back({std::string("w_") + names[static_cast<std::size_t>(i)] + " Kalman",
                      colours[static_cast<std::size_t>(i)],
                      false,
                      {1.0}});
  }
  for (int i = 0; i < 3; ++i) {
    series.push_back({std::string("w_") + names[static_cast<std::size_t>(i)] + " eq. 5",
                      colours[static_cast<std::size_t>(i)],
                      true,
                      {1.0}});
  }
  nlohmann::json rows = nlohmann::json::array();
  for (int d = 0; d < detections; ++d) {
    one_shot.onTarget(measurements[static_cast<std::size_t>(d)]);
    kalman.onTarget(measurements[static_cast<std::size_t>(d)]);
    nlohmann::json row{{"detection", d + 1}};
    for (int i = 0; i < 3; ++i) {
      series[static_cast<std::size_t>(i)].values.push_back(kalman.weights()[i]);
      series[static_cast<std::size_t>(i + 3)].values.push_back(one_shot.weights()[i]);
      row[std::string("c_") + names[static_cast<std::size_t>(i)]] =
          measurements[static_cast<std::size_t>(d)].c[static_cast<std::size_t>(i)];
      row[std::string("kalman_") + names[static_cast<std::size_t>(i)]] = kalman.weights()[i];
      row[std::string("eq5_") + names[static_cast<std::size_t>(i)]] = one_shot.weights()[i];
    }
    rows.push_back(row);
  }
  const std::string png = (fs::path(out_dir) / "weights_demo.png").string();
  const std::string js = (fs::path(out_dir) / "weights_demo.json").string();
  if (!cv::imwrite(png, plotWeights(series, detections))) {
    std::cerr << "saccade-bench weights-demo: cannot write '" << png << "'\n";
    return 73;
  }
  std::ofstream(js) << rows.dump(1) << "\n";
  std::cout << "wrote " << png << " and " << js << "\n";
  return 0;
}

// ---- perf attention ----------------------------------------------------------------------------

int perfAttention(const std::string& image_path, int reps, bool json) {
  const cv::Mat img = cv::imread(image_path, cv::IMREAD_COLOR);
  if (img.empty()) {
    std::cerr << "saccade-bench perf attention: cannot read image '" << image_path << "'\n";
    return 66;  // EX_NOINPUT
  }
  saliency::SaliencyEngine engine;
  auto r = engine.compute(img);
  if (!r) {
    std::cerr << "saccade-bench perf attention: " << image_path << ": " << saliency::toString(r.error()) << "\n";
    return 65;  // EX_DATAERR
  }
  const saliency::SaliencyMaps maps = std::move(r).value();
  AttentionParams p;
  p.strategy = Strategy::B1T1K1;
  attention::ObjectMap om(p);
  TopDown td(p);
  std::size_t candidates = 0;
  bool ok = true;
  // One cycle as the search runs it after a verified target: object map from the saliency map,
  // the candidate list, the contributions of the target (the first candidate's box, as the
  // verifier's quadrilateral would give it) and one Kalman step.
  auto cycle = [&] {
    om.setSaliency(maps);
    const auto cs = om.allCandidates();
    candidates = cs.size();
    if (cs.empty()) {
      ok = false;
      return;
    }
    const cv::Rect2d& b = cs.front().bbox_input;
    const std::array<cv::Point2f, 4> quad{cv::Point2f(b.x, b.y), cv::Point2f(b.x + b.width - 1, b.y),
                                          cv::Point2f(b.x + b.width - 1, b.y + b.height - 1),
                                          cv::Point2f(b.x, b.y + b.height - 1)};
    const auto k = attention::contributionsFromPolygon(maps, quad);
    if (!k) {
      ok = false;
      return;
    }
    td.onTarget(k.value());
  };
  const auto total = timeRuns(50, reps, cycle);
  // The parts alone, for the table.
  const auto t_map = timeRuns(20, reps, [&] {
    om.setSaliency(maps);
    candidates = om.allCandidates().size();
  });
  const auto first = om.allCandidates();
  const auto t_contrib = timeRuns(20, reps, [&] { (void)attention::contributionsFromCandidate(maps, first.front()); });
  const auto k = attention::contributionsFromCandidate(maps, first.front()).value();
  const auto t_kalman = timeRuns(20, reps, [&] { td.onTarget(k); });
  if (!ok) {
    std::cerr << "saccade-bench perf attention: " << image_path << ": no candidate or no contributions\n";
    return 65;
  }
  nlohmann::json out{
      {"image", fs::path(image_path).filename().string()},
      {"input", {img.cols, img.rows}},
      {"map", {maps.saliency.cols, maps.saliency.rows}},
      {"candidates", candidates},
      {"reps", reps},
      {"cycle_ms_median", median(total)},
      {"cycle_ms_p90", percentile(total, 0.9)},
      {"object_map_ms_median", median(t_map)},
      {"contributions_ms_median", median(t_contrib)},
      {"kalman_ms_median", median(t_kalman)},
      {"target_ms", 0.2},
  };
  if (json) {
    std::cout << out.dump() << "\n";
  } else {
    std::cout << std::fixed << std::setprecision(4) << "attention cycle on " << out["image"].get<std::string>() << " ("
              << maps.saliency.cols << "x" << maps.saliency.rows << " maps, " << candidates << " candidates): median "
              << median(total) << " ms, p90 " << percentile(total, 0.9) << " ms (target 0.2 ms)\n  object map "
              << median(t_map) << " ms, contributions " << median(t_contrib) << " ms, Kalman step " << median(t_kalman)
              << " ms\n";
  }
  return 0;
}

const Registrar weights_demo{{"", "weights-demo",
                              "plot the CM weights over scripted detections, with and without the Kalman filter",
                              [](CLI::App& sub) {
                                auto out = std::make_shared<std::string>("docs/img");
                                auto n = std::make_shared<int>(12);
                                sub.add_option("--out", *out, "output folder")->required();
                                sub.add_option("--detections", *n, "number of detections")->check(CLI::Range(2, 100));
                                sub.callback([=] { setExitCode(weightsDemo(*out, *n)); });
                              }}};

const Registrar perf_attention{
    {"perf", "attention", "object map + contributions + Kalman step per cycle", [](CLI::App& sub) {
       auto json = std::make_shared<bool>(false);
       auto image = std::make_shared<std::string>(bench::benchImage());
       auto reps = std::make_shared<int>(2000);
       sub.add_flag("--json", *json, "print one JSON object");
       sub.add_option("--image", *image, "input image");
       sub.add_option("--reps", *reps, "timed repetitions")->check(CLI::Range(1, 1000000));
       sub.callback([=] { setExitCode(perfAttention(*image, *reps, *json)); });
     }}};

}  // namespace
}  // namespace saccade::bench
