#include "sim/world.h"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <numbers>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "common/angles.h"

namespace saccade::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr int kNoiseMargin = 128;  // noise banks are this much larger; each frame takes a shifted window
constexpr int kTileBorder = 2;     // replicated border around each atlas tile (bilinear support)
constexpr double kNear = 0.02;     // near clipping plane, metres

using Eigen::Vector3d;

// SplitMix64: a small, well-mixed hash so that (seed, frame, camera) picks the noise window.
std::uint64_t mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// Additive Gaussian noise split into its positive and negative parts (8-bit, saturating add and
// subtract are one fast pass each).
struct NoiseBank {
  static constexpr int kBand = 128;  // rows per band; each band takes its own window of the bank
  cv::Mat pos, neg;
  void make(cv::Size image, double sigma, std::uint64_t seed) {
    if (sigma <= 0) return;
    cv::Mat n(std::min(image.height, kBand) + kNoiseMargin, image.width + kNoiseMargin, CV_32FC3);
    cv::RNG rng(seed);
    rng.fill(n, cv::RNG::NORMAL, cv::Scalar::all(0), cv::Scalar::all(sigma));
    n.convertTo(pos, CV_8U);
    cv::Mat neg_f = -n;
    neg_f.convertTo(neg, CV_8U);
  }
  void apply(cv::Mat& img, std::uint64_t key) const {
    if (pos.empty()) return;
    for (int y0 = 0, band = 0; y0 < img.rows; y0 += kBand, ++band) {
      const std::uint64_t h = mix(key * 64 + static_cast<std::uint64_t>(band));
      const int rows = std::min(kBand, img.rows - y0);
      const int dx = static_cast<int>(h % kNoiseMargin), dy = static_cast<int>((h >> 20) % kNoiseMargin);
      const cv::Rect src(dx, dy, img.cols, rows);
      cv::Mat dst = img.rowRange(y0, y0 + rows);
      cv::add(dst, pos(src), dst);
      cv::subtract(dst, neg(src), dst);
    }
  }
};

struct CameraView {
  geometry::Intrinsics k;
  geometry::Pose world_from_cam;
};

// A plate image with its mip levels (each half the previous), so minified plates do not alias.
struct PlateTex {
  std::vector<cv::Mat> levels;
  bool colour = false;
  cv::Scalar bgr;
};

// Pixel polygon of a plate in a camera, after near-plane clipping.
struct Projected {
  std::vector<cv::Point2f> poly;
  std::array<Vector3d, 4> cam;  // corners in the camera frame
  double depth = 0;             // plate centre z
  double full_area = 0;         // area of the whole projected polygon (clipped at the near plane)
};

bool projectPlate(const Plate& p, const CameraView& v, Projected& out) {
  const auto corners = p.cornersWorld();
  const geometry::Pose cam_from_world = v.world_from_cam.inverse();
  for (int i = 0; i < 4; ++i)
    out.cam[static_cast<std::size_t>(i)] = cam_from_world * corners[static_cast<std::size_t>(i)];
  out.depth = (cam_from_world * p.centreWorld()).z();
  // Back faces are invisible: the camera must be on the front side.
  const Vector3d n_cam = cam_from_world.rotation() * p.normalWorld();
  if (n_cam.dot(out.cam[0]) >= 0) return false;
  // Sutherland-Hodgman against z >= kNear.
  std::vector<Vector3d> poly;
  for (int i = 0; i < 4; ++i) {
    const Vector3d& a = out.cam[static_cast<std::size_t>(i)];
    const Vector3d& b = out.cam[static_cast<std::size_t>((i + 1) % 4)];
    const bool ina = a.z() >= kNear, inb = b.z() >= kNear;
    if (ina) poly.push_back(a);
    if (ina != inb) poly.push_back(a + (b - a) * ((kNear - a.z()) / (b.z() - a.z())));
  }
  if (poly.size() < 3) return false;
  out.poly.clear();
  for (const Vector3d& c : poly) {
    const auto px = v.k.project(c);
    out.poly.emplace_back(static_cast<float>(px->x()), static_cast<float>(px->y()));
  }
  out.full_area = std::abs(cv::contourArea(out.poly));
  return out.full_area > 0;
}

cv::Rect2d boundsOf(const std::vector<cv::Point2f>& pts) {
  float x0 = pts[0].x, x1 = pts[0].x, y0 = pts[0].y, y1 = pts[0].y;
  for (const auto& p : pts) {
    x0 = std::min(x0, p.x);
    x1 = std::max(x1, p.x);
    y0 = std::min(y0, p.y);
    y1 = std::max(y1, p.y);
  }
  return {x0, y0, x1 - x0, y1 - y0};
}

// Fraction of the projected polygon inside the image, and its clipped bounding box.
double visibleFraction(const Projected& pr, const geometry::Intrinsics& k, cv::Rect2d& bbox) {
  const std::vector<cv::Point2f> img{{-0.5f, -0.5f},
                                     {static_cast<float>(k.width) - 0.5f, -0.5f},
                                     {static_cast<float>(k.width) - 0.5f, static_cast<float>(k.height) - 0.5f},
                                     {-0.5f, static_cast<float>(k.height) - 0.5f}};
  std::vector<cv::Point2f> inter;
  std::vector<cv::Point2f> poly = pr.poly;
  // intersectConvexConvex wants consistent orientation.
  if (cv::contourArea(poly, true) < 0) std::reverse(poly.begin(), poly.end());
  const float a = cv::intersectConvexConvex(poly, img, inter, true);
  if (a <= 0 || inter.empty()) {
    bbox = {};
    return 0;
  }
  bbox = boundsOf(inter);
  return std::clamp(static_cast<double>(a) / pr.full_area, 0.0, 1.0);
}

}  // namespace

// ------------------------------------------------------------------------------------------------

struct World::Impl {
  const Scene* scene = nullptr;
  // Background atlas: the (padded) panorama, or the four wall tiles + floor + ceiling patches.
  cv::Mat atlas;
  int pad = 0;                    // panorama padding (columns wrap, rows replicate)
  std::array<cv::Rect, 6> tiles;  // walls front, right, back, left, floor, ceiling
  std::vector<PlateTex> target_tex, distractor_tex;
  // Per view: fixed-point remap tables for the left and right wide cameras.
  // Built on first use of the view (once, even from several threads), so that constructing a
  // World stays cheap.
  struct ViewMaps {
    double heading;
    cv::Mat l1, l2, r1, r2;  // r* empty: same as left (panorama at infinity)
    std::unique_ptr<std::once_flag> once = std::make_unique<std::once_flag>();
  };
  std::vector<ViewMaps> views;
  const ViewMaps& viewMaps(std::size_t i) const {
    ViewMaps& vm = const_cast<ViewMaps&>(views[i]);
    std::call_once(*vm.once, [&] {
      buildMaps(wideView(vm.heading, false), vm.l1, vm.l2);
      if (scene->panorama.empty()) buildMaps(wideView(vm.heading, true), vm.r1, vm.r2);
    });
    return vm;
  }
  // Telephoto background: rendered at 1/tele_bg_factor resolution, then upsampled.
  int tele_bg_factor = 4;
  geometry::Intrinsics tele_bg_k;
  std::vector<Vector3d> tele_bg_rays;  // camera-frame rays of the low-resolution grid
  NoiseBank wide_noise, tele_noise;

  // Maps a world ray to atlas coordinates.
  void lookup(const Vector3d& o, const Vector3d& d, float& mx, float& my) const {
    if (!scene->panorama.empty()) {
      const double az = std::atan2(d.x(), d.z());
      const double el = std::atan2(-d.y(), std::sqrt(d.x() * d.x() + d.z() * d.z()));
      const int w = scene->panorama.cols, h = scene->panorama.rows;
      mx = static_cast<float>((az / (2 * std::numbers::pi) + 0.5) * w - 0.5 + pad);
      my = static_cast<float>((0.5 - el / std::numbers::pi) * h - 0.5 + pad);
      return;
    }
    const double W = scene->room_size_m.x(), D = scene->room_size_m.y(), Hh = scene->room_size_m.z();
    const double floor_y = scene->camera_height_m, ceil_y = floor_y - Hh;
    double t = 1e30;
    int face = 0;
    auto consider = [&](double tt, int f) {
      if (tt > 0 && tt < t) {
        t = tt;
        face = f;
      }
    };
    if (d.z() > 1e-12) consider((0.5 * D - o.z()) / d.z(), 0);
    if (d.x() > 1e-12) consider((0.5 * W - o.x()) / d.x(), 1);
    if (d.z() < -1e-12) consider((-0.5 * D - o.z()) / d.z(), 2);
    if (d.x() < -1e-12) consider((-0.5 * W - o.x()) / d.x(), 3);
    if (d.y() > 1e-12) consider((floor_y - o.y()) / d.y(), 4);
    if (d.y() < -1e-12) consider((ceil_y - o.y()) / d.y(), 5);
    const Vector3d p = o + t * d;
    double u = 0.5, v = 0.5;  // in [0, 1] over the face, as seen from inside the room
    switch (face) {
      case 0:
        u = (p.x() + 0.5 * W) / W;
        v = (p.y() - ceil_y) / Hh;
        break;
      case 1:
        u = (0.5 * D - p.z()) / D;
        v = (p.y() - ceil_y) / Hh;
        break;
      case 2:
        u = (0.5 * W - p.x()) / W;
        v = (p.y() - ceil_y) / Hh;
        break;
      case 3:
        u = (p.z() + 0.5 * D) / D;
        v = (p.y() - ceil_y) / Hh;
        break;
      default:
        break;  // floor and ceiling are flat colours
    }
    const cv::Rect& r = tiles[static_cast<std::size_t>(face)];
    u = std::clamp(u, 0.0, 1.0);
    v = std::clamp(v, 0.0, 1.0);
    mx = static_cast<float>(r.x + u * r.width - 0.5);
    my = static_cast<float>(r.y + v * r.height - 0.5);
  }

  void buildAtlas() {
    if (!scene->panorama.empty()) {
      pad = kTileBorder;
      cv::copyMakeBorder(scene->panorama, atlas, pad, pad, pad, pad, cv::BORDER_REPLICATE);
      // Columns wrap round (azimuth is periodic).
      const int w = scene->panorama.cols;
      scene->panorama.colRange(w - pad, w).copyTo(atlas(cv::Rect(0, pad, pad, scene->panorama.rows)));
      scene->panorama.colRange(0, pad).copyTo(atlas(cv::Rect(w + pad, pad, pad, scene->panorama.rows)));
      return;
    }
    const int tw = 1024, th = 512, cw = 8, b = kTileBorder;
    atlas = cv::Mat(th + 2 * b, 4 * (tw + 2 * b) + 2 * (cw + 2 * b), CV_8UC3, cv::Scalar::all(0));
    int x = 0;
    for (std::size_t i = 0; i < 6; ++i) {
      const int w = i < 4 ? tw : cw, h = i < 4 ? th : cw;
      cv::Mat tile;
      if (i < 4)
        cv::resize(scene->walls[i], tile, cv::Size(tw, th), 0, 0, cv::INTER_AREA);
      else
        tile = cv::Mat(cw, cw, CV_8UC3, i == 4 ? cv::Scalar(scene->floor_bgr) : cv::Scalar(scene->ceiling_bgr));
      cv::Mat bordered;
      cv::copyMakeBorder(tile, bordered, b, b, b, b, cv::BORDER_REPLICATE);
      bordered.copyTo(atlas(cv::Rect(x, 0, w + 2 * b, h + 2 * b)));
      tiles[i] = cv::Rect(x + b, b, w, h);
      x += w + 2 * b;
    }
  }

  // Remap tables for a camera at a pose (world frame).
  void buildMaps(const CameraView& v, cv::Mat& m1, cv::Mat& m2) const {
    cv::Mat m(v.k.height, v.k.width, CV_32FC2);
    const Eigen::Matrix3d R = v.world_from_cam.rotation();
    const Vector3d o = v.world_from_cam.translation();
    for (int y = 0; y < v.k.height; ++y) {
      cv::Vec2f* row = m.ptr<cv::Vec2f>(y);
      for (int x = 0; x < v.k.width; ++x) {
        const Vector3d d = R * v.k.pixelToRay({x, y});
        lookup(o, d, row[x][0], row[x][1]);
      }
    }
    cv::convertMaps(m, cv::noArray(), m1, m2, CV_16SC2);
  }

  static void makeTex(const Plate& p, PlateTex& t) {
    if (p.image_path.empty() && p.image.total() == 1) {
      t.colour = true;
      const cv::Vec3b c = p.image.at<cv::Vec3b>(0, 0);
      t.bgr = cv::Scalar(c[0], c[1], c[2]);
      return;
    }
    t.levels.push_back(p.image);
    while (t.levels.back().cols > 32 && t.levels.back().rows > 32) {
      cv::Mat down;
      cv::pyrDown(t.levels.back(), down);
      t.levels.push_back(down);
    }
  }

  // Draws one plate into img (painter's order is the caller's); returns false if not visible.
  static bool drawPlate(const Plate& p, const PlateTex& tex, const CameraView& v, cv::Mat& img) {
    Projected pr;
    if (!projectPlate(p, v, pr)) return false;
    const cv::Rect2d bb = boundsOf(pr.poly);
    cv::Rect roi(static_cast<int>(std::floor(bb.x)) - 1, static_cast<int>(std::floor(bb.y)) - 1,
                 static_cast<int>(std::ceil(bb.width)) + 3, static_cast<int>(std::ceil(bb.height)) + 3);
    roi &= cv::Rect(0, 0, img.cols, img.rows);
    if (roi.empty()) return false;
    if (tex.colour) {
      constexpr int kShift = 4;
      std::vector<cv::Point> pts;
      for (const auto& q : pr.poly)
        pts.emplace_back(static_cast<int>(std::lround((q.x) * (1 << kShift))),
                         static_cast<int>(std::lround((q.y) * (1 << kShift))));
      cv::fillConvexPoly(img, pts, tex.bgr, cv::LINE_AA, kShift);
      return true;
    }
    // Mip level: the first whose resolution does not fall below the rendered size.
    const double rendered_w = std::max(bb.width, 1.0);
    std::size_t level = 0;
    while (level + 1 < tex.levels.size() && tex.levels[level + 1].cols >= rendered_w) ++level;
    const cv::Mat& src = tex.levels[level];
    // Plate-image pixel (x, y) (centres at integers) -> point on the plate in the camera frame:
    //   c0 + (x + 0.5) / w (c1 - c0) + (y + 0.5) / h (c3 - c0); then K.
    const Vector3d& c0 = pr.cam[0];
    const Vector3d ex = (pr.cam[1] - c0) / src.cols, ey = (pr.cam[3] - c0) / src.rows;
    const Vector3d base = c0 + 0.5 * ex + 0.5 * ey;
    Eigen::Matrix3d K;
    K << v.k.fx, 0, v.k.cx - roi.x, 0, v.k.fy, v.k.cy - roi.y, 0, 0, 1;
    Eigen::Matrix3d M;
    M.col(0) = ex;
    M.col(1) = ey;
    M.col(2) = base;
    const Eigen::Matrix3d H = K * M;
    cv::Matx33d Hcv;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) Hcv(r, c) = H(r, c);
    cv::Mat dst = img(roi);
    cv::warpPerspective(src, dst, Hcv, roi.size(), cv::INTER_LINEAR, cv::BORDER_TRANSPARENT);
    return true;
  }

  CameraView wideView(double heading_deg, bool right) const {
    const auto& rig = scene->head.wide;
    const geometry::Pose head_from_cam = right ? rig.rightInHead() : rig.left_in_head;
    geometry::Pose world_from_head = geometry::Pose::Identity();
    world_from_head.rotate(geometry::rotationYaw(heading_deg * kDeg));
    return {rig.intrinsics, world_from_head * head_from_cam};
  }

  CameraView teleView(const geometry::PanTilt& pt, double heading_deg) const {
    geometry::Pose world_from_head = geometry::Pose::Identity();
    world_from_head.rotate(geometry::rotationYaw(heading_deg * kDeg));
    return {scene->head.ptu.telephoto, world_from_head * scene->head.ptu.forward(pt)};
  }

  int drawPlates(const CameraView& v, cv::Mat& img) const {
    // Painter's order: farthest first.
    struct Item {
      double depth;
      const Plate* p;
      const PlateTex* t;
    };
    std::vector<Item> items;
    const geometry::Pose cw = v.world_from_cam.inverse();
    for (std::size_t i = 0; i < scene->targets.size(); ++i)
      items.push_back({(cw * scene->targets[i].centreWorld()).z(), &scene->targets[i], &target_tex[i]});
    for (std::size_t i = 0; i < scene->distractors.size(); ++i)
      items.push_back({(cw * scene->distractors[i].centreWorld()).z(), &scene->distractors[i], &distractor_tex[i]});
    std::sort(items.begin(), items.end(), [](const Item& a, const Item& b) { return a.depth > b.depth; });
    int n = 0;
    for (const Item& it : items)
      if (drawPlate(*it.p, *it.t, v, img)) ++n;
    return n;
  }

  void applyLighting(cv::Mat& img, double heading_deg, const World& w) const {
    const Lighting& l = scene->lighting[static_cast<std::size_t>(w.nearestView(heading_deg))];
    if (l.gain != 1.0 || l.offset != 0.0) img.convertTo(img, CV_8U, l.gain, l.offset);
  }
};

World::World(Scene scene) : scene_(std::move(scene)), impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.scene = &scene_;
  if (scene_.lighting.size() != scene_.views.size()) scene_.lighting.resize(scene_.views.size());
  m.buildAtlas();
  for (const Plate& p : scene_.targets) Impl::makeTex(p, m.target_tex.emplace_back());
  for (const Plate& p : scene_.distractors) Impl::makeTex(p, m.distractor_tex.emplace_back());
  for (double h : scene_.views) {
    Impl::ViewMaps vm;
    vm.heading = wrap360(h);
    m.views.push_back(std::move(vm));
  }
  // Telephoto background resolution: a panorama needs only about twice its own angular
  // resolution; walls get a quarter of the telephoto resolution.
  const auto& tk = scene_.head.ptu.telephoto;
  if (scene_.hasPanorama()) {
    const double ratio = (tk.fx * kDeg) / (scene_.panorama.cols / 360.0);
    m.tele_bg_factor = 1;
    while (m.tele_bg_factor < 8 && ratio / (2 * m.tele_bg_factor) >= 2) m.tele_bg_factor *= 2;
  }
  const int f = m.tele_bg_factor;
  m.tele_bg_k = tk;
  m.tele_bg_k.width = (tk.width + f - 1) / f;
  m.tele_bg_k.height = (tk.height + f - 1) / f;
  m.tele_bg_k.fx = tk.fx / f;
  m.tele_bg_k.fy = tk.fy / f;
  m.tele_bg_k.cx = (tk.cx + 0.5) / f - 0.5;
  m.tele_bg_k.cy = (tk.cy + 0.5) / f - 0.5;
  for (int y = 0; y < m.tele_bg_k.height; ++y)
    for (int x = 0; x < m.tele_bg_k.width; ++x) m.tele_bg_rays.push_back(m.tele_bg_k.pixelToRay({x, y}));
  const cv::Size wide(scene_.head.wide.intrinsics.width, scene_.head.wide.intrinsics.height);
  m.wide_noise.make(wide, scene_.noise_sigma, mix(scene_.seed ^ 0x1111));
  m.tele_noise.make(cv::Size(tk.width, tk.height), scene_.noise_sigma, mix(scene_.seed ^ 0x2222));
}

World::~World() = default;
World::World(World&& o) noexcept : scene_(std::move(o.scene_)), impl_(std::move(o.impl_)) {
  if (impl_) impl_->scene = &scene_;
}
World& World::operator=(World&& o) noexcept {
  scene_ = std::move(o.scene_);
  impl_ = std::move(o.impl_);
  if (impl_) impl_->scene = &scene_;
  return *this;
}

int World::nearestView(double heading_deg) const {
  int best = 0;
  double best_d = 1e9;
  for (std::size_t i = 0; i < scene_.views.size(); ++i) {
    double d = std::abs(wrap360(heading_deg - scene_.views[i]));
    d = std::min(d, 360 - d);
    if (d < best_d) {
      best_d = d;
      best = static_cast<int>(i);
    }
  }
  return best;
}

std::optional<geometry::PanTilt> World::pointAt(const Vector3d& p_world, double heading_deg) const {
  const auto pt = scene_.head.ptu.inverse(geometry::worldToHead(p_world, heading_deg));
  if (!pt) return std::nullopt;
  return scene_.head.ptu.clamp(*pt);
}

double World::bestViewFor(const Plate& p) const {
  double best = scene_.views.front(), best_d = 1e9;
  for (double v : scene_.views) {
    double d = std::abs(wrap360(p.azimuth_deg - v));
    d = std::min(d, 360 - d);
    if (d < best_d) {
      best_d = d;
      best = v;
    }
  }
  return best;
}

RenderStats World::renderStereo(double heading_deg, std::uint64_t frame_index, cv::Mat& left, cv::Mat& right) const {
  const Impl& m = *impl_;
  const auto& k = scene_.head.wide.intrinsics;
  left.create(k.height, k.width, CV_8UC3);
  right.create(k.height, k.width, CV_8UC3);
  const double h = wrap360(heading_deg);
  const Impl::ViewMaps* vm = nullptr;
  for (std::size_t i = 0; i < m.views.size(); ++i)
    if (std::abs(m.views[i].heading - h) < 1e-9) vm = &m.viewMaps(i);
  const CameraView lv = m.wideView(h, false), rv = m.wideView(h, true);
  if (vm) {
    cv::remap(m.atlas, left, vm->l1, vm->l2, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    if (vm->r1.empty())
      left.copyTo(right);
    else
      cv::remap(m.atlas, right, vm->r1, vm->r2, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  } else {
    cv::Mat a, b;
    m.buildMaps(lv, a, b);
    cv::remap(m.atlas, left, a, b, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    m.buildMaps(rv, a, b);
    cv::remap(m.atlas, right, a, b, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  }
  RenderStats st;
  st.plates_drawn = m.drawPlates(lv, left);
  m.drawPlates(rv, right);
  m.applyLighting(left, h, *this);
  m.applyLighting(right, h, *this);
  m.wide_noise.apply(left, scene_.seed * 0x100000001ULL + frame_index * 2);
  m.wide_noise.apply(right, scene_.seed * 0x100000001ULL + frame_index * 2 + 1);
  return st;
}

RenderStats World::renderTelephoto(const PtuSample& pose, double heading_deg, std::uint64_t frame_index,
                                   cv::Mat& out) const {
  const Impl& m = *impl_;
  const auto& k = scene_.head.ptu.telephoto;
  out.create(k.height, k.width, CV_8UC3);
  const CameraView v = m.teleView({pose.pan_deg, pose.tilt_deg}, heading_deg);
  // Background at low resolution through a per-frame map, then upsampled.
  cv::Mat map(m.tele_bg_k.height, m.tele_bg_k.width, CV_32FC2);
  const Eigen::Matrix3d R = v.world_from_cam.rotation();
  const Vector3d o = v.world_from_cam.translation();
  std::size_t i = 0;
  for (int y = 0; y < map.rows; ++y) {
    cv::Vec2f* row = map.ptr<cv::Vec2f>(y);
    for (int x = 0; x < map.cols; ++x, ++i) m.lookup(o, R * m.tele_bg_rays[i], row[x][0], row[x][1]);
  }
  cv::Mat small;
  cv::remap(m.atlas, small, map, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  if (small.size() == out.size())
    small.copyTo(out);
  else
    cv::resize(small, out, out.size(), 0, 0, cv::INTER_LINEAR);
  RenderStats st;
  st.plates_drawn = m.drawPlates(v, out);
  // Motion blur over the exposure: a box along the image motion (pan moves x, tilt moves y).
  const double t = scene_.head.telephoto_exposure_s;
  const double bx = std::abs(pose.pan_velocity_dps) * kDeg * k.fx * t;
  const double by = std::abs(pose.tilt_velocity_dps) * kDeg * k.fy * t;
  st.blur_px = std::hypot(bx, by);
  const int kx = std::clamp(static_cast<int>(std::lround(bx)), 1, k.width);
  const int ky = std::clamp(static_cast<int>(std::lround(by)), 1, k.height);
  if (kx > 1 || ky > 1) cv::blur(out, out, cv::Size(kx, ky), cv::Point(-1, -1), cv::BORDER_REFLECT);
  m.applyLighting(out, heading_deg, *this);
  m.tele_noise.apply(out, scene_.seed * 0x100000001ULL + 0x80000000ULL + frame_index);
  return st;
}

const Plate& World::plate(PlateKind kind, int index) const {
  return kind == PlateKind::kTarget ? scene_.targets.at(static_cast<std::size_t>(index))
                                    : scene_.distractors.at(static_cast<std::size_t>(index));
}

namespace {
std::vector<PlateInImage> platesIn(const Scene& s, const CameraView& v) {
  std::vector<PlateInImage> out;
  auto add = [&](const std::vector<Plate>& ps, PlateKind kind) {
    for (std::size_t i = 0; i < ps.size(); ++i) {
      Projected pr;
      if (!projectPlate(ps[i], v, pr)) continue;
      PlateInImage pi{kind, static_cast<int>(i), {}, {}, 0, pr.depth};
      pi.visible_fraction = visibleFraction(pr, v.k, pi.bbox);
      if (pi.visible_fraction <= 0) continue;
      const auto c = v.k.project(v.world_from_cam.inverse() * ps[i].centreWorld());
      pi.centre = c ? *c : Eigen::Vector2d(-1, -1);
      out.push_back(pi);
    }
  };
  add(s.targets, PlateKind::kTarget);
  add(s.distractors, PlateKind::kDistractor);
  return out;
}
}  // namespace

std::vector<PlateInImage> World::platesInWide(double heading_deg, bool right_camera) const {
  return platesIn(scene_, impl_->wideView(heading_deg, right_camera));
}

std::optional<std::pair<PlateKind, int>> World::rayHit(const Vector3d& o, const Vector3d& d) const {
  std::optional<std::pair<PlateKind, int>> best;
  double best_t = 1e30;
  auto test = [&](const std::vector<Plate>& ps, PlateKind kind) {
    for (std::size_t i = 0; i < ps.size(); ++i) {
      const Plate& p = ps[i];
      const Vector3d n = p.normalWorld();
      const double den = n.dot(d);
      if (den >= -1e-12) continue;  // parallel or hitting the back face
      const double t = n.dot(p.centreWorld() - o) / den;
      if (t <= 0 || t >= best_t) continue;
      const Vector3d q = o + t * d - p.centreWorld();
      const Vector3d right = n.cross(Vector3d(0, 1, 0)).normalized();
      if (std::abs(q.dot(right)) <= 0.5 * p.width_m && std::abs(q.y()) <= 0.5 * p.height_m) {
        best_t = t;
        best = std::make_pair(kind, static_cast<int>(i));
      }
    }
  };
  test(scene_.targets, PlateKind::kTarget);
  test(scene_.distractors, PlateKind::kDistractor);
  return best;
}

Sighting World::telephotoSees(const geometry::PanTilt& pt, double heading_deg) const {
  const CameraView v = impl_->teleView(pt, heading_deg);
  Sighting s;
  s.plates = platesIn(scene_, v);
  const Vector3d axis = v.world_from_cam.rotation() * Vector3d(0, 0, 1);
  if (const auto hit = rayHit(v.world_from_cam.translation(), axis)) {
    if (hit->first == PlateKind::kTarget)
      s.target = hit->second;
    else
      s.distractor = hit->second;
  }
  return s;
}

int World::targetSeen(const geometry::PanTilt& pt, double heading_deg, double min_visible) const {
  const Sighting s = telephotoSees(pt, heading_deg);
  if (s.target >= 0) return s.target;
  int best = -1;
  double best_fraction = min_visible;
  for (const auto& p : s.plates) {
    if (p.kind == PlateKind::kTarget && p.visible_fraction >= best_fraction) {
      best_fraction = p.visible_fraction;
      best = p.index;
    }
  }
  return best;
}

int World::judgeVerified(const geometry::PanTilt& pt, double heading_deg, cv::Point2f telephoto_px) const {
  const CameraView v = impl_->teleView(pt, heading_deg);
  const Vector3d ray = v.world_from_cam.rotation() * v.k.pixelToRay({telephoto_px.x, telephoto_px.y}).normalized();
  if (const auto hit = rayHit(v.world_from_cam.translation(), ray)) {
    if (hit->first == PlateKind::kTarget) return hit->second;
  }
  return targetSeen(pt, heading_deg);
}

// ------------------------------------------------------------------------------------------------

SimHead::SimHead(Scene scene)
    : world_(std::move(scene)),
      ptu_(world_.head().ptu_limits, world_.head().ptu_ringing),
      base_(world_.head().base_rotation_dps, world_.head().base_settle_s,
            world_.scene().views.empty() ? 0 : world_.scene().views.front()) {}

RenderStats SimHead::grabStereo(double now_s, cv::Mat& left, cv::Mat& right) {
  return world_.renderStereo(base_.headingAt(now_s), stereo_frames_++, left, right);
}

RenderStats SimHead::grabTelephoto(double now_s, cv::Mat& out) {
  PtuSample s = ptu_.at(now_s);
  // A turning base sweeps the telephoto camera too: its rate adds to the pan blur.
  if (base_.moving(now_s) && now_s < base_.arrivalTime() - world_.head().base_settle_s)
    s.pan_velocity_dps += base_.rateDps();
  return world_.renderTelephoto(s, base_.headingAt(now_s), tele_frames_++, out);
}

Sighting SimHead::telephotoSees(double now_s) const {
  const PtuSample s = ptu_.at(now_s);
  return world_.telephotoSees({s.pan_deg, s.tilt_deg}, base_.headingAt(now_s));
}

}  // namespace saccade::sim
