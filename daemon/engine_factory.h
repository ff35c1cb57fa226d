// Builds the search engine the configuration asks for (drivers, pipeline, core/search), or none
// where this build has no search engine. Called once from main, before READY=1.
#pragma once

#include <memory>
#include <string>

#include "config/config.h"
#include "engine/counters.h"
#include "engine/search_engine.h"
#include "output/live_stream.h"

namespace saccade::daemon {

// nullptr and error "" when no engine is built in; nullptr and an error when devices failed.
std::unique_ptr<SearchEngine> makeEngine(const Config& config, Counters& counters, std::string& error);

// What start-up checks beyond the configuration's own parse, without opening a device (saccaded
// --check-config): the simulated world's engine is built and dropped (its scene file parsed, its
// images read, the head fitted); real drivers are checked as far as their sections go, which
// parseConfig has done. "" or the error start-up would report.
std::string checkEngine(const Config& config);

// The live stream's encoder (encodeLive) where the search engine is built in, else null.
LiveStream::Encoder liveEncoder();

}  // namespace saccade::daemon
