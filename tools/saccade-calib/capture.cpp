#include "capture.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <limits>
#include <optional>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "devices/devices.h"

namespace saccade::calib_tool {

namespace fs = std::filesystem;
using Corners = std::vector<cv::Point2f>;

double boardDistance(const Corners& a, const Corners& b) {
  if (a.size() != b.size() || a.empty()) return std::numeric_limits<double>::infinity();
  double same = 0, reversed = 0;
  const std::size_t n = a.size();
  for (std::size_t i = 0; i < n; ++i) {
    same += cv::norm(a[i] - b[i]);
    reversed += cv::norm(a[i] - b[n - 1 - i]);
  }
  return std::min(same, reversed) / static_cast<double>(n);
}

namespace {

std::optional<Corners> find(const cv::Mat& bgr, const calib::BoardSpec& board, calib::Detector detector,
                            cv::Mat& grey) {
  if (bgr.channels() == 3)
    cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  else
    grey = bgr;
  return calib::findBoard(grey, board, detector);
}

// Writes the pair as PNG (lossless: the calibration sees what the cameras delivered).
bool save(const CaptureOptions& opt, std::size_t index, const cv::Mat& l, const cv::Mat& r, CaptureResult& out) {
  char name[32];
  std::snprintf(name, sizeof name, "left_%02zu.png", index);
  const std::string lp = (fs::path(opt.save_dir) / name).string();
  std::snprintf(name, sizeof name, "right_%02zu.png", index);
  const std::string rp = (fs::path(opt.save_dir) / name).string();
  if (!cv::imwrite(lp, l) || !cv::imwrite(rp, r)) {
    out.error = "cannot write " + lp + " and " + rp;
    return false;
  }
  out.pairs.emplace_back(lp, rp);
  return true;
}

}  // namespace

CaptureResult captureBoardPairs(daemon::WideSource& wide, const calib::BoardSpec& board, calib::Detector detector,
                                const CaptureOptions& opt, std::FILE* log) {
  CaptureResult out;
  std::error_code ec;
  fs::create_directories(opt.save_dir, ec);
  if (ec) {
    out.error = "cannot create " + opt.save_dir + ": " + ec.message();
    return out;
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(opt.timeout_s);
  std::vector<Corners> kept;        // left corners of every kept pair
  std::optional<Corners> previous;  // left corners in the pair grabbed just before, if found
  cv::Mat left, right, grey_l, grey_r;
  while (static_cast<int>(out.pairs.size()) < opt.pairs && std::chrono::steady_clock::now() < deadline &&
         (opt.max_frames <= 0 || out.frames < opt.max_frames)) {
    std::int64_t stamp = 0;
    const auto r = wide.grab(left, right, stamp, 0.0, daemon::Ms(3000));
    if (r == camera::GrabResult::Timeout || r == camera::GrabResult::Disconnected) continue;
    if (r != camera::GrabResult::Ok) {
      out.error = "wide cameras: " + wide.lastError();
      break;
    }
    ++out.frames;
    auto cl = find(left, board, detector, grey_l);
    std::optional<Corners> cr;
    if (cl) cr = find(right, board, detector, grey_r);
    const std::optional<Corners> before = std::move(previous);
    previous = cl;
    if (!cl || !cr) continue;
    ++out.boards;
    if (!before || boardDistance(*cl, *before) > opt.still_px) {
      ++out.moving;
      continue;
    }
    double nearest = std::numeric_limits<double>::infinity();
    for (const auto& k : kept) nearest = std::min(nearest, boardDistance(*cl, k));
    if (nearest < opt.min_motion_px) {
      ++out.repeats;
      continue;
    }
    if (!save(opt, out.pairs.size() + 1, left, right, out)) break;
    kept.push_back(*cl);
    if (log) {
      if (kept.size() == 1)
        std::fprintf(log, "  pair 1 of %d kept; now move and tilt the board\n", opt.pairs);
      else
        std::fprintf(log, "  pair %zu of %d kept (board %.0f px from the nearest kept pose)\n", kept.size(), opt.pairs,
                     nearest);
      std::fflush(log);
    }
  }
  return out;
}

}  // namespace saccade::calib_tool
