// saccade-calib: calibrates the head's cameras from chessboard images (docs/calibration.md).
//   saccade-calib stereo --left 'img/left*.jpg' --right 'img/right*.jpg' --board 9x6 --square 0.025
//                        -o stereo.yaml --out out/calib
//   saccade-calib stereo -c saccaded.yaml --capture 15 --save pairs/ --square 0.025 -o stereo.yaml
// takes the pairs live from the configured wide cameras instead (capture.h), writing them to
// pairs/ first.
// finds the board in every pair, calibrates both cameras and the pair, rectifies, prints the
// quality (reprojection RMS, epipolar error, vertical disparity after rectification), writes the
// daemon's camera.rectification block, and with --out pictures of each rectified pair.
//   saccade-calib head -c saccaded.yaml --board 5x4 --square 0.04 -o head.yaml --out out/head
// drives the configured PTU over each board the wide pair sees, fits the telephoto's and the
// PTU's place in the head (head.cpp) and writes the daemon's head: block.
//   saccade-calib board --board 5x4 --square-px 100 -o board.png   (a board to print)
// Exit codes: 0 done, 64 bad usage, 65 too few usable pairs or unreadable images, 69 a device
// failed, 73 cannot write, 78 bad configuration.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <glob.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "calib/board.h"
#include "calib/stereo_calib.h"
#include "camera/camera_yaml.h"
#include "camera/rectifier.h"
#include "capture.h"
#include "config/config.h"
#include "devices/devices.h"
#include "head.h"
#include "sim/world.h"

namespace fs = std::filesystem;
using saccade::calib::BoardSpec;
using saccade::calib::CornerPair;
using saccade::calib::Detector;

namespace {

constexpr int kUsage = 64, kData = 65, kUnavailable = 69, kCantCreate = 73, kConfig = 78;

std::vector<std::string> globSorted(const std::string& pattern) {
  glob_t g{};
  std::vector<std::string> out;
  if (::glob(pattern.c_str(), 0, nullptr, &g) == 0)
    for (std::size_t i = 0; i < g.gl_pathc; ++i) out.emplace_back(g.gl_pathv[i]);
  ::globfree(&g);
  return out;  // glob(3) sorts
}

// --list: OpenCV's image list (XML or YAML with an "imagelist" sequence: left, right, left, ...)
// or a text file with "left right" per line (# comments). Paths are relative to the list's folder.
std::vector<std::pair<std::string, std::string>> readList(const std::string& path, std::string& error) {
  std::vector<std::string> names;
  const fs::path dir = fs::path(path).parent_path();
  const std::string ext = fs::path(path).extension().string();
  if (ext == ".xml" || ext == ".yaml" || ext == ".yml") {
    cv::FileStorage fsr(path, cv::FileStorage::READ);
    if (!fsr.isOpened()) {
      error = path + ": cannot be read as an OpenCV image list";
      return {};
    }
    const cv::FileNode n = fsr.getFirstTopLevelNode();
    if (n.type() != cv::FileNode::SEQ) {
      error = path + ": expected a sequence of image names (imagelist)";
      return {};
    }
    for (const auto& item : n) names.push_back(static_cast<std::string>(item));
  } else {
    std::ifstream in(path);
    if (!in) {
      error = path + ": cannot be opened";
      return {};
    }
    std::string line;
    while (std::getline(in, line)) {
      if (const auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
      std::istringstream ls(line);
      std::string a, b;
      if (!(ls >> a)) continue;
      if (!(ls >> b)) {
        error = path + ": line \"" + line + "\" needs two paths, left and right";
        return {};
      }
      names.push_back(a);
      names.push_back(b);
    }
  }
  if (names.size() % 2) {
    error = path + ": " + std::to_string(names.size()) + " images: expected left, right pairs";
    return {};
  }
  std::vector<std::pair<std::string, std::string>> pairs;
  auto resolve = [&](const std::string& p) { return fs::path(p).is_absolute() ? p : (dir / p).string(); };
  for (std::size_t i = 0; i < names.size(); i += 2) pairs.emplace_back(resolve(names[i]), resolve(names[i + 1]));
  return pairs;
}

bool parseBoard(const std::string& s, cv::Size& out) {
  int w = 0, h = 0;
  char x = 0;
  std::istringstream in(s);
  if (!(in >> w >> x >> h) || (x != 'x' && x != 'X') || w < 2 || h < 2) return false;
  out = cv::Size(w, h);
  return true;
}

// The rectified pair side by side, with a horizontal line every 24 px (a row through both
// images) and the board's corners as the rectification puts them: small circles.
cv::Mat rectifiedPicture(const saccade::camera::StereoRectifier& rect, const cv::Mat& l, const cv::Mat& r,
                         const std::vector<cv::Point2f>& cl, const std::vector<cv::Point2f>& cr) {
  cv::Mat ol, orr;  // l and r are BGR
  rect.apply(0, l, ol);
  rect.apply(1, r, orr);
  cv::Mat pair;
  cv::hconcat(ol, orr, pair);
  for (int y = 12; y < pair.rows; y += 24) cv::line(pair, {0, y}, {pair.cols - 1, y}, {0, 200, 0}, 1, cv::LINE_AA);
  for (const auto& p : cl) cv::circle(pair, p, 3, {0, 0, 255}, 1, cv::LINE_AA);
  for (const auto& p : cr)
    cv::circle(pair, p + cv::Point2f(static_cast<float>(ol.cols), 0), 3, {255, 0, 0}, 1, cv::LINE_AA);
  return pair;
}

struct StereoArgs {
  std::string left_glob, right_glob, list, board = "9x6", output, out_dir, detector = "sector";
  std::string config;  // --capture: saccaded's configuration, whose wide cameras are used
  saccade::calib_tool::CaptureOptions capture{0};
  double square = 0;
  int coefficients = 5;
  double alpha = 0;
  double reject_k = 5;
  bool json = false;
};

using Pairs = std::vector<std::pair<std::string, std::string>>;

// The image pairs --list or --left/--right name; -1, or the exit code.
int collectPairs(const StereoArgs& a, Pairs& pairs) {
  if (!a.list.empty()) {
    std::string error;
    pairs = readList(a.list, error);
    if (!error.empty()) {
      std::cerr << "saccade-calib: --list " << error << "\n";
      return kData;
    }
  } else {
    const auto l = globSorted(a.left_glob), r = globSorted(a.right_glob);
    if (l.size() != r.size() || l.empty()) {
      std::cerr << "saccade-calib: --left matches " << l.size() << " files and --right " << r.size()
                << ": expected the same number, at least one (quote the patterns)\n";
      return kData;
    }
    for (std::size_t i = 0; i < l.size(); ++i) pairs.emplace_back(l[i], r[i]);
  }
  return -1;
}

// The board in both images of each pair; pairs without it are skipped (and named). -1, or the
// exit code.
int findCorners(const Pairs& pairs, const BoardSpec& board, Detector detector, std::vector<CornerPair>& views,
                std::vector<std::size_t>& used, cv::Size& size) {
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const cv::Mat l = cv::imread(pairs[i].first, cv::IMREAD_GRAYSCALE);
    const cv::Mat r = cv::imread(pairs[i].second, cv::IMREAD_GRAYSCALE);
    if (l.empty() || r.empty()) {
      std::cerr << "saccade-calib: cannot read " << (l.empty() ? pairs[i].first : pairs[i].second) << "\n";
      return kData;
    }
    if (size.empty()) size = l.size();
    if (l.size() != size || r.size() != size) {
      std::cerr << "saccade-calib: " << pairs[i].first << " and " << pairs[i].second << " are not both " << size.width
                << "x" << size.height << " like the first pair\n";
      return kData;
    }
    auto cl = saccade::calib::findBoard(l, board, detector);
    auto cr = saccade::calib::findBoard(r, board, detector);
    if (!cl || !cr) {
      std::fprintf(stderr, "  %s | %s: board not found in %s, pair skipped\n", pairs[i].first.c_str(),
                   pairs[i].second.c_str(),
                   !cl && !cr ? "either"
                   : !cl      ? "left"
                              : "right");
      continue;
    }
    saccade::calib::alignCornerOrder(*cl, *cr);
    views.push_back({*cl, *cr});
    used.push_back(i);
  }
  return -1;
}

// --out: each used pair rectified, with its corners, and the report. -1, or the exit code.
int writePictures(const StereoArgs& a, const Pairs& pairs, const std::vector<CornerPair>& views,
                  const std::vector<std::size_t>& used, const saccade::calib::StereoCalibration& c,
                  const nlohmann::json& report) {
  if (a.out_dir.empty()) return -1;
  std::error_code ec;
  fs::create_directories(a.out_dir, ec);
  const saccade::camera::StereoRectifier rect(c);
  for (std::size_t k = 0; k < views.size(); ++k) {
    const auto& [lp, rp] = pairs[used[k]];
    const cv::Mat l = cv::imread(lp, cv::IMREAD_COLOR), r = cv::imread(rp, cv::IMREAD_COLOR);
    const cv::Mat pic = rectifiedPicture(rect, l, r, saccade::calib::rectifyPoints(c, 0, views[k].left),
                                         saccade::calib::rectifyPoints(c, 1, views[k].right));
    const std::string name = (fs::path(a.out_dir) / ("rectified_" + fs::path(lp).stem().string() + ".png")).string();
    if (!cv::imwrite(name, pic, {cv::IMWRITE_PNG_COMPRESSION, 9})) {
      std::cerr << "saccade-calib: cannot write " << name << "\n";
      return kCantCreate;
    }
  }
  std::ofstream(fs::path(a.out_dir) / "report.json") << report.dump(2) << "\n";
  if (!a.json) std::printf("wrote %zu rectified pairs and report.json to %s\n", views.size(), a.out_dir.c_str());
  return -1;
}

// --capture: pairs from the configured wide cameras, saved under --save. -1, or the exit code.
int capturePairs(const StereoArgs& a, const BoardSpec& board, Detector detector, Pairs& pairs) {
  saccade::daemon::Config config;
  try {
    config = saccade::daemon::loadConfig(a.config);
  } catch (const std::exception& e) {
    std::cerr << "saccade-calib: " << e.what() << "\n";
    return kConfig;
  }
  // The calibration needs the images as the cameras see them, not as a calibration rectifies them.
  config.camera.rig.rectification.reset();
  config.camera.rig.left.rectification.reset();
  if (config.camera.rig.right) config.camera.rig.right->rectification.reset();
  saccade::daemon::Devices devices;
  if (auto e = saccade::daemon::makeDevices(config, devices, {}); !e.empty()) {
    std::cerr << "saccade-calib: devices: " << e << "\n";
    return kUnavailable;
  }
  if (!devices.wide) {
    std::cerr << "saccade-calib: " << a.config << " gives no wide cameras\n";
    return kConfig;
  }
  if (auto e = devices.wide->open(); !e.empty()) {
    std::cerr << "saccade-calib: wide cameras: " << e << "\n";
    return kUnavailable;
  }
  const auto size = devices.wide->size();
  if (!a.json)
    std::printf(
        "capturing %d pairs of %dx%d from %s into %s: hold the %dx%d board still where both cameras see "
        "it, then move and tilt it (%.0f s at most)\n",
        a.capture.pairs, size.width, size.height, a.config.c_str(), a.capture.save_dir.c_str(), board.inner.width,
        board.inner.height, a.capture.timeout_s);
  const auto got =
      saccade::calib_tool::captureBoardPairs(*devices.wide, board, detector, a.capture, a.json ? nullptr : stdout);
  devices.wide->requestStop();
  if (!got.error.empty()) {
    std::cerr << "saccade-calib: capture: " << got.error << "\n";
    return got.error.rfind("wide cameras", 0) == 0 ? kUnavailable : kCantCreate;
  }
  if (static_cast<int>(got.pairs.size()) < a.capture.pairs)
    std::fprintf(stderr,
                 "saccade-calib: capture: %zu of %d pairs kept from %ld grabbed: the board was in both images "
                 "in %ld, moving in %ld of those and too near a kept pose in %ld\n",
                 got.pairs.size(), a.capture.pairs, got.frames, got.boards, got.moving, got.repeats);
  pairs = got.pairs;
  return -1;
}

int runStereo(const StereoArgs& a) {
  BoardSpec board;
  if (!parseBoard(a.board, board.inner)) {
    std::cerr << "saccade-calib: --board " << a.board << ": expected COLSxROWS inner corners, e.g. 9x6\n";
    return kUsage;
  }
  board.square = a.square;
  const Detector detector = a.detector == "classic" ? Detector::Classic : Detector::Sector;
  Pairs pairs;
  if (a.capture.pairs > 0) {
    if (int rc = capturePairs(a, board, detector, pairs); rc >= 0) return rc;
  } else if (int rc = collectPairs(a, pairs); rc >= 0) {
    return rc;
  }
  std::vector<CornerPair> views;
  std::vector<std::size_t> used;  // index into pairs
  cv::Size size;
  nlohmann::json report = {{"pairs", nlohmann::json::array()}};
  if (int rc = findCorners(pairs, board, detector, views, used, size); rc >= 0) return rc;
  if (views.size() < 3) {
    std::cerr << "saccade-calib: the board was found in " << views.size() << " of " << pairs.size()
              << " pairs; at least 3 are needed (10-20 at varied distances and tilts are better)\n";
    return kData;
  }
  saccade::calib::StereoCalibOptions opt;
  opt.distortion_coefficients = a.coefficients;
  opt.alpha = a.alpha;
  opt.reject_k = a.reject_k;
  const auto res = saccade::calib::calibrateStereo(views, board, size, opt);
  const auto& c = res.calibration;
  const auto& rej = res.rejected;
  for (std::size_t k = 0; k < views.size(); ++k) {
    const auto& [lp, rp] = pairs[used[k]];
    const auto out = std::find_if(rej.views.begin(), rej.views.end(), [&](const auto& v) { return v.view == k; });
    nlohmann::json corners = nlohmann::json::array();
    CornerPair kept;
    for (std::size_t i = 0; i < views[k].left.size(); ++i) {
      const auto r = std::find_if(rej.corners.begin(), rej.corners.end(),
                                  [&](const auto& rc) { return rc.view == k && rc.corner == static_cast<int>(i); });
      if (r == rej.corners.end()) {
        kept.left.push_back(views[k].left[i]);
        kept.right.push_back(views[k].right[i]);
        continue;
      }
      const int col = r->corner % board.inner.width, row = r->corner / board.inner.width;
      corners.push_back({{"corner", r->corner}, {"column", col}, {"row", row}, {"dy_px", r->dy_px}});
      if (!a.json)
        std::printf(
            "  %s | %s: corner %d (column %d, row %d) left out: rectified dy %.3f px, median %.3f, limit %.3f\n",
            lp.c_str(), rp.c_str(), r->corner, col, row, r->dy_px, rej.dy_median_px, rej.dy_limit_px);
    }
    const auto dy = saccade::calib::verticalDisparity(c, {out == rej.views.end() ? kept : views[k]});
    nlohmann::json entry = {{"left", lp},
                            {"right", rp},
                            {"rms_px", res.per_view_rms_px[k]},
                            {"vertical_disparity_mean_px", dy.mean_px},
                            {"vertical_disparity_max_px", dy.max_px},
                            {"rejected", out != rej.views.end()},
                            {"rejected_corners", corners}};
    if (out != rej.views.end()) entry["rejected_because"] = out->reason;
    report["pairs"].push_back(entry);
    if (a.json) continue;
    if (out != rej.views.end())
      std::printf("  %s | %s: left out: %s (rms %.3f px in the first calibration)\n", lp.c_str(), rp.c_str(),
                  out->reason.c_str(), res.per_view_rms_px[k]);
    else
      std::printf("  %s | %s: rms %.3f px, rectified |dy| mean %.3f max %.3f px over %zu corners\n", lp.c_str(),
                  rp.c_str(), res.per_view_rms_px[k], dy.mean_px, dy.max_px, kept.left.size());
  }
  const std::size_t used_pairs = views.size() - rej.views.size();
  const double hfov = saccade::calib::rectifiedHfovDeg(c);
  report["used_pairs"] = used_pairs;
  report["rejected_pairs"] = rej.views.size();
  report["rejected_corners"] = rej.corners.size();
  report["rejection_rounds"] = rej.rounds;
  report["rejection_dy_limit_px"] = rej.dy_limit_px;
  report["rejection_rms_limit_px"] = rej.rms_limit_px;
  report["given_pairs"] = pairs.size();
  report["image_size"] = {size.width, size.height};
  report["rms_left_px"] = res.rms_left_px;
  report["rms_right_px"] = res.rms_right_px;
  report["rms_stereo_px"] = res.rms_stereo_px;
  report["epipolar_mean_px"] = res.epipolar.mean_px;
  report["epipolar_max_px"] = res.epipolar.max_px;
  report["vertical_disparity_mean_px"] = res.rectified.mean_px;
  report["vertical_disparity_max_px"] = res.rectified.max_px;
  report["vertical_disparity_all_mean_px"] = res.rectified_all.mean_px;
  report["vertical_disparity_all_max_px"] = res.rectified_all.max_px;
  report["baseline"] = c.baseline();  // in the unit of --square (metres)
  report["baseline_squares"] = c.baseline() / board.square;
  report["rectified_focal_px"] = c.rectifiedFocal();
  report["rectified_hfov_deg"] = hfov;
  report["left"] = {
      {"fx", c.K1(0, 0)}, {"fy", c.K1(1, 1)}, {"cx", c.K1(0, 2)}, {"cy", c.K1(1, 2)}, {"distortion", c.D1}};
  report["right"] = {
      {"fx", c.K2(0, 0)}, {"fy", c.K2(1, 1)}, {"cx", c.K2(0, 2)}, {"cy", c.K2(1, 2)}, {"distortion", c.D2}};
  report["translation"] = {c.T[0], c.T[1], c.T[2]};

  char summary[640];
  std::snprintf(summary, sizeof summary,
                "%zu of %zu pairs, %dx%d board, square %g; outliers left out: corners %zu, pairs %zu; "
                "reprojection RMS %.3f px (left %.3f, right %.3f); epipolar error mean %.3f max %.3f px; rectified "
                "vertical disparity mean %.3f max %.3f px (every corner: mean %.3f max %.3f); baseline %.4g squares "
                "= %.5g m (at --square %g m); rectified f %.1f px, hfov %.2f deg",
                used_pairs, pairs.size(), board.inner.width, board.inner.height, board.square, rej.corners.size(),
                rej.views.size(), res.rms_stereo_px, res.rms_left_px, res.rms_right_px, res.epipolar.mean_px,
                res.epipolar.max_px, res.rectified.mean_px, res.rectified.max_px, res.rectified_all.mean_px,
                res.rectified_all.max_px, c.baseline() / board.square, c.baseline(), board.square, c.rectifiedFocal(),
                hfov);
  if (a.json)
    std::cout << report.dump(2) << "\n";
  else
    std::printf("%s\n", summary);

  std::ostringstream yaml;
  yaml << "# saccade-calib stereo: " << summary << "\n"
       << "# Merge into saccaded's configuration (docs/calibration.md). The daemon rectifies every wide pair\n"
       << "# with it and takes head.wide.baseline_m = |translation_m| (" << c.baseline()
       << ") and head.wide.hfov_deg = the rectified field of view (" << hfov << ") from it.\n"
       << "camera:\n"
       << saccade::camera::rectificationYaml(c, 2);
  if (a.output.empty()) {
    if (!a.json) std::cout << yaml.str();
  } else {
    std::ofstream out(a.output);
    out << yaml.str();
    if (!out) {
      std::cerr << "saccade-calib: cannot write " << a.output << "\n";
      return kCantCreate;
    }
    if (!a.json) std::printf("wrote %s\n", a.output.c_str());
  }
  if (int rc = writePictures(a, pairs, views, used, c, report); rc >= 0) return rc;
  return 0;
}

CLI::App* addHeadCommand(CLI::App& app, saccade::calib_tool::HeadArgs& h) {
  CLI::App* head = app.add_subcommand(
      "head", "the telephoto's and the PTU's place in the head: drives the PTU over the boards the wide pair sees");
  head->add_option("-c,--config", h.config, "saccaded's configuration (its devices and starting head: values)")
      ->required();
  head->add_option("--board", h.board, "inner corners, COLSxROWS, COLS + ROWS odd")->capture_default_str();
  head->add_option("--square", h.square, "side of one square in metres")->required()->check(CLI::PositiveNumber);
  head->add_option("--max-boards", h.max_boards, "boards looked for in the wide image")
      ->check(CLI::Range(2, 64))
      ->capture_default_str();
  head->add_option("--pattern", h.pattern, "PTU poses per board: N x N around its centre")
      ->check(CLI::Range(1, 9))
      ->capture_default_str();
  head->add_option("--step-pan", h.step_pan_deg, "pattern spacing in pan, degrees")->capture_default_str();
  head->add_option("--step-tilt", h.step_tilt_deg, "pattern spacing in tilt, degrees")->capture_default_str();
  head->add_option("--settle", h.settle_s, "wait after each arrival, seconds")
      ->check(CLI::Range(0.0, 30.0))
      ->capture_default_str();
  head->add_flag("--fix-tele-fov", h.fix_tele_fov, "keep head.telephoto.hfov_deg as configured");
  head->add_option("-o,--output", h.output, "write the head: YAML here (default: stdout)");
  head->add_option("--out", h.out_dir, "folder for pictures of the boards found and report.json");
  head->add_flag("--json", h.json, "print the report as JSON instead of text");
  return head;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"saccade-calib: calibration of the head's cameras (docs/calibration.md)"};
  app.require_subcommand(1);
  StereoArgs s;
  CLI::App* stereo = app.add_subcommand(
      "stereo", "the wide stereo pair from chessboard pairs: intrinsics, distortion, R, T, rectification");
  auto* lg = stereo->add_option("--left", s.left_glob, "glob of the left images (quoted), sorted to pair with --right");
  auto* rg = stereo->add_option("--right", s.right_glob, "glob of the right images (quoted)");
  auto* li = stereo->add_option("--list", s.list,
                                "image list instead: OpenCV's XML/YAML imagelist (left, right, ...) or text lines "
                                "'left right'; paths relative to the list");
  auto* cfg = stereo->add_option("-c,--config", s.config,
                                 "with --capture: saccaded's configuration, whose wide cameras (camera.left, "
                                 "camera.right) are used");
  auto* cap = stereo
                  ->add_option("--capture", s.capture.pairs,
                               "take this many board pairs live from the configured wide cameras instead of files")
                  ->check(CLI::Range(3, 100));
  auto* save = stereo->add_option("--save", s.capture.save_dir, "with --capture: write the pairs taken here (PNG)");
  stereo
      ->add_option("--min-motion", s.capture.min_motion_px,
                   "with --capture: mean corner distance in px from every pose kept so far")
      ->check(CLI::Range(1.0, 1000.0))
      ->capture_default_str();
  stereo->add_option("--capture-timeout", s.capture.timeout_s, "with --capture: give up after this many seconds")
      ->check(CLI::Range(1.0, 86400.0))
      ->capture_default_str();
  lg->needs(rg);
  rg->needs(lg);
  li->excludes(lg)->excludes(rg);
  cap->needs(cfg)->needs(save)->excludes(lg)->excludes(rg)->excludes(li);
  cfg->needs(cap);
  save->needs(cap);
  stereo->add_option("--board", s.board, "inner corners, COLSxROWS")->capture_default_str();
  stereo->add_option("--square", s.square, "side of one square in metres (the baseline comes out in this unit)")
      ->required()
      ->check(CLI::PositiveNumber);
  stereo->add_option("--distortion", s.coefficients, "distortion coefficients: 4, 5 (k1 k2 p1 p2 k3) or 8 (rational)")
      ->check(CLI::IsMember({4, 5, 8}))
      ->capture_default_str();
  stereo->add_option("--alpha", s.alpha, "rectification scaling: 0 valid pixels only, 1 all source pixels")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  stereo
      ->add_option("--reject", s.reject_k,
                   "leave out corners and pairs this many robust sd (1.4826 MAD) off the median, and recalibrate; "
                   "0 keeps all")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  stereo->add_option("--detector", s.detector, "corner detector: sector (findChessboardCornersSB) or classic")
      ->check(CLI::IsMember({"sector", "classic"}))
      ->capture_default_str();
  stereo->add_option("-o,--output", s.output, "write the camera.rectification YAML here (default: stdout)");
  stereo->add_option("--out", s.out_dir, "folder for pictures of the rectified pairs and report.json");
  stereo->add_flag("--json", s.json, "print the report as JSON instead of text");
  saccade::calib_tool::HeadArgs h;
  CLI::App* head = addHeadCommand(app, h);
  std::string board_spec = "5x4", board_out;
  int square_px = 100;
  CLI::App* board = app.add_subcommand("board", "write a chessboard image to print (or to place in a scene)");
  board->add_option("--board", board_spec, "inner corners, COLSxROWS")->capture_default_str();
  board->add_option("--square-px", square_px, "pixels per square")->check(CLI::Range(4, 1000))->capture_default_str();
  board->add_option("-o,--output", board_out, "the PNG to write")->required();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; every other parse error is bad usage (64), as documented.
    return app.exit(e) == 0 ? 0 : kUsage;
  }
  if (head->parsed()) {
    try {
      return saccade::calib_tool::runHead(h);
    } catch (const std::exception& e) {
      std::cerr << "saccade-calib head: " << e.what() << "\n";
      return kData;
    }
  }
  if (board->parsed()) {
    BoardSpec b;
    if (!parseBoard(board_spec, b.inner)) {
      std::cerr << "saccade-calib: --board " << board_spec << ": expected COLSxROWS inner corners\n";
      return kUsage;
    }
    if (!cv::imwrite(board_out, saccade::calib::drawBoard(b, square_px))) {
      std::cerr << "saccade-calib: cannot write " << board_out << "\n";
      return kCantCreate;
    }
    return 0;
  }
  if (stereo->parsed()) {
    if (s.list.empty() && s.left_glob.empty() && s.capture.pairs == 0) {
      std::cerr << "saccade-calib stereo: give --left and --right globs, --list, or -c with --capture\n";
      return kUsage;
    }
    try {
      return runStereo(s);
    } catch (const std::exception& e) {
      std::cerr << "saccade-calib: " << e.what() << "\n";
      return kData;
    }
  }
  return kUsage;
}
