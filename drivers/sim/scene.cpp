#include "sim/scene.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <yaml-cpp/yaml.h>

#include "sim/bounded_file.h"

namespace saccade::sim {
namespace fs = std::filesystem;
namespace {

// A grey plate or sample (scene key grey / sample_grey): luminance, kept as 3-channel BGR.
cv::Mat toGrey(const cv::Mat& bgr) {
  cv::Mat g, out;
  cv::cvtColor(bgr, g, cv::COLOR_BGR2GRAY);
  cv::cvtColor(g, out, cv::COLOR_GRAY2BGR);
  return out;
}

std::string formatWhat(const std::string& file, int line, const std::string& key, const std::string& msg) {
  std::ostringstream o;
  o << file;
  if (line > 0) o << ':' << line;
  o << ": ";
  if (!key.empty()) o << key << ": ";
  o << msg;
  return o.str();
}

int lineOf(const YAML::Node& n) { return n.Mark().line >= 0 ? n.Mark().line + 1 : 0; }

// Reads one scene file; every error carries the file, the key path and the line.
class Reader {
 public:
  Reader(std::string file, fs::path dir) : file_(std::move(file)), dir_(std::move(dir)) {}

  [[noreturn]] void fail(const YAML::Node& at, const std::string& key, const std::string& msg) const {
    throw SceneError(file_, at ? lineOf(at) : 0, key, msg);
  }

  void onlyKeys(const YAML::Node& map, const std::string& path, std::initializer_list<const char*> allowed) const {
    if (!map.IsMap()) fail(map, path, "must be a mapping");
    for (const auto& kv : map) {
      const std::string k = kv.first.Scalar();
      if (std::none_of(allowed.begin(), allowed.end(), [&](const char* a) { return k == a; })) {
        std::string list;
        for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
        // A key is shown only where it looks like one: a file that is no scene at all (sim.scene
        // naming /etc/shadow) must not have its lines copied into the log (issue 18).
        const bool plain = !k.empty() && k.size() <= 40 && std::all_of(k.begin(), k.end(), [](char ch) {
          return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-';
        });
        if (!plain)
          fail(kv.first, path,
               "a key that is no scene key (" + std::to_string(k.size()) +
                   " characters, not shown): is this a scene file? (expected one of: " + list + ")");
        fail(kv.first, join(path, k), "unknown key (expected one of: " + list + ")");
      }
    }
  }

  static std::string join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }

  double number(const YAML::Node& map, const char* key, const std::string& path, double def, double lo, double hi,
                bool required = false) const {
    const YAML::Node n = map[key];
    const std::string k = join(path, key);
    if (!n) {
      if (required) fail(map, k, "missing (required)");
      return def;
    }
    return checkNumber(n, k, lo, hi);
  }

  double checkNumber(const YAML::Node& n, const std::string& k, double lo, double hi) const {
    double v = 0;
    if (!n.IsScalar()) fail(n, k, "must be a number");
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      fail(n, k, "must be a number, got '" + n.Scalar() + "'");
    }
    if (!std::isfinite(v) || v < lo || v > hi) {
      std::ostringstream o;
      o << "out of range: " << n.Scalar() << " (allowed " << lo << " .. " << hi << ")";
      fail(n, k, o.str());
    }
    return v;
  }

  std::string string(const YAML::Node& map, const char* key, const std::string& path, bool required) const {
    const YAML::Node n = map[key];
    const std::string k = join(path, key);
    if (!n) {
      if (required) fail(map, k, "missing (required)");
      return {};
    }
    if (!n.IsScalar() || n.Scalar().empty()) fail(n, k, "must be a non-empty string");
    return n.Scalar();
  }

  std::vector<double> numbers(const YAML::Node& n, const std::string& k, std::size_t count, double lo,
                              double hi) const {
    if (!n.IsSequence() || (count > 0 && n.size() != count))
      fail(n, k, count > 0 ? "must be a list of " + std::to_string(count) + " numbers" : "must be a list of numbers");
    std::vector<double> v;
    for (std::size_t i = 0; i < n.size(); ++i)
      v.push_back(checkNumber(n[i], k + "[" + std::to_string(i) + "]", lo, hi));
    return v;
  }

  // An optional boolean map[key] (false when absent).
  bool flag(const YAML::Node& map, const char* key, const std::string& path) const {
    const YAML::Node n = map[key];
    if (!n) return false;
    const std::string k = join(path, key);
    if (!n.IsScalar()) fail(n, k, "must be true or false");
    bool v = false;
    if (!YAML::convert<bool>::decode(n, v)) fail(n, k, "must be true or false, not '" + n.Scalar() + "'");
    return v;
  }

  // Loads an image named by map[key], relative to the scene file.
  cv::Mat image(const YAML::Node& map, const char* key, const std::string& path, std::string& resolved) const {
    const std::string rel = string(map, key, path, true);
    const fs::path p = fs::path(rel).is_absolute() ? fs::path(rel) : dir_ / rel;
    resolved = p.lexically_normal().string();
    std::error_code ec;
    if (!fs::exists(p, ec)) fail(map[key], join(path, key), "image not found: " + resolved);
    if (const std::string err = checkRegularFile(p.string(), kMaxSceneImageBytes); !err.empty())
      fail(map[key], join(path, key), "cannot read image: " + err + ": " + resolved);
    cv::Mat img = loadSceneImage(p);
    if (img.empty()) fail(map[key], join(path, key), "cannot read image: " + resolved);
    return img;
  }

  Plate plate(const YAML::Node& n, const std::string& path, bool allow_color) const {
    if (!n.IsMap()) fail(n, path, "must be a mapping");
    onlyKeys(
        n, path,
        {"image", "color", "grey", "width_m", "height_m", "azimuth_deg", "elevation_deg", "distance_m", "yaw_deg"});
    Plate p;
    p.line = lineOf(n);
    if (n["image"] && n["color"]) fail(n["color"], join(path, "color"), "give either image or color, not both");
    if (n["color"]) {
      if (!allow_color) fail(n["color"], join(path, "color"), "a target must be an image plate");
      const auto c = numbers(n["color"], join(path, "color"), 3, 0, 255);
      p.image = cv::Mat(1, 1, CV_8UC3, cv::Scalar(c[0], c[1], c[2]));
      p.height_m = number(n, "height_m", path, 0, 0.01, 20, true);
    } else {
      if (!n["image"])
        fail(n, join(path, "image"), allow_color ? "missing (give image or color)" : "missing (required)");
      p.image = image(n, "image", path, p.image_path);
      if (flag(n, "grey", path)) p.image = toGrey(p.image);
    }
    if (n["color"] && n["grey"]) fail(n["grey"], join(path, "grey"), "only for an image plate");
    p.width_m = number(n, "width_m", path, 0, 0.01, 20, true);
    if (!n["color"]) {
      const double aspect = static_cast<double>(p.image.rows) / p.image.cols;
      p.height_m = number(n, "height_m", path, p.width_m * aspect, 0.01, 20);
    }
    p.azimuth_deg = number(n, "azimuth_deg", path, 0, -360, 360, true);
    p.elevation_deg = number(n, "elevation_deg", path, 0, -80, 80);
    p.distance_m = number(n, "distance_m", path, 0, 0.3, 100, true);
    p.yaw_deg = number(n, "yaw_deg", path, 0, -85, 85);
    // A plate must not touch the head: its nearest point stays beyond 0.2 m.
    if (p.distance_m < 0.5 * std::hypot(p.width_m, p.height_m) + 0.2)
      fail(n["distance_m"], join(path, "distance_m"), "plate too close: it would enclose the head");
    return p;
  }

  const std::string& file() const { return file_; }

 private:
  std::string file_;
  fs::path dir_;
};

void readHead(const Reader& r, const YAML::Node& h, HeadConfig& head) {
  r.onlyKeys(h, "head", {"wide", "telephoto", "ptu", "base"});
  if (const YAML::Node w = h["wide"]) {
    r.onlyKeys(w, "head.wide", {"width", "height", "hfov_deg", "baseline_m"});
    const int width = static_cast<int>(r.number(w, "width", "head.wide", 640, 32, 4096));
    const int height = static_cast<int>(r.number(w, "height", "head.wide", 480, 32, 4096));
    const double fov = r.number(w, "hfov_deg", "head.wide", 90, 10, 150);
    head.wide.intrinsics = geometry::Intrinsics::fromHorizontalFov(width, height, fov);
    head.wide.baseline_m = r.number(w, "baseline_m", "head.wide", 0.12, 0.01, 1);
    head.wide.left_in_head = geometry::Pose(Eigen::Translation3d(-0.5 * head.wide.baseline_m, 0, 0));
  }
  if (const YAML::Node t = h["telephoto"]) {
    r.onlyKeys(t, "head.telephoto", {"width", "height", "hfov_deg", "offset_m", "rotation_deg", "exposure_s"});
    const int width = static_cast<int>(r.number(t, "width", "head.telephoto", 1280, 32, 4096));
    const int height = static_cast<int>(r.number(t, "height", "head.telephoto", 960, 32, 4096));
    const double fov = r.number(t, "hfov_deg", "head.telephoto", 12, 1, 60);
    head.ptu.telephoto = geometry::Intrinsics::fromHorizontalFov(width, height, fov);
    if (t["offset_m"]) {
      const auto o = r.numbers(t["offset_m"], "head.telephoto.offset_m", 3, -0.5, 0.5);
      head.ptu.camera_offset = {o[0], o[1], o[2]};
    }
    if (t["rotation_deg"]) {
      const auto v = r.numbers(t["rotation_deg"], "head.telephoto.rotation_deg", 3, -30, 30);
      head.ptu.camera_rotation = geometry::rotationFromVectorDeg({v[0], v[1], v[2]});
    }
    head.telephoto_exposure_s = r.number(t, "exposure_s", "head.telephoto", 0.01, 0, 0.5);
  }
  if (const YAML::Node p = h["ptu"]) {
    const std::string k = "head.ptu";
    r.onlyKeys(p, k,
               {"origin_m", "rotation_deg", "zero_deg", "pan_min_deg", "pan_max_deg", "tilt_min_deg", "tilt_max_deg",
                "max_velocity_dps", "max_accel_dps2", "ringing_amplitude_deg_per_dps", "ringing_frequency_hz",
                "ringing_damping_per_s"});
    if (p["origin_m"]) {
      const auto o = r.numbers(p["origin_m"], k + ".origin_m", 3, -1, 1);
      head.ptu.base_in_head.translation() = Eigen::Vector3d(o[0], o[1], o[2]);
    }
    if (p["rotation_deg"]) {
      const auto v = r.numbers(p["rotation_deg"], k + ".rotation_deg", 3, -30, 30);
      head.ptu.base_in_head.linear() = geometry::rotationFromVectorDeg({v[0], v[1], v[2]});
    }
    if (p["zero_deg"]) {
      const auto z = r.numbers(p["zero_deg"], k + ".zero_deg", 2, -180, 180);
      head.ptu.zero = {z[0], z[1]};
    }
    PtuLimits& l = head.ptu_limits;
    l.pan_min_deg = r.number(p, "pan_min_deg", k, l.pan_min_deg, -360, 0);
    l.pan_max_deg = r.number(p, "pan_max_deg", k, l.pan_max_deg, 0, 360);
    l.tilt_min_deg = r.number(p, "tilt_min_deg", k, l.tilt_min_deg, -90, 0);
    l.tilt_max_deg = r.number(p, "tilt_max_deg", k, l.tilt_max_deg, 0, 90);
    l.max_velocity_dps = r.number(p, "max_velocity_dps", k, l.max_velocity_dps, 1, 2000);
    l.max_accel_dps2 = r.number(p, "max_accel_dps2", k, l.max_accel_dps2, 1, 100000);
    PtuRinging& g = head.ptu_ringing;
    g.amplitude_deg_per_dps = r.number(p, "ringing_amplitude_deg_per_dps", k, g.amplitude_deg_per_dps, 0, 0.1);
    g.frequency_hz = r.number(p, "ringing_frequency_hz", k, g.frequency_hz, 0.1, 200);
    g.damping_per_s = r.number(p, "ringing_damping_per_s", k, g.damping_per_s, 0.01, 1000);
  }
  if (const YAML::Node b = h["base"]) {
    r.onlyKeys(b, "head.base", {"rotation_dps", "settle_s"});
    head.base_rotation_dps = r.number(b, "rotation_dps", "head.base", 18, 0.1, 1000);
    head.base_settle_s = r.number(b, "settle_s", "head.base", 0, 0, 60);
  }
}

bool insideRoom(const Scene& s, const Eigen::Vector3d& p) {
  // World frame: x right, y down, z forward; the floor is at y = camera_height.
  return std::abs(p.x()) < 0.5 * s.room_size_m.x() && std::abs(p.z()) < 0.5 * s.room_size_m.y() &&
         p.y() < s.camera_height_m && p.y() > s.camera_height_m - s.room_size_m.z();
}

}  // namespace

SceneError::SceneError(const std::string& file, int line, const std::string& key, const std::string& message)
    : std::runtime_error(formatWhat(file, line, key, message)), file_(file), line_(line), key_(key) {}

Eigen::Vector3d Plate::centreWorld() const {
  return distance_m * geometry::directionFromAzEl(azimuth_deg, elevation_deg);
}

Eigen::Vector3d Plate::normalWorld() const {
  // Vertical plate facing the robot: the normal points back along the horizontal azimuth, turned
  // by yaw about the vertical.
  const double a = (azimuth_deg + 180.0 + yaw_deg) * std::numbers::pi / 180.0;
  return {std::sin(a), 0, std::cos(a)};
}

std::array<Eigen::Vector3d, 4> Plate::cornersWorld() const {
  const Eigen::Vector3d n = normalWorld();
  const Eigen::Vector3d down(0, 1, 0);
  // Seen from the front (looking along -n), image +x runs along n x down.
  const Eigen::Vector3d right = n.cross(down).normalized();
  const Eigen::Vector3d c = centreWorld();
  const Eigen::Vector3d hx = 0.5 * width_m * right, hy = 0.5 * height_m * down;
  return {c - hx - hy, c + hx - hy, c + hx + hy, c - hx + hy};
}

cv::Mat loadSceneImage(const fs::path& path) {
  const std::string ext = path.extension().string();
  if (ext == ".exr" || ext == ".EXR" || ext == ".hdr") {
    // OpenCV reads OpenEXR only when this is set (security default since 4.5).
    ::setenv("OPENCV_IO_ENABLE_OPENEXR", "1", 0);
    cv::Mat hdr = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
    if (hdr.empty() || hdr.depth() != CV_32F) return {};
    if (hdr.channels() == 4)
      cv::cvtColor(hdr, hdr, cv::COLOR_BGRA2BGR);
    else if (hdr.channels() == 1)
      cv::cvtColor(hdr, hdr, cv::COLOR_GRAY2BGR);
    // Tone mapping: key 0.18 on the log-average luminance, Reinhard L/(1+L), gamma 2.2.
    double log_sum = 0;
    std::size_t n = 0;
    for (int y = 0; y < hdr.rows; ++y) {
      const cv::Vec3f* row = hdr.ptr<cv::Vec3f>(y);
      for (int x = 0; x < hdr.cols; ++x) {
        const cv::Vec3f& c = row[x];
        const double l = 0.0722 * std::max(0.f, c[0]) + 0.7152 * std::max(0.f, c[1]) + 0.2126 * std::max(0.f, c[2]);
        log_sum += std::log(1e-4 + l);
        ++n;
      }
    }
    const double scale = 0.18 / std::exp(log_sum / static_cast<double>(std::max<std::size_t>(1, n)));
    std::array<uchar, 16385> gamma;  // 1/2.2 on [0, 1] in 16384 steps
    for (std::size_t i = 0; i < gamma.size(); ++i)
      gamma[i] = cv::saturate_cast<uchar>(255.0 * std::pow(static_cast<double>(i) / 16384.0, 1.0 / 2.2));
    cv::Mat out(hdr.size(), CV_8UC3);
    for (int y = 0; y < hdr.rows; ++y) {
      const cv::Vec3f* row = hdr.ptr<cv::Vec3f>(y);
      cv::Vec3b* o = out.ptr<cv::Vec3b>(y);
      for (int x = 0; x < hdr.cols; ++x) {
        cv::Vec3d c(std::max(0.f, row[x][0]), std::max(0.f, row[x][1]), std::max(0.f, row[x][2]));
        const double l = scale * (0.0722 * c[0] + 0.7152 * c[1] + 0.2126 * c[2]);
        const double k = l > 0 ? scale / (1.0 + l) : 0.0;
        for (int ch = 0; ch < 3; ++ch)
          o[x][ch] = gamma[static_cast<std::size_t>(std::lround(16384.0 * std::min(1.0, c[ch] * k)))];
      }
    }
    return out;
  }
  return cv::imread(path.string(), cv::IMREAD_COLOR);
}

Scene parseScene(const std::string& text, const fs::path& file) {
  const std::string fname = file.string();
  Reader r(fname, file.parent_path());
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw SceneError(fname, e.mark.line >= 0 ? e.mark.line + 1 : 0, "", "YAML syntax error: " + e.msg);
  }
  if (!root || !root.IsMap()) throw SceneError(fname, 0, "", "a scene file must be a YAML mapping");
  r.onlyKeys(root, "",
             {"name", "room", "sample", "targets", "distractors", "views", "lighting", "noise_sigma", "seed", "head",
              "sample_grey"});

  Scene s;
  s.file = file;
  s.name = r.string(root, "name", "", true);

  const YAML::Node room = root["room"];
  if (!room) r.fail(root, "room", "missing (required)");
  r.onlyKeys(room, "room", {"panorama", "walls", "size_m", "camera_height_m", "floor_color", "ceiling_color"});
  if (room["panorama"] && room["walls"]) r.fail(room["walls"], "room.walls", "give either panorama or walls, not both");
  if (room["panorama"]) {
    s.panorama = r.image(room, "panorama", "room", s.panorama_path);
    if (s.panorama.cols < 2 * s.panorama.rows - 2 || s.panorama.cols > 2 * s.panorama.rows + 2)
      r.fail(room["panorama"], "room.panorama", "an equirectangular panorama must be twice as wide as high");
    for (const char* k : {"size_m", "camera_height_m", "floor_color", "ceiling_color"})
      if (room[k]) r.fail(room[k], std::string("room.") + k, "only for a walls room");
  } else if (room["walls"]) {
    const YAML::Node w = room["walls"];
    r.onlyKeys(w, "room.walls", {"front", "right", "back", "left"});
    const char* names[4] = {"front", "right", "back", "left"};
    for (int i = 0; i < 4; ++i) {
      if (!w[names[i]]) r.fail(w, std::string("room.walls.") + names[i], "missing (all four walls are required)");
      s.walls[static_cast<std::size_t>(i)] =
          r.image(w, names[i], "room.walls", s.wall_paths[static_cast<std::size_t>(i)]);
    }
    if (!room["size_m"]) r.fail(room, "room.size_m", "missing (required with walls)");
    const auto sz = r.numbers(room["size_m"], "room.size_m", 3, 1.0, 100);
    s.room_size_m = {sz[0], sz[1], sz[2]};
    s.camera_height_m = r.number(room, "camera_height_m", "room", std::min(1.3, 0.5 * sz[2]), 0.1, sz[2] - 0.1);
    if (room["floor_color"]) {
      const auto c = r.numbers(room["floor_color"], "room.floor_color", 3, 0, 255);
      s.floor_bgr = cv::Vec3b(static_cast<uchar>(c[0]), static_cast<uchar>(c[1]), static_cast<uchar>(c[2]));
    }
    if (room["ceiling_color"]) {
      const auto c = r.numbers(room["ceiling_color"], "room.ceiling_color", 3, 0, 255);
      s.ceiling_bgr = cv::Vec3b(static_cast<uchar>(c[0]), static_cast<uchar>(c[1]), static_cast<uchar>(c[2]));
    }
  } else {
    r.fail(room, "room", "give room.panorama or room.walls");
  }

  s.sample = r.image(root, "sample", "", s.sample_path);
  s.sample_grey = r.flag(root, "sample_grey", "");
  if (s.sample_grey) s.sample = toGrey(s.sample);

  const YAML::Node targets = root["targets"];
  if (!targets) r.fail(root, "targets", "missing (required; may be an empty list)");
  if (!targets.IsSequence()) r.fail(targets, "targets", "must be a list");
  for (std::size_t i = 0; i < targets.size(); ++i)
    s.targets.push_back(r.plate(targets[i], "targets[" + std::to_string(i) + "]", false));
  if (const YAML::Node d = root["distractors"]) {
    if (!d.IsSequence()) r.fail(d, "distractors", "must be a list");
    for (std::size_t i = 0; i < d.size(); ++i)
      s.distractors.push_back(r.plate(d[i], "distractors[" + std::to_string(i) + "]", true));
  }
  if (!s.hasPanorama()) {
    auto check = [&](const std::vector<Plate>& ps, const YAML::Node& list, const char* k) {
      for (std::size_t i = 0; i < ps.size(); ++i)
        for (const auto& c : ps[i].cornersWorld())
          if (!insideRoom(s, c))
            r.fail(list[i], std::string(k) + "[" + std::to_string(i) + "]", "plate reaches outside the room (size_m)");
    };
    check(s.targets, targets, "targets");
    if (root["distractors"]) check(s.distractors, root["distractors"], "distractors");
  }

  if (const YAML::Node v = root["views"]) {
    s.views = r.numbers(v, "views", 0, -360, 360);
    if (s.views.empty()) r.fail(v, "views", "must list at least one heading");
  }
  if (const YAML::Node l = root["lighting"]) {
    if (!l.IsSequence() || l.size() != s.views.size())
      r.fail(l, "lighting", "must be a list with one entry per view (" + std::to_string(s.views.size()) + ")");
    for (std::size_t i = 0; i < l.size(); ++i) {
      const std::string k = "lighting[" + std::to_string(i) + "]";
      r.onlyKeys(l[i], k, {"gain", "offset"});
      s.lighting.push_back({r.number(l[i], "gain", k, 1.0, 0.05, 10), r.number(l[i], "offset", k, 0, -255, 255)});
    }
  } else {
    s.lighting.assign(s.views.size(), Lighting{});
  }
  s.noise_sigma = r.number(root, "noise_sigma", "", 2.0, 0, 50);
  s.seed = static_cast<std::uint64_t>(r.number(root, "seed", "", 1, 0, 4294967295.0));
  if (const YAML::Node h = root["head"]) readHead(r, h, s.head);
  s.head.ptu.limits = {s.head.ptu_limits.pan_min_deg, s.head.ptu_limits.pan_max_deg, s.head.ptu_limits.tilt_min_deg,
                       s.head.ptu_limits.tilt_max_deg};
  return s;
}

Scene loadScene(const fs::path& file) {
  std::string text;
  if (const std::string err = readBoundedFile(file.string(), kMaxSceneBytes, text); !err.empty())
    throw SceneError(file.string(), 0, "", "cannot read scene file: " + err);
  return parseScene(text, file);
}

}  // namespace saccade::sim
