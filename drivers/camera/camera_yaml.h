// The daemon's "camera:" YAML section turned into CameraConfigs: left, right and tele blocks (or
// one side-by-side wide device). Configuration loader: throws CameraConfigError with
// file:line:column, the key and why (unknown keys included). Reentrant.
#pragma once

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
  bool side_by_side = false;      // true: `left` is one device whose frames are left | right
  CameraConfig left;
  std::optional<CameraConfig> right;  // absent with side_by_side
  std::optional<CameraConfig> tele;
};

// `camera` is the mapping under "camera:"; `where` prefixes messages (the file name). Keys of the
// section other than left, right, tele and side_by_side belong to the daemon and are left alone;
// inside a camera block every key must be known. Each block is validate()d.
CameraRigConfig parseCameraRig(const YAML::Node& camera, const std::string& where);

}  // namespace saccade::camera
