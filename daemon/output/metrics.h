// The daemon's counters in the Prometheus text exposition format (version 0.0.4), for the `metrics`
// request and node_exporter's textfile collector (metrics.textfile). Built from the `status`
// object (Controller::statusJson()): counters.*, the search's progress, the fault counts by kind,
// the PTU's and cameras' counters from devices. Pure functions; thread-safe.
#pragma once

#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace saccade::daemon::metrics {

inline constexpr const char* kContentType = "text/plain; version=0.0.4; charset=utf-8";

// Every family once, with # HELP and # TYPE lines before its samples; counters end in _total.
std::string fromStatus(const nlohmann::json& status);

// A valid metric name ([a-zA-Z_:][a-zA-Z0-9_:]*) and label name ([a-zA-Z_][a-zA-Z0-9_]*).
bool validMetricName(std::string_view name);
bool validLabelName(std::string_view name);
// A label value with \, " and newline escaped as the format asks.
std::string escapeLabel(std::string_view value);

// Writes text to path atomically: a temporary file beside it (a name node_exporter skips, not
// ending in .prom), mode 0644, then renamed over path. "" or the error, naming the file.
std::string writeTextfile(const std::string& path, const std::string& text);

}  // namespace saccade::daemon::metrics
