// The effective configuration as JSON (the `config` command). A pure function.
#pragma once

#include <nlohmann/json.hpp>

#include "config/config.h"

namespace saccade::daemon {

nlohmann::json toJson(const Config& c);

}  // namespace saccade::daemon
