// Builds the search engine the configuration asks for (drivers, pipeline, core/search), or none
// where this build has no search engine. Called once from main, before READY=1.
#pragma once

#include <memory>
#include <string>

#include "common/error.h"
#include "config/config.h"
#include "engine/counters.h"
#include "engine/search_engine.h"
#include "output/live_stream.h"

namespace saccade::daemon {

// The engine, or nullptr when none is built in and every driver is simulated; no_engine when
// none is built in and real drivers are asked for, io_error when a device failed.
Result<std::unique_ptr<SearchEngine>, Error> makeEngine(const Config& config, Counters& counters);

// What start-up checks beyond the configuration's own parse, without opening a device (saccaded
// --check-config): the simulated world's engine is built and dropped (its scene file parsed, its
// images read, the head fitted); real drivers are checked as far as their sections go, which
// parseConfig has done. Ok, or the error start-up would report.
Status checkEngine(const Config& config);

// The live stream's encoder (encodeLive) where the search engine is built in, else null.
LiveStream::Encoder liveEncoder();

}  // namespace saccade::daemon
