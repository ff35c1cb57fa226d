// The core parameters both search engines (sim_engine.cpp, hw_engine.cpp) build from the daemon
// configuration: one place, so that the simulated and the real head search alike. Free functions
// of a Config; thread-safe.
#pragma once

#include <memory>
#include <string>

#include "config.h"
#include "search/search.h"
#include "verify/locator.h"
#include "verify/verifier.h"

namespace saccade::daemon {

verify::VerifierParams verifierParams(const Config& c);
verify::LocatorParams locatorParams(const Config& c);
search::SearchParams searchParams(const Config& c);
// The sample-evidence locator for a search, or null when search.sample_evidence is off or the
// sample cannot be located (too few SIFT keypoints): then the search runs on saliency alone,
// which is logged as a warning.
std::shared_ptr<const verify::Locator> makeLocator(const Config& c, const std::string& sample_path);

}  // namespace saccade::daemon
