#include "startup_check.h"

#include <exception>
#include <memory>

#include "engine/counters.h"
#include "engine_factory.h"

#ifdef SACCADE_HAVE_SIM_ENGINE
#include "devices/devices.h"
#include "devices/mock_hardware.h"
#include "sim/scene.h"
#include "sim/world.h"
#endif

namespace saccade::daemon {

Status checkStartup(const Config& config) {
  const auto& d = config.drivers;
  const bool all_sim = d.camera == "sim" && d.ptu == "sim" && d.base == "sim";
  if (all_sim) return checkEngine(config);
#ifdef SACCADE_HAVE_SIM_ENGINE
  // The scene, as makeDevices() loads it; the devices themselves are opened by start-up only.
  if (d.camera != "sim" && !config.sim.mock_hardware) return Ok{};
  Devices dev;
  try {
    dev.world = std::make_unique<sim::World>(sim::loadScene(config.sim.scene));
  } catch (const sim::SceneError& e) {
    return invalidArgument(e.what());
  } catch (const std::exception& e) {
    return fail(ErrorCode::IoError, "scene " + config.sim.scene + ": " + e.what());
  }
  if (!config.sim.mock_hardware) return Ok{};
  // The mock hardware is built over the world (camera sizes against the scene's head) and dropped;
  // it opens nothing outside the process.
  dev.clock = std::make_unique<WorldClock>(1.0);
  dev.pose = std::make_unique<PoseSlot>();
  if (std::string e = makeMockHardware(config, dev); !e.empty()) return fail(ErrorCode::IoError, e);
  return Ok{};
#else
  // Without a search engine, start-up refuses every real driver (makeEngine opens nothing then).
  Counters counters;
  if (auto engine = makeEngine(config, counters); !engine) return fail(engine.error());
  return Ok{};
#endif
}

}  // namespace saccade::daemon
