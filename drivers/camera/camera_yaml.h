// The daemon's "camera:" YAML section turned into CameraConfigs: left, right and tele blocks (or
// one side-by-side wide device). Configuration loader: throws CameraConfigError with
// file:line:column, the key and why (unknown keys included). Reentrant.
#pragma once

#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "camera/camera_config.h"

namespace YAML {
class Node;
}

namespace saccade::camera {

class CameraConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct CameraRigConfig {
  bool side_by_side = false;  // true: `left` is one device whose frames are left | right
  CameraConfig left;
  std::optional<CameraConfig> right;  // absent with side_by_side
  std::optional<CameraConfig> tele;
  // camera.rectification; also set in left's and right's `rectification`.
  std::shared_ptr<const calib::StereoCalibration> rectification;
};

// `camera` is the mapping under "camera:"; `where` prefixes messages (the file name). Keys of the
// section other than left, right, tele and side_by_side belong to the daemon and are left alone;
// inside a camera block every key must be known. Each block is validate()d.
// camera.rectification (written by `saccade-calib stereo`) is checked for shape and sense:
// matrices of the right size, positive focal lengths, orthonormal rotations, a horizontal
// rectified pair, and an image_size equal to the wide cameras' width and height.
// mono: one camera, camera.left alone (drivers.camera: webcam); right, tele, side_by_side and
// rectification are refused.
CameraRigConfig parseCameraRig(const YAML::Node& camera, const std::string& where, bool mono = false);

// One camera.rectification block on its own (the mapping under "rectification:"); `where`
// prefixes messages. Checks everything but the size against the cameras.
calib::StereoCalibration parseRectification(const YAML::Node& node, const std::string& where);

// The camera.rectification block for c, as YAML text indented by `indent` spaces (the key
// "rectification:" first), numbers with 17 significant digits so that parsing gives c back.
std::string rectificationYaml(const calib::StereoCalibration& c, int indent = 2);

}  // namespace saccade::camera
