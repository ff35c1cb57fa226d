#include "head.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "calib/board.h"
#include "calib/head_calib.h"
#include "head_rig.h"

namespace saccade::calib_tool {
namespace {

namespace fs = std::filesystem;
using calib::BoardSpec;
using Corners = std::vector<cv::Point2f>;
constexpr int kData = 65, kUnavailable = 69, kCantCreate = 73, kConfig = 78, kUsage = 64;
constexpr double kDeg = M_PI / 180.0;

cv::Mat grey(const cv::Mat& bgr) {
  cv::Mat g;
  if (bgr.channels() == 3)
    cv::cvtColor(bgr, g, cv::COLOR_BGR2GRAY);
  else
    g = bgr.clone();
  return g;
}

// Paints a found board over (its corners' hull grown by about two squares), so that the next
// search finds another one.
void paintOver(cv::Mat& g, const Corners& c) {
  cv::Point2f m(0, 0);
  for (const auto& p : c) m += p;
  m *= 1.0f / static_cast<float>(c.size());
  std::vector<cv::Point2f> hull;
  cv::convexHull(c, hull);
  std::vector<cv::Point> grown;
  for (const auto& p : hull) grown.emplace_back(m + 1.8f * (p - m));
  cv::fillConvexPoly(g, grown, cv::Scalar(128));
}

// findBoard on the image enlarged twice (a wide camera's boards have squares of 5 px, too few
// for the detectors), corners mapped back.
std::optional<Corners> findSmallBoard(const cv::Mat& g, const BoardSpec& board) {
  cv::Mat big;
  cv::resize(g, big, cv::Size(), 2, 2, cv::INTER_CUBIC);
  auto c = calib::findBoard(big, board);
  if (!c) return std::nullopt;
  for (auto& p : *c) p = (p + cv::Point2f(0.5f, 0.5f)) * 0.5f - cv::Point2f(0.5f, 0.5f);
  return c;
}

// Every board in the image, each in the board's order.
std::vector<Corners> findBoards(const cv::Mat& bgr, const BoardSpec& board, int max) {
  cv::Mat g = grey(bgr);
  const cv::Mat original = g.clone();
  std::vector<Corners> out;
  for (int k = 0; k < max; ++k) {
    auto c = findSmallBoard(g, board);
    if (!c) break;
    Corners cc = *c;
    paintOver(g, cc);
    if (calib::regularGrid(cc, board) && calib::orientToBoard(original, board, cc)) out.push_back(cc);
  }
  return out;
}

cv::Point2f centroid(const Corners& c) {
  cv::Point2f m(0, 0);
  for (const auto& p : c) m += p;
  return m * (1.0f / static_cast<float>(c.size()));
}

// A right-image board that can be the left one's: same rows, and not right of it.
bool matchesLeft(const Corners& right, const Corners& left) {
  return std::abs(right.front().y - left.front().y) <= 6 && right.front().x <= left.front().x + 1;
}

// The same board in the right image, where the left view's pose puts it. First among the boards
// found in the whole right image (right_boards, as the left ones are found): the one nearest the
// expected place. Only when none fits, a search with everything but that place masked grey: the
// mask's edge, two squares from the board, pulls the corners of 5-6 px squares by 0.1-0.2 px (RMS
// 0.13-0.24 px against 0.05-0.08 px unmasked, issue 29), which biased the boards' depths.
std::optional<Corners> findInRight(const cv::Mat& right_bgr, const std::vector<Corners>& right_boards,
                                   const BoardSpec& board, const Corners& left, double disparity) {
  const cv::Point2f expected = centroid(left) - cv::Point2f(static_cast<float>(disparity), 0);
  const cv::Rect bb = cv::boundingRect(left);
  const double spacing = static_cast<double>(bb.width) / (board.inner.width - 1);
  const Corners* best = nullptr;
  double best_d = 2 * spacing + 4 + disparity / 4;  // as far as the masked search looks
  for (const Corners& c : right_boards) {
    const double d = cv::norm(centroid(c) - expected);
    if (matchesLeft(c, left) && d < best_d) {
      best = &c;
      best_d = d;
    }
  }
  if (best) return *best;
  const cv::Mat g = grey(right_bgr);
  // The left board's box moved by its expected disparity, grown by two squares and the
  // disparity's uncertainty (a quarter of it).
  const int grow = bb.width / (board.inner.width - 1) * 2;
  const int dx = static_cast<int>(std::lround(disparity)), slack = 4 + dx / 4;
  cv::Rect roi(bb.x - dx - grow - slack, bb.y - grow, bb.width + 2 * (grow + slack), bb.height + 2 * grow);
  roi &= cv::Rect(0, 0, g.cols, g.rows);
  cv::Mat masked(g.size(), CV_8U, cv::Scalar(128));
  g(roi).copyTo(masked(roi));
  auto c = findSmallBoard(masked, board);
  if (!c || !calib::regularGrid(*c, board) || !calib::orientToBoard(g, board, *c) || !matchesLeft(*c, left))
    return std::nullopt;
  return c;
}

struct Station {
  calib::BoardStation wide;
  Eigen::Vector3d centre_head;  // board centre, head frame (from the left view)
  cv::Mat first_tele;           // the first telephoto frame with the board, for the pictures
  Corners first_corners;
};

// Aims at the board, looks around it until the telephoto finds it, and returns the reading that
// centres it (one correction step from where it was seen).
std::optional<geometry::PanTilt> centreOn(HeadRig& rig, const geometry::PanTiltKinematics& k, const BoardSpec& board,
                                          const Station& st, const HeadArgs& a) {
  const auto aim = k.inverse(st.centre_head);
  if (!aim) return std::nullopt;
  std::vector<std::pair<double, double>> offsets{{0, 0}};
  for (double r : {2.5, 5.0})
    for (int i = -1; i <= 1; ++i)
      for (int j = -1; j <= 1; ++j)
        if (i || j) offsets.emplace_back(r * i, 0.75 * r * j);
  for (const auto& [dp, dt] : offsets) {
    const geometry::PanTilt target = k.clamp({aim->pan_deg + dp, aim->tilt_deg + dt});
    cv::Mat img;
    geometry::PanTilt at;
    if (!rig.moveTo(target, a.settle_s) || !rig.position(at) || !rig.grabTele(img)) return std::nullopt;
    const auto c = calib::findBoardLarge(img, board);
    if (!c) continue;
    const cv::Point2f m = centroid(*c);
    return geometry::PanTilt{at.pan_deg + std::atan((m.x - k.telephoto.cx) / k.telephoto.fx) / kDeg,
                             at.tilt_deg - std::atan((m.y - k.telephoto.cy) / k.telephoto.fy) / kDeg};
  }
  return std::nullopt;
}

// The pattern of PTU poses around the centred reading; every frame with the whole board is a view.
bool collectViews(HeadRig& rig, const geometry::PanTiltKinematics& k, const BoardSpec& board, int index,
                  const geometry::PanTilt& centre, const HeadArgs& a, Station& st,
                  std::vector<calib::TeleView>& views) {
  const int half = a.pattern / 2;
  for (int i = -half; i <= half; ++i)
    for (int j = -half; j <= half; ++j) {
      const geometry::PanTilt target =
          k.clamp({centre.pan_deg + a.step_pan_deg * i, centre.tilt_deg + a.step_tilt_deg * j});
      cv::Mat img;
      geometry::PanTilt at;
      if (!rig.moveTo(target, a.settle_s) || !rig.position(at) || !rig.grabTele(img)) return false;
      auto c = calib::findBoardLarge(img, board);
      if (!c || !calib::regularGrid(*c, board) || !calib::orientToBoard(img, board, *c)) continue;
      views.push_back({index, at, *c});
      if (st.first_tele.empty()) {
        st.first_tele = img;
        st.first_corners = *c;
      }
    }
  return true;
}

std::string vec(const double* v, int n) {
  std::ostringstream s;
  s << "[";
  for (int i = 0; i < n; ++i) {
    char b[32];
    std::snprintf(b, sizeof b, "%.10g", std::abs(v[i]) < 1e-15 ? 0.0 : v[i]);
    s << (i ? ", " : "") << b;
  }
  return s.str() + "]";
}

// The head: block for saccaded's configuration.
std::string headYaml(const calib::HeadCalibResult& r, const std::string& summary) {
  const auto& k = r.kinematics;
  const Eigen::Vector3d o = k.base_in_head.translation(), off = k.camera_offset;
  const Eigen::Vector3d rb = geometry::rotationVectorDeg(k.base_in_head.rotation());
  const Eigen::Vector3d rc = geometry::rotationVectorDeg(k.camera_rotation);
  const double zero[2] = {k.zero.pan_deg, k.zero.tilt_deg};
  char hfov[32];
  std::snprintf(hfov, sizeof hfov, "%.10g", k.telephoto.horizontalFovDeg());
  std::ostringstream y;
  y << "# saccade-calib head: " << summary << "\n"
    << "# Merge into saccaded's configuration: its head: section (docs/calibration.md, \"Head calibration\").\n"
    << "head:\n"
    << "  telephoto:\n"
    << "    hfov_deg: " << hfov << "\n"
    << "    offset_m: " << vec(off.data(), 3) << "\n"
    << "    rotation_deg: " << vec(rc.data(), 3) << "\n"
    << "  ptu:\n"
    << "    origin_m: " << vec(o.data(), 3) << "\n"
    << "    rotation_deg: " << vec(rb.data(), 3) << "\n"
    << "    zero_deg: " << vec(zero, 2) << "\n";
  return y.str();
}

nlohmann::json sdJson(const calib::HeadSd& s) {
  auto v3 = [](const Eigen::Vector3d& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); };
  return {{"origin_m", v3(s.origin_m)},
          {"offset_m", v3(s.offset_m)},
          {"zero_deg", {s.zero_pan_deg, s.zero_tilt_deg}},
          {"tele_hfov_deg", s.tele_hfov_deg}};
}

nlohmann::json reportJson(const calib::HeadCalibResult& r, std::size_t boards, std::size_t views) {
  const auto& k = r.kinematics;
  auto v3 = [](const Eigen::Vector3d& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); };
  return {{"boards", boards},
          {"views", views},
          {"iterations", r.iterations},
          {"rms_wide_px", r.rms_wide_px},
          {"rms_tele_px", r.rms_tele_px},
          {"per_view_rms_px", r.per_view_rms_px},
          {"per_board_wide_rms_px", r.per_station_rms_px},
          {"origin_m", v3(k.base_in_head.translation())},
          {"ptu_rotation_deg", v3(geometry::rotationVectorDeg(k.base_in_head.rotation()))},
          {"zero_deg", {k.zero.pan_deg, k.zero.tilt_deg}},
          {"offset_m", v3(k.camera_offset)},
          {"tele_rotation_deg", v3(geometry::rotationVectorDeg(k.camera_rotation))},
          {"tele_hfov_deg", k.telephoto.horizontalFovDeg()},
          {"sd_origin_m", v3(r.sd.origin_m)},
          {"sd_offset_m", v3(r.sd.offset_m)},
          {"sd_zero_deg", {r.sd.zero_pan_deg, r.sd.zero_tilt_deg}},
          {"sd_tele_hfov_deg", r.sd.tele_hfov_deg},
          {"sd_covariance", sdJson(r.sd_covariance)},
          {"sd_jackknife", sdJson(r.sd_jackknife)},
          {"jackknife_boards", r.jackknife_boards}};
}

// One line of the values' standard deviations (the larger of the covariance's and the
// leave-one-board-out spread), in mm and degrees.
std::string sdLine(const calib::HeadCalibResult& r) {
  const auto& s = r.sd;
  char b[320];
  std::snprintf(b, sizeof b,
                "1 sd (larger of covariance and leave-one-board-out over %d boards): PTU origin [%.2f, %.2f, %.2f] mm, "
                "telephoto offset [%.2f, %.2f, %.2f] mm, zero [%.3f, %.3f] deg, hfov %.4f deg",
                r.jackknife_boards, 1e3 * s.origin_m.x(), 1e3 * s.origin_m.y(), 1e3 * s.origin_m.z(),
                1e3 * s.offset_m.x(), 1e3 * s.offset_m.y(), 1e3 * s.offset_m.z(), s.zero_pan_deg, s.zero_tilt_deg,
                s.tele_hfov_deg);
  return b;
}

// --out: the boards found in the wide image and in the telephoto (one frame per board), and one
// picture of both (calibration.png). false: cannot write.
bool writePictures(const std::string& dir, const cv::Mat& wide, const BoardSpec& board,
                   const std::vector<Station>& stations, const nlohmann::json& report) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  cv::Mat w = wide.clone();
  for (std::size_t s = 0; s < stations.size(); ++s) {
    cv::drawChessboardCorners(w, board.inner, stations[s].wide.left, true);
    const cv::Point2f c = centroid(stations[s].wide.left);
    cv::putText(w, std::to_string(s), c + cv::Point2f(-6, -18), cv::FONT_HERSHEY_SIMPLEX, 0.5, {0, 255, 255}, 1,
                cv::LINE_AA);
  }
  bool ok = cv::imwrite((fs::path(dir) / "wide.png").string(), w);
  // calibration.png: the wide image, then up to 8 telephoto frames at a quarter of their size.
  cv::Mat pic(720, 1280, CV_8UC3, cv::Scalar::all(30));
  cv::resize(w, pic(cv::Rect(0, 0, 640, 480)), {640, 480});
  int slot = 0;
  for (std::size_t s = 0; s < stations.size() && slot < 8; ++s) {
    if (stations[s].first_tele.empty()) continue;
    cv::Mat t = stations[s].first_tele.clone();
    cv::drawChessboardCorners(t, board.inner, stations[s].first_corners, true);
    ok = cv::imwrite((fs::path(dir) / ("tele_" + std::to_string(s) + ".png")).string(), t) && ok;
    const cv::Rect r = slot < 4 ? cv::Rect(640 + 320 * (slot % 2), 240 * (slot / 2), 320, 240)
                                : cv::Rect(320 * (slot - 4), 480, 320, 240);
    cv::Mat small;
    cv::resize(t, small, {320, 240}, 0, 0, cv::INTER_AREA);
    cv::putText(small, "board " + std::to_string(s), {8, 22}, cv::FONT_HERSHEY_SIMPLEX, 0.6, {0, 255, 255}, 1,
                cv::LINE_AA);
    small.copyTo(pic(r));
    ++slot;
  }
  ok = cv::imwrite((fs::path(dir) / "calibration.png").string(), pic) && ok;
  std::ofstream(fs::path(dir) / "report.json") << report.dump(2) << "\n";
  return ok;
}

// The wide pair's boards as stations (found in both images).
std::vector<Station> wideStations(const cv::Mat& l, const cv::Mat& r, const BoardSpec& board,
                                  const geometry::StereoRig& wide, int max_boards) {
  std::vector<Station> out;
  const std::vector<Corners> right_boards = findBoards(r, board, max_boards);
  for (const Corners& c : findBoards(l, board, max_boards)) {
    const geometry::Pose lb = calib::boardPoseInCamera(board, wide.intrinsics, c);
    const auto cr = findInRight(r, right_boards, board, c, wide.disparityFromDepth(lb.translation().z()));
    if (!cr) {
      const cv::Point2f m = centroid(c);
      std::fprintf(stderr, "  board at (%.0f, %.0f) in the left image not found in the right one: skipped\n", m.x, m.y);
      continue;
    }
    Station st;
    st.wide = {c, *cr};
    const geometry::Pose hb = wide.left_in_head * lb;
    st.centre_head = hb * Eigen::Vector3d(0.5 * board.square * (board.inner.width - 1),
                                          0.5 * board.square * (board.inner.height - 1), 0);
    out.push_back(std::move(st));
  }
  return out;
}

}  // namespace

int runHead(const HeadArgs& a) {
  BoardSpec board;
  {
    int w = 0, h = 0;
    char x = 0;
    std::istringstream in(a.board);
    if (!(in >> w >> x >> h) || (x != 'x' && x != 'X') || w < 3 || h < 2 || (w + h) % 2 == 0) {
      std::cerr << "saccade-calib head: --board " << a.board
                << ": expected COLSxROWS inner corners with COLS + ROWS odd, e.g. 5x4\n";
      return kUsage;
    }
    board.inner = {w, h};
  }
  board.square = a.square;
  daemon::Config config;
  try {
    config = daemon::loadConfig(a.config);
  } catch (const std::exception& e) {
    std::cerr << "saccade-calib head: " << e.what() << "\n";
    return kConfig;
  }
  HeadRig rig(config);
  if (!rig.error().empty()) {
    std::cerr << "saccade-calib head: " << rig.error() << "\n";
    return kUnavailable;
  }
  cv::Mat l, r, probe;
  if (!rig.grabWide(l, r) || !rig.grabTele(probe)) {
    std::cerr << "saccade-calib head: " << rig.error() << "\n";
    return kUnavailable;
  }
  geometry::StereoRig wide;
  wide.intrinsics = geometry::Intrinsics::fromHorizontalFov(l.cols, l.rows, config.head.wide_hfov_deg);
  wide.baseline_m = config.head.baseline_m;
  wide.left_in_head = geometry::Pose(Eigen::Translation3d(-0.5 * wide.baseline_m, 0, 0));
  geometry::PanTiltKinematics initial = daemon::configuredKinematics(config.head, probe.cols, probe.rows);
  initial.limits = rig.limits();
  std::vector<Station> stations = wideStations(l, r, board, wide, a.max_boards);
  std::vector<calib::TeleView> views;
  std::vector<calib::BoardStation> used;
  for (auto& st : stations) {
    const auto centre = centreOn(rig, initial, board, st, a);
    if (!rig.error().empty()) break;
    const std::size_t before = views.size();
    if (centre && !collectViews(rig, initial, board, static_cast<int>(used.size()), *centre, a, st, views)) break;
    if (!a.json) std::printf("  board %zu: %zu telephoto views\n", used.size(), views.size() - before);
    used.push_back(st.wide);
  }
  if (!rig.error().empty()) {
    std::cerr << "saccade-calib head: " << rig.error() << "\n";
    return kUnavailable;
  }
  calib::HeadCalibResult res;
  try {
    calib::HeadCalibOptions opt;
    opt.fit_tele_focal = !a.fix_tele_fov;
    res = calib::calibrateHead(board, wide, initial, used, views, opt);
  } catch (const std::invalid_argument& e) {
    std::cerr << "saccade-calib head: " << e.what() << " (boards found in the wide pair: " << stations.size() << ")\n";
    return kData;
  }
  const nlohmann::json report = reportJson(res, used.size(), views.size());
  char summary[256];
  std::snprintf(summary, sizeof summary,
                "%zu boards, %zu telephoto views, %dx%d board, square %g; reprojection RMS wide %.3f px, telephoto "
                "%.3f px",
                used.size(), views.size(), board.inner.width, board.inner.height, board.square, res.rms_wide_px,
                res.rms_tele_px);
  if (a.json)
    std::cout << report.dump(2) << "\n";
  else
    std::printf("%s\n%s\n", summary, sdLine(res).c_str());
  const std::string yaml = headYaml(res, summary);
  if (a.output.empty()) {
    if (!a.json) std::cout << yaml;
  } else {
    std::ofstream out(a.output);
    out << yaml;
    if (!out) {
      std::cerr << "saccade-calib head: cannot write " << a.output << "\n";
      return kCantCreate;
    }
    if (!a.json) std::printf("wrote %s\n", a.output.c_str());
  }
  if (!a.out_dir.empty()) {
    std::vector<Station> pics;
    for (auto& st : stations) pics.push_back(st);
    if (!writePictures(a.out_dir, l, board, pics, report)) {
      std::cerr << "saccade-calib head: cannot write the pictures in " << a.out_dir << "\n";
      return kCantCreate;
    }
  }
  return 0;
}

}  // namespace saccade::calib_tool
