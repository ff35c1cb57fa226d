// The engine factory: one engine over the configured devices (the simulated world's, time-scaled,
// when every driver is "sim").
#include "engine_factory.h"

#ifdef SACCADE_HAVE_SIM_ENGINE
#include "engine/engine.h"
#endif

namespace saccade::daemon {

std::unique_ptr<SearchEngine> makeEngine(const Config& config, Counters& counters, std::string& error) {
  error.clear();
  const auto& d = config.drivers;
#ifdef SACCADE_HAVE_SIM_ENGINE
  (void)d;
  return makeSearchEngine(config, counters, error);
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

LiveStream::Encoder liveEncoder() {
#ifdef SACCADE_HAVE_SIM_ENGINE
  return [](const LiveFrame& f) { return encodeLive(f); };
#else
  return nullptr;
#endif
}

}  // namespace saccade::daemon
