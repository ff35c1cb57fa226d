// The head-model provider (issue 28): what the engine aims with and scores against, asked of the
// devices' side instead of branching on which world is behind them. It gives the wide stereo rig
// and the PTU chain (for the sizes the cameras negotiated) and, where the world behind the
// devices knows it, the task (a simulated scene's or a recording's sample, count and headings)
// and the ground truth for scoring (a simulated world's; absent on a robot).
//
// The wiring (daemon/devices, makeDevices) composes one from a geometry (the scene's, a
// recording's, the webcam's or the head: section's, e.g. sim::sceneGeometry(), webcamGeometry())
// and what the world knows (sim::sceneFacts(), the recording's).
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "geometry/camera.h"
#include "geometry/pan_tilt.h"

namespace saccade::sim {
class World;
}

namespace saccade::hal {

// What a search asks for when its request leaves it out, where the world behind the devices
// knows it.
struct SceneTask {
  std::string sample;         // the sample image's path
  bool sample_grey = false;   // searched for by its luminance (when the request names this sample)
  int targets = 0;            // how many there are (the request's default count)
  std::vector<double> views;  // the headings to search, degrees
  // A simulated world: views beyond `views` are headings from 0 (not around the current one),
  // and a search's result is scored (found_true, false_positives, scene_targets).
  bool simulated = false;
};

// The geometry of one head, as functions of the wide pair's size (known once the cameras are
// open). The kinematics' limits are left at their defaults: the engine applies the PTU's own.
struct HeadGeometry {
  std::function<geometry::StereoRig(cv::Size wide)> rig;
  std::function<geometry::PanTiltKinematics(cv::Size wide)> kinematics;
};

// What the world behind the devices knows beyond them.
struct WorldFacts {
  const sim::World* truth = nullptr;  // for scoring; null on a robot (and behind a webcam)
  std::optional<SceneTask> task;      // none on a robot
};

// Thread-safety: immutable after construction; read by the controller thread.
class HeadModel {
 public:
  virtual ~HeadModel() = default;
  virtual geometry::StereoRig rig(cv::Size wide) const = 0;
  virtual geometry::PanTiltKinematics kinematics(cv::Size wide) const = 0;
  virtual const sim::World* truth() const = 0;
  virtual const SceneTask* task() const = 0;  // null: the request names the sample and the views
};

std::unique_ptr<HeadModel> makeHeadModel(HeadGeometry geometry, WorldFacts facts);

}  // namespace saccade::hal
