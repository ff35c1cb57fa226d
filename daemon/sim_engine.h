// The search engine over the simulated world (drivers: sim): core/search's SearchMachine on the
// controller thread, and the pipeline threads of threads.h around it: grab (renders the wide
// stereo pair into the frame pool), saliency-N (a pool sharing one job queue), ptu (PTU and base
// dynamics in scaled real time, the stabilisation wait) and verifier (SIFT on telephoto frames
// rendered at the PTU's pose). Public methods are controller-thread-bound (SearchEngine).
#pragma once

#include <memory>
#include <string>

#include "config.h"
#include "counters.h"
#include "search_engine.h"

namespace saccade::daemon {

// Loads the scene; nullptr and error on failure (the scene loader's file:line message).
std::unique_ptr<SearchEngine> makeSimEngine(const Config& config, Counters& counters, std::string& error);

}  // namespace saccade::daemon
