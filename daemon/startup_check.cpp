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

std::string checkStartup(const Config& config) {
  const auto& d = config.drivers;
  const bool all_sim = d.camera == "sim" && d.ptu == "sim" && d.base == "sim";
  if (all_sim) return checkEngine(config);
#ifdef SACCADE_HAVE_SIM_ENGINE
  // The scene, as makeDevices() loads it; the devices themselves are opened by start-up only.
  if (d.camera != "sim" && !config.sim.mock_hardware) return "";
  Devices dev;
  try {
    dev.world = std::make_unique<sim::World>(sim::loadScene(config.sim.scene));
  } catch (const sim::SceneError& e) {
    return e.what();
  } catch (const std::exception& e) {
    return "scene " + config.sim.scene + ": " + e.what();
  }
  if (!config.sim.mock_hardware) return "";
  // The mock hardware is built over the world (camera sizes against the scene's head) and dropped;
  // it opens nothing outside the process.
  dev.clock = std::make_unique<WorldClock>(1.0);
  dev.pose = std::make_unique<PoseSlot>();
  return makeMockHardware(config, dev);
#else
  // Without a search engine, start-up refuses every real driver (makeEngine opens nothing then).
  Counters counters;
  std::string error;
  (void)makeEngine(config, counters, error);
  return error;
#endif
}

}  // namespace saccade::daemon
