// Builds the search engine the configuration asks for (drivers, pipeline, core/search), or none
// where this build has no search engine. Called once from main, before READY=1.
#pragma once

#include <memory>
#include <string>

#include "config.h"
#include "counters.h"
#include "search_engine.h"

namespace saccade::daemon {

// nullptr and error "" when no engine is built in; nullptr and an error when devices failed.
std::unique_ptr<SearchEngine> makeEngine(const Config& config, Counters& counters, std::string& error);

}  // namespace saccade::daemon
