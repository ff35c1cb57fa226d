// Logging setup (spdlog, asynchronous) and structured events. Under systemd (JOURNAL_STREAM set)
// or with logging.sink: journal, records go to the journal, events with SACCADE_* fields;
// otherwise to stderr. All functions are thread-safe after setup().
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "config/config.h"

namespace saccade::daemon::logging {

enum class Sink { Stderr, Journal };

// Installs the asynchronous default logger. Safe to call once, before threads start.
Sink setup(const LoggingConfig& config);
void setLevel(const std::string& level);
Sink sink();
// Flushes and stops the logger thread (at exit).
void shutdown();

using Field = std::pair<std::string_view, std::string>;

enum class Level { Info, Warning, Error };

// One readable line (message) plus, in the journal, SACCADE_EVENT=<kind> and SACCADE_<KEY>=value
// for each field (keys upper-cased), e.g. event("fixation", "fixation 3 at ...", {{"fixation", "3"}}).
// level: spdlog's level on stderr, PRIORITY 6 / 4 / 3 in the journal.
void event(std::string_view kind, const std::string& message, const std::vector<Field>& fields = {},
           Level level = Level::Info);

}  // namespace saccade::daemon::logging
