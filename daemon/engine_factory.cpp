// The engine factory: one engine over the configured devices (the simulated world's, time-scaled,
// when every driver is "sim").
#include "engine_factory.h"

#ifdef SACCADE_HAVE_SIM_ENGINE
#include "engine/engine.h"
#endif

namespace saccade::daemon {

Result<std::unique_ptr<SearchEngine>, Error> makeEngine(const Config& config, Counters& counters) {
  const auto& d = config.drivers;
#ifdef SACCADE_HAVE_SIM_ENGINE
  (void)d;
  return makeSearchEngine(config, counters);
#else
  (void)counters;
  if (d.camera == "sim" && d.ptu == "sim" && d.base == "sim")
    return std::unique_ptr<SearchEngine>();  // no engine built in
  return fail(ErrorCode::NoEngine,
              "drivers camera=" + d.camera + " ptu=" + d.ptu + " base=" + d.base +
                  ": this saccaded was built without core/search, core/verify and drivers/sim, so it has no search "
                  "engine");
#endif
}

Status checkEngine(const Config& config) {
  const auto& d = config.drivers;
  if (d.camera != "sim" || d.ptu != "sim" || d.base != "sim") return Ok{};  // devices: opened at start only
  Counters counters;
  if (auto engine = makeEngine(config, counters); !engine) return fail(engine.error());
  return Ok{};
}

LiveStream::Encoder liveEncoder() {
#ifdef SACCADE_HAVE_SIM_ENGINE
  return [](const LiveFrame& f) { return encodeLive(f); };
#else
  return nullptr;
#endif
}

}  // namespace saccade::daemon
