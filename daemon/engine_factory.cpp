// The engine factory: the simulated world when every driver is "sim". Hardware drivers (v4l2,
// canopen, modbus) are not wired into an engine yet and are refused with a clear message.
#include "engine_factory.h"

#ifdef SACCADE_HAVE_SIM_ENGINE
#include "sim_engine.h"
#endif

namespace saccade::daemon {

std::unique_ptr<SearchEngine> makeEngine(const Config& config, Counters& counters, std::string& error) {
  error.clear();
#ifdef SACCADE_HAVE_SIM_ENGINE
  if (config.drivers.camera == "sim" && config.drivers.ptu == "sim") return makeSimEngine(config, counters, error);
#else
  (void)counters;
  if (config.drivers.camera == "sim" && config.drivers.ptu == "sim") return nullptr;  // no engine built in
#endif
  error = "drivers camera=" + config.drivers.camera + " ptu=" + config.drivers.ptu +
          ": only the sim drivers are wired into saccaded so far";
  return nullptr;
}

}  // namespace saccade::daemon
