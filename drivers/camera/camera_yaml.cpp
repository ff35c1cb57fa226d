#include "camera/camera_yaml.h"

#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>

#include <opencv2/core.hpp>
#include <yaml-cpp/yaml.h>

namespace saccade::camera {
namespace {

[[noreturn]] void fail(const std::string& where, const YAML::Node& at, const std::string& key, const std::string& why) {
  const auto m = at.Mark();
  std::string msg = where;
  if (m.line >= 0) msg.append(":").append(std::to_string(m.line + 1)).append(":").append(std::to_string(m.column + 1));
  msg.append(": ").append(key).append(": ").append(why);
  throw CameraConfigError(msg);
}

template <typename T>
T scalar(const std::string& where, const YAML::Node& n, const std::string& key) {
  if (!n.IsScalar()) fail(where, n, key, "expected a scalar");
  try {
    return n.as<T>();
  } catch (const YAML::Exception&) {
    fail(where, n, key, "'" + n.Scalar() + "' is not a valid value");
  }
}

CameraConfig parseOne(const YAML::Node& node, const std::string& name, const std::string& where) {
  const std::string prefix = "camera." + name;
  if (!node.IsMap()) fail(where, node, prefix, "expected a mapping");
  CameraConfig c;
  c.name = name;
  for (const auto& kv : node) {
    const std::string key = kv.first.as<std::string>();
    const YAML::Node& v = kv.second;
    const std::string k = prefix + "." + key;
    auto u32 = [&] {
      const long long x = scalar<long long>(where, v, k);
      if (x < 0 || x > 0xffffffffLL) fail(where, v, k, std::to_string(x) + " is not a non-negative 32-bit number");
      return static_cast<std::uint32_t>(x);
    };
    auto i32 = [&] { return scalar<std::int32_t>(where, v, k); };
    if (key == "device")
      c.device = scalar<std::string>(where, v, k);
    else if (key == "width")
      c.width = u32();
    else if (key == "height")
      c.height = u32();
    else if (key == "fps")
      c.fps = scalar<double>(where, v, k);
    else if (key == "format") {
      const auto f = scalar<std::string>(where, v, k);
      if (f == "mjpeg")
        c.format = PixelFormat::Mjpeg;
      else if (f == "yuyv")
        c.format = PixelFormat::Yuyv;
      else
        fail(where, v, k, "'" + f + "' is not one of mjpeg, yuyv");
    } else if (key == "buffers")
      c.buffers = u32();
    else if (key == "accept_other_size")
      c.accept_other_size = scalar<bool>(where, v, k);
    else if (key == "exposure")
      c.exposure = i32();
    else if (key == "gain")
      c.gain = i32();
    else if (key == "white_balance")
      c.white_balance = i32();
    else if (key == "watchdog_ms")
      c.watchdog_ms = u32();
    else if (key == "reopen_backoff_ms")
      c.reopen_backoff_ms = u32();
    else if (key == "reopen_backoff_max_ms")
      c.reopen_backoff_max_ms = u32();
    else if (key == "usb_reset_after")
      c.usb_reset_after = u32();
    else if (key == "max_recovery_attempts")
      c.max_recovery_attempts = u32();
    else if (key == "max_timestamp_age_ms")
      c.max_timestamp_age_ms = u32();
    else if (key == "mjpeg_strict")
      c.mjpeg_strict = scalar<bool>(where, v, k);
    else
      fail(where, kv.first, k, "unknown key");
  }
  if (const auto problems = c.validate(); !problems.empty()) fail(where, node, prefix, problems.front());
  return c;
}

// A flat list of exactly n finite numbers.
std::vector<double> numbers(const std::string& where, const YAML::Node& n, const std::string& key,
                            std::initializer_list<std::size_t> sizes, const char* what) {
  std::string want;
  for (std::size_t s : sizes) want += (want.empty() ? "" : " or ") + std::to_string(s);
  if (!n.IsSequence()) fail(where, n, key, std::string("expected a list of ") + want + " numbers (" + what + ")");
  bool ok = false;
  for (std::size_t s : sizes) ok = ok || n.size() == s;
  if (!ok) fail(where, n, key, "expected " + want + " numbers (" + what + "), got " + std::to_string(n.size()));
  std::vector<double> v;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const std::string k = key + "[" + std::to_string(i) + "]";
    const double x = scalar<double>(where, n[i], k);
    if (!std::isfinite(x)) fail(where, n[i], k, "not a finite number");
    v.push_back(x);
  }
  return v;
}

cv::Matx33d rotation(const std::string& where, const YAML::Node& n, const std::string& key) {
  const auto v = numbers(where, n, key, {9}, "a 3x3 rotation, row by row");
  const cv::Matx33d R(v.data());
  const double off = cv::norm(R * R.t() - cv::Matx33d::eye(), cv::NORM_INF);
  if (off > 1e-6 || cv::determinant(R) < 0)
    fail(where, n, key,
         "not a rotation (R R^T differs from I by " + std::to_string(off) + ", det " +
             std::to_string(cv::determinant(R)) + ")");
  return R;
}

struct Side {
  cv::Matx33d K, R;
  std::vector<double> D;
  cv::Matx34d P;
};

Side parseSide(const std::string& where, const YAML::Node& node, const std::string& prefix, cv::Size size) {
  if (!node.IsMap())
    fail(where, node, prefix, "expected a mapping with camera_matrix, distortion, rectification, projection");
  for (const auto& kv : node) {
    const std::string key = kv.first.as<std::string>();
    if (key != "camera_matrix" && key != "distortion" && key != "rectification" && key != "projection")
      fail(where, kv.first, prefix + "." + key, "unknown key (camera_matrix, distortion, rectification, projection)");
  }
  for (const char* key : {"camera_matrix", "distortion", "rectification", "projection"})
    if (!node[key]) fail(where, node, prefix + "." + key, "missing");
  Side s;
  {
    const std::string k = prefix + ".camera_matrix";
    const auto v = numbers(where, node["camera_matrix"], k, {9}, "fx 0 cx 0 fy cy 0 0 1");
    s.K = cv::Matx33d(v.data());
    if (!(s.K(0, 0) > 0) || !(s.K(1, 1) > 0)) fail(where, node["camera_matrix"], k, "fx and fy must be positive");
    if (s.K(1, 0) != 0 || s.K(2, 0) != 0 || s.K(2, 1) != 0 || s.K(2, 2) != 1)
      fail(where, node["camera_matrix"], k, "expected [fx, s, cx, 0, fy, cy, 0, 0, 1]");
    if (s.K(0, 2) < 0 || s.K(0, 2) > size.width || s.K(1, 2) < 0 || s.K(1, 2) > size.height)
      fail(where, node["camera_matrix"], k, "the principal point lies outside the image");
  }
  s.D = numbers(where, node["distortion"], prefix + ".distortion", {4, 5, 8, 12, 14},
                "k1 k2 p1 p2 [k3 [k4 k5 k6 [s1..s4 [tx ty]]]], OpenCV's order");
  s.R = rotation(where, node["rectification"], prefix + ".rectification");
  {
    const std::string k = prefix + ".projection";
    const auto v = numbers(where, node["projection"], k, {12}, "a 3x4 projection, row by row");
    s.P = cv::Matx34d(v.data());
    if (!(s.P(0, 0) > 0) || std::abs(s.P(1, 1) - s.P(0, 0)) > 1e-9 * s.P(0, 0) || s.P(0, 1) != 0 || s.P(1, 0) != 0 ||
        s.P(2, 0) != 0 || s.P(2, 1) != 0 || s.P(2, 2) != 1 || s.P(2, 3) != 0)
      fail(where, node["projection"], k,
           "expected [f, 0, cx, tx, 0, f, cy, ty, 0, 0, 1, 0] with f > 0 (cv::stereoRectify)");
  }
  return s;
}

}  // namespace

calib::StereoCalibration parseRectification(const YAML::Node& node, const std::string& where) {
  const std::string prefix = "camera.rectification";
  if (!node.IsMap()) fail(where, node, prefix, "expected a mapping (written by saccade-calib stereo)");
  static const std::set<std::string> known{"image_size", "left", "right", "rotation", "translation_m"};
  for (const auto& kv : node) {
    const std::string key = kv.first.as<std::string>();
    if (!known.count(key))
      fail(where, kv.first, prefix + "." + key, "unknown key (image_size, left, right, rotation, translation_m)");
  }
  for (const char* key : {"image_size", "left", "right", "rotation", "translation_m"})
    if (!node[key]) fail(where, node, prefix + "." + key, "missing");
  calib::StereoCalibration c;
  {
    const auto v = numbers(where, node["image_size"], prefix + ".image_size", {2}, "width height");
    if (v[0] < 1 || v[0] > 16384 || v[1] < 1 || v[1] > 16384 || v[0] != std::floor(v[0]) || v[1] != std::floor(v[1]))
      fail(where, node["image_size"], prefix + ".image_size", "width and height must be whole numbers in 1..16384");
    c.image_size = cv::Size(static_cast<int>(v[0]), static_cast<int>(v[1]));
  }
  const Side l = parseSide(where, node["left"], prefix + ".left", c.image_size);
  const Side r = parseSide(where, node["right"], prefix + ".right", c.image_size);
  c.K1 = l.K, c.D1 = l.D, c.R1 = l.R, c.P1 = l.P;
  c.K2 = r.K, c.D2 = r.D, c.R2 = r.R, c.P2 = r.P;
  c.R = rotation(where, node["rotation"], prefix + ".rotation");
  const auto t = numbers(where, node["translation_m"], prefix + ".translation_m", {3},
                         "x y z of the left camera in the right one's frame");
  c.T = cv::Vec3d(t[0], t[1], t[2]);
  if (!(cv::norm(c.T) > 1e-4) || cv::norm(c.T) > 10)
    fail(where, node["translation_m"], prefix + ".translation_m", "the baseline |T| must lie in (0.0001, 10] m");
  auto differ = [&](double a, double b) { return std::abs(a - b) > 1e-6 * l.P(0, 0); };
  if (differ(l.P(0, 0), r.P(0, 0)) || differ(l.P(0, 2), r.P(0, 2)) || differ(l.P(1, 2), r.P(1, 2)) || l.P(0, 3) != 0 ||
      l.P(1, 3) != 0)
    fail(where, node["right"]["projection"], prefix + ".right.projection",
         "the two projections must share f, cx and cy, and left's must have no translation (cv::stereoRectify with "
         "CALIB_ZERO_DISPARITY)");
  const double centre_x = 0.5 * (c.image_size.width - 1), centre_y = 0.5 * (c.image_size.height - 1);
  if (std::abs(l.P(0, 2) - centre_x) > 1e-6 || std::abs(l.P(1, 2) - centre_y) > 1e-6)
    fail(where, node["left"]["projection"], prefix + ".left.projection",
         "the rectified principal point must be the image centre (" + std::to_string(centre_x) + ", " +
             std::to_string(centre_y) + ") as saccade's pinhole model assumes (saccade-calib writes it so)");
  if (r.P(1, 3) != 0 || r.P(0, 3) == 0)
    fail(where, node["right"]["projection"], prefix + ".right.projection",
         "not a horizontal pair (ty must be 0 and tx not): saccade matches stereo along rows");
  // Q as cv::stereoRectify makes it, from the projections.
  const double f = r.P(0, 0), cx = l.P(0, 2), cy = l.P(1, 2), tx = r.P(0, 3) / f;
  c.Q = cv::Matx44d(1, 0, 0, -cx, 0, 1, 0, -cy, 0, 0, 0, f, 0, 0, -1 / tx, (cx - r.P(0, 2)) / tx);
  return c;
}

namespace {
std::string list(const double* v, std::size_t n) {
  std::string out = "[";
  char buf[40];
  for (std::size_t i = 0; i < n; ++i) {
    std::snprintf(buf, sizeof buf, "%.17g", v[i] == 0 ? 0.0 : v[i]);  // no "-0"
    out += (i ? ", " : "") + std::string(buf);
  }
  return out + "]";
}
}  // namespace

std::string rectificationYaml(const calib::StereoCalibration& c, int indent) {
  const std::string i0(static_cast<std::size_t>(indent), ' '), i1 = i0 + "  ", i2 = i1 + "  ";
  std::ostringstream o;
  o << i0 << "rectification:  # saccade-calib stereo; docs/calibration.md\n";
  o << i1 << "image_size: [" << c.image_size.width << ", " << c.image_size.height << "]\n";
  auto side = [&](const char* name, const cv::Matx33d& K, const std::vector<double>& D, const cv::Matx33d& R,
                  const cv::Matx34d& P) {
    o << i1 << name << ":\n";
    o << i2 << "camera_matrix: " << list(K.val, 9) << "\n";
    o << i2 << "distortion: " << list(D.data(), D.size()) << "\n";
    o << i2 << "rectification: " << list(R.val, 9) << "\n";
    o << i2 << "projection: " << list(P.val, 12) << "\n";
  };
  side("left", c.K1, c.D1, c.R1, c.P1);
  side("right", c.K2, c.D2, c.R2, c.P2);
  o << i1 << "rotation: " << list(c.R.val, 9) << "\n";
  o << i1 << "translation_m: " << list(c.T.val, 3) << "\n";
  return o.str();
}

CameraRigConfig parseCameraRig(const YAML::Node& camera, const std::string& where, bool mono) {
  if (!camera || !camera.IsMap()) fail(where, camera, "camera", "expected a mapping with left, right, tele");
  CameraRigConfig rig;
  if (camera["side_by_side"]) rig.side_by_side = scalar<bool>(where, camera["side_by_side"], "camera.side_by_side");
  if (!camera["left"])
    fail(where, camera, "camera.left", "missing (the wide-angle left camera, or the side-by-side device)");
  rig.left = parseOne(camera["left"], "left", where);
  if (mono) {
    // One camera (drivers.camera: webcam): no right camera, no telephoto, no rectified pair.
    for (const char* key : {"right", "tele", "side_by_side", "rectification"})
      if (camera[key])
        fail(where, camera[key], std::string("camera.") + key,
             "not used with drivers.camera: webcam (one camera, camera.left; the telephoto is a view of it)");
    return rig;
  }
  if (camera["right"]) {
    if (rig.side_by_side) fail(where, camera["right"], "camera.right", "not used with side_by_side: true");
    rig.right = parseOne(camera["right"], "right", where);
  } else if (!rig.side_by_side) {
    fail(where, camera, "camera.right", "missing (or set side_by_side: true for one stereo device)");
  }
  if (camera["tele"]) rig.tele = parseOne(camera["tele"], "tele", where);
  if (rig.side_by_side && rig.left.width % 2 != 0) {
    fail(where, camera["left"], "camera.left.width", "a side-by-side frame needs an even width");
  }
  if (const YAML::Node rect = camera["rectification"]) {
    auto c = std::make_shared<calib::StereoCalibration>(parseRectification(rect, where));
    const int w = static_cast<int>(rig.side_by_side ? rig.left.width / 2 : rig.left.width);
    const int h = static_cast<int>(rig.left.height);
    if (c->image_size != cv::Size(w, h))
      fail(where, rect["image_size"], "camera.rectification.image_size",
           std::to_string(c->image_size.width) + "x" + std::to_string(c->image_size.height) +
               " but the wide cameras are " + std::to_string(w) + "x" + std::to_string(h) +
               (rig.side_by_side ? " (half the side-by-side frame)" : "") +
               ": calibrate at the size the cameras run at");
    if (rig.right && (rig.right->width != rig.left.width || rig.right->height != rig.left.height))
      fail(where, camera["right"], "camera.right", "with camera.rectification both wide cameras must have one size");
    rig.rectification = c;
    rig.left.rectification = c;
    if (rig.right) rig.right->rectification = c;
  }
  return rig;
}

}  // namespace saccade::camera
