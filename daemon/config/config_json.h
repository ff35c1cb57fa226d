// The effective configuration as JSON (the `config` command). A pure function.
#pragma once

#include <nlohmann/json.hpp>

#include "config/config.h"

namespace saccade::daemon {

// Every key of the schema (config/schema.h) by its sections, and "path".
nlohmann::json toJson(const Config& c);

// The drivers' sections as the dump shows them (the schema's camera, ptu and base keys).
nlohmann::json cameraSectionJson(const CameraConfig& c);
nlohmann::json ptuSectionJson(const pantilt::PtuDriverConfig& p);
nlohmann::json baseSectionJson(const BaseConfig& b);

}  // namespace saccade::daemon
