// A simulated room read from a scene file (YAML; keys in docs/config.md, "## Simulated world").
// loadScene() is the only place that throws (SceneError, naming file, key and line); the Scene
// value is then immutable data, safe to share read-only between threads.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "geometry/camera.h"
#include "geometry/pan_tilt.h"
#include "sim/ptu_model.h"

namespace saccade::sim {

class SceneError : public std::runtime_error {
 public:
  // what() reads "FILE:LINE: KEY: message" (LINE omitted when unknown).
  SceneError(const std::string& file, int line, const std::string& key, const std::string& message);
  const std::string& file() const { return file_; }
  int line() const { return line_; }  // 1-based; 0 when unknown
  const std::string& key() const { return key_; }

 private:
  std::string file_;
  int line_;
  std::string key_;
};

// A planar object in the room: an image plate (a poster, a sign, a box face) or a colour plate.
// The plate is vertical; its centre is at (azimuth, elevation, distance) from the robot origin in
// the world frame; yaw_deg turns it about the vertical, 0 = facing the robot.
struct Plate {
  std::string image_path;  // resolved (absolute or relative to the working directory); "" for colour
  cv::Mat image;           // CV_8UC3 BGR (a colour plate is a 1x1 image of its colour)
  double width_m = 0.5;
  double height_m = 0;  // image plates: width_m * rows / cols unless given
  double azimuth_deg = 0;
  double elevation_deg = 0;
  double distance_m = 3;
  double yaw_deg = 0;
  int line = 0;  // scene-file line of this entry, for messages

  Eigen::Vector3d centreWorld() const;
  // Corners in the world frame: top-left, top-right, bottom-right, bottom-left as seen from the
  // front (image corners (0,0), (w,0), (w,h), (0,h)).
  std::array<Eigen::Vector3d, 4> cornersWorld() const;
  Eigen::Vector3d normalWorld() const;  // unit, pointing out of the front face
};

struct Lighting {
  double gain = 1.0;  // out = gain * in + offset, per view
  double offset = 0;
};

// Head geometry and dynamics: an optional `head:` block of the scene file; defaults match the
// issue (640x480 at 90 deg, baseline 0.12 m; telephoto 1280x960 at 12 deg).
struct HeadConfig {
  geometry::StereoRig wide{geometry::Intrinsics::fromHorizontalFov(640, 480, 90), 0.12};
  geometry::PanTiltKinematics ptu;  // limits mirrored from ptu_limits
  PtuLimits ptu_limits;
  PtuRinging ptu_ringing;
  double telephoto_exposure_s = 0.01;  // motion blur = |angular velocity| * exposure
  double base_rotation_dps = 18;       // robot base: 90 deg in 5 s (the paper: 20 s for 4 x 90)
  double base_settle_s = 0;            // extra wait after each rotation
};

struct Scene {
  std::string name;
  std::filesystem::path file;  // the scene file itself
  // Room: either an equirectangular panorama (at infinity) or a box of four walls.
  std::string panorama_path;
  cv::Mat panorama;                        // CV_8UC3, tone-mapped if it was HDR
  std::array<std::string, 4> wall_paths;   // front, right, back, left (azimuth 0, 90, 180, 270)
  std::array<cv::Mat, 4> walls;            // CV_8UC3
  Eigen::Vector3d room_size_m{6, 6, 2.8};  // width (x), depth (z), height; robot at the centre
  double camera_height_m = 1.3;            // head origin above the floor (walls rooms)
  cv::Vec3b floor_bgr{70, 90, 110};
  cv::Vec3b ceiling_bgr{225, 230, 230};
  bool hasPanorama() const { return !panorama.empty(); }

  std::string sample_path;
  cv::Mat sample;            // CV_8UC3, the image the robot is told to search for
  bool sample_grey = false;  // sample_grey: sample is the file's luminance (as 3 channels)
  std::vector<Plate> targets;
  std::vector<Plate> distractors;
  std::vector<double> views{0, 90, 180, 270};  // robot headings, degrees
  std::vector<Lighting> lighting;              // one per view (filled with defaults if absent)
  double noise_sigma = 2.0;                    // Gaussian sensor noise, grey levels
  std::uint64_t seed = 1;
  HeadConfig head;
};

// Reads and checks a scene file; image paths are relative to the scene file's folder.
// Throws SceneError (file, key, line) for a syntax error, an unknown key, a missing or unreadable
// image, a wrong type, or an angle or size out of range.
Scene loadScene(const std::filesystem::path& file);
// The same from YAML text; `file` names it in messages and resolves relative paths.
Scene parseScene(const std::string& yaml_text, const std::filesystem::path& file);

// Loads an image for a scene: 8-bit (any channels -> BGR) or HDR EXR (tone-mapped: log-average
// key 0.18, Reinhard L/(1+L), gamma 2.2). Empty on failure.
cv::Mat loadSceneImage(const std::filesystem::path& path);

}  // namespace saccade::sim
