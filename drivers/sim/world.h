// The simulated world: renders the wide stereo pair at a robot heading and the telephoto view at a
// PTU pose from a Scene, and answers ground truth (which target or distractor a view sees).
// World is immutable after construction: its const methods may be called from several threads at
// once (each with its own output images). SimHead (below) adds state and is thread-compatible.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "geometry/camera.h"
#include "geometry/pan_tilt.h"
#include "sim/ptu_model.h"
#include "sim/robot_base.h"
#include "sim/scene.h"

namespace saccade::sim {

enum class PlateKind { kTarget, kDistractor };

// A plate's footprint in one camera image.
struct PlateInImage {
  PlateKind kind;
  int index;                // into Scene::targets or Scene::distractors
  Eigen::Vector2d centre;   // projection of the plate centre (pixels)
  cv::Rect2d bbox;          // bounding box of the projected corners, clipped to the image
  double visible_fraction;  // projected area inside the image / whole projected area, in [0, 1]
  double depth_m;           // plate centre's depth in this camera
};

// What a telephoto fixation sees, for scoring.
struct Sighting {
  int target = -1;                   // target index whose plate the optical axis hits first, or -1
  int distractor = -1;               // distractor index hit first, or -1 (at most one of the two is >= 0)
  std::vector<PlateInImage> plates;  // every plate at least partly in the telephoto frame
};

struct RenderStats {
  int plates_drawn = 0;
  double blur_px = 0;  // length of the motion blur applied (telephoto)
};

class World {
 public:
  // Builds the background atlas and the noise banks; the per-view lookup maps of the wide
  // cameras are built on the first render of each view (thread-safe, once).
  explicit World(Scene scene);
  ~World();
  World(World&&) noexcept;
  World& operator=(World&&) noexcept;

  const Scene& scene() const { return scene_; }
  const HeadConfig& head() const { return scene_.head; }
  const geometry::StereoRig& stereoRig() const { return scene_.head.wide; }
  const geometry::PanTiltKinematics& ptuKinematics() const { return scene_.head.ptu; }

  // Renders the rectified wide pair (CV_8UC3, wide intrinsics' size) at a robot heading.
  // frame_index selects the sensor noise deterministically (same seed + index = same pixels).
  // Lighting is that of the nearest view heading. Headings that are not views are rendered
  // correctly but more slowly (no precomputed maps).
  RenderStats renderStereo(double heading_deg, std::uint64_t frame_index, cv::Mat& left, cv::Mat& right) const;
  // Renders the telephoto frame (CV_8UC3) at a PTU pose. The pose is sampled as given (it should
  // include the ringing); a velocity blurs the frame along the motion by |velocity| * exposure.
  RenderStats renderTelephoto(const PtuSample& pose, double heading_deg, std::uint64_t frame_index, cv::Mat& out) const;

  // Ground truth.
  std::vector<PlateInImage> platesInWide(double heading_deg, bool right_camera = false) const;
  Sighting telephotoSees(const geometry::PanTilt& pt, double heading_deg) const;
  // Ground truth for scoring a fixation: the target the telephoto optical axis hits, else the
  // target with the largest share (at least min_visible) of its plate inside the telephoto frame;
  // -1 when none.
  int targetSeen(const geometry::PanTilt& pt, double heading_deg, double min_visible = 0.5) const;
  // Ground truth for a verified fixation: the target whose plate the ray through the verified
  // outline's centre (a telephoto pixel) hits first, so that a verified partial view of a target
  // counts as that target; else targetSeen().
  int judgeVerified(const geometry::PanTilt& pt, double heading_deg, cv::Point2f telephoto_px) const;
  // The first plate (nearest) the world-frame ray from origin o along d hits, as (kind, index).
  std::optional<std::pair<PlateKind, int>> rayHit(const Eigen::Vector3d& o_world, const Eigen::Vector3d& d_world) const;
  const Plate& plate(PlateKind kind, int index) const;

  // Index of the view whose heading is nearest (for lighting).
  int nearestView(double heading_deg) const;
  // Pan/tilt (inverse kinematics, clamped to the limits) that centre a world point in the
  // telephoto view at a robot heading; nullopt if the kinematics has no solution.
  std::optional<geometry::PanTilt> pointAt(const Eigen::Vector3d& p_world, double heading_deg) const;
  // The view heading from which a plate is nearest the image centre (ground truth for demos).
  double bestViewFor(const Plate& p) const;

 private:
  struct Impl;
  Scene scene_;
  std::unique_ptr<Impl> impl_;
};

// The whole simulated head over time: world + PTU model + robot base, driven by the caller's time.
// Thread-compatible (one owner, or external locking).
class SimHead {
 public:
  explicit SimHead(Scene scene);
  World& world() { return world_; }
  const World& world() const { return world_; }
  PtuModel& ptu() { return ptu_; }
  RobotBase& base() { return base_; }
  const RobotBase& base() const { return base_; }

  // Grabs at time now_s (frame counters advance, so the noise differs frame to frame).
  RenderStats grabStereo(double now_s, cv::Mat& left, cv::Mat& right);
  RenderStats grabTelephoto(double now_s, cv::Mat& out);
  // Ground truth for the PTU's pose at now_s.
  Sighting telephotoSees(double now_s) const;

 private:
  World world_;
  PtuModel ptu_;
  RobotBase base_;
  std::uint64_t stereo_frames_ = 0;
  std::uint64_t tele_frames_ = 0;
};

}  // namespace saccade::sim
