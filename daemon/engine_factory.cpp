// The engine factory: the simulated world (time-scaled) when every driver is "sim", the hardware
// engine (real time, over the configured drivers) otherwise.
#include "engine_factory.h"

#ifdef SACCADE_HAVE_SIM_ENGINE
#include "hw_engine.h"
#include "sim_engine.h"
#endif

namespace saccade::daemon {

std::unique_ptr<SearchEngine> makeEngine(const Config& config, Counters& counters, std::string& error) {
  error.clear();
  const auto& d = config.drivers;
#ifdef SACCADE_HAVE_SIM_ENGINE
  if (d.camera == "sim" && d.ptu == "sim" && d.base == "sim") return makeSimEngine(config, counters, error);
  // Any real driver, or an external or absent base: the hardware engine. It runs in real time, so
  // sim.time_scale does not apply to it.
  return makeHwEngine(config, counters, error);
#else
  (void)counters;
  if (d.camera == "sim" && d.ptu == "sim" && d.base == "sim") return nullptr;  // no engine built in
  error = "drivers camera=" + d.camera + " ptu=" + d.ptu + " base=" + d.base +
          ": this saccaded was built without core/search, core/verify and drivers/sim, so it has no search engine";
  return nullptr;
#endif
}

std::string checkEngine(const Config& config) {
  const auto& d = config.drivers;
  if (d.camera != "sim" || d.ptu != "sim" || d.base != "sim") return "";  // devices: opened at start only
  Counters counters;
  std::string error;
  auto engine = makeEngine(config, counters, error);
  return error;
}

}  // namespace saccade::daemon
