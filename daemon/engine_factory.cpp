// The engine factory. core/search is not in this build yet, so there is no engine: the daemon
// serves status, weights, watch, config and version, and `search` answers no_engine.
#include "engine_factory.h"

namespace saccade::daemon {

std::unique_ptr<SearchEngine> makeEngine(const Config&, Counters&, std::string& error) {
  error.clear();
  return nullptr;
}

}  // namespace saccade::daemon
