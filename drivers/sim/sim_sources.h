// The simulated world behind the device interfaces (hal/): the wide pair rendered on demand at
// the base's heading, the telephoto rendered at the PTU's pose (a hal::PoseSlot) paced like a
// 30 fps camera in world time, and what the world gives the head model (its own calibration, its
// task; its ground truth is the World itself).
#pragma once

#include <memory>

#include "hal/clock.h"
#include "hal/head_model.h"
#include "hal/pose_slot.h"
#include "hal/ptu.h"
#include "hal/tele_source.h"
#include "hal/wide_source.h"
#include "sim/ptu_model.h"

namespace saccade::sim {

class World;

std::unique_ptr<hal::WideSource> makeSimWide(const World& world);
std::unique_ptr<hal::TeleSource> makeSimTele(const World& world, const hal::PoseSlot& pose,
                                             const hal::WorldClock& clock);

// The scene's PTU limits as the pantilt contract states them.
pantilt::PtuLimits fromModelLimits(const PtuLimits& m);

// The scene's head: its stereo rig and PTU chain, whatever the cameras' sizes.
hal::HeadGeometry sceneGeometry(const World& world);
// The scene's sample, target count and headings (simulated: scored, headings from 0).
hal::SceneTask sceneTask(const World& world);

}  // namespace saccade::sim
