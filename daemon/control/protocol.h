// The control protocol (docs/protocol.md): newline-delimited JSON, versioned. Parsing and
// validation of one request line and formatting of replies and events; pure functions, thread-safe.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "common/error.h"
#include "common/result.h"

namespace saccade::daemon::protocol {

using nlohmann::json;

inline constexpr int kVersion = 1;
// Deepest nesting of objects and arrays a request may have (a request needs 2).
inline constexpr int kMaxDepth = 16;
// Largest weight `weights --set` takes.
inline constexpr double kMaxWeight = 1e6;
// The fastest rate `live` sends frames at (a viewer's rate), and its default.
inline constexpr double kMaxLiveRateHz = 10;

enum class Command {
  Status,
  Search,
  Stop,
  Pause,
  Resume,
  Weights,
  Snapshot,
  Watch,
  Config,
  Version,
  BaseConfirm,
  View,     // the live pictures (wide overlay, telephoto outline) into a folder, as snapshot
  Metrics,  // the counters in the Prometheus text format
  Record,   // record start (the bag's descriptor comes with the line) | stop
  Live,     // the live stream (docs/live-view.md): frames at a bounded rate, and the events
};

// The error codes are the runtime path's (common/error.h): a command method's code reaches the
// client as the engine chose it.
using ErrorCode = saccade::ErrorCode;

using saccade::toString;
std::string_view toString(Command c);
std::optional<Command> commandFromString(std::string_view s);

// Commands that change the daemon's state need root or the configured group.
bool isMutating(Command c, const json& request);

struct Request {
  Command cmd = Command::Status;
  json id;    // echoed in the reply (null when absent)
  json body;  // the whole request object, fields validated for cmd
};

// The runtime path's Error (code, message) and the request's id where it could be read.
struct Error : saccade::Error {
  json id;
};

// Parses and validates one line (without the newline).
saccade::Result<Request, Error> parseRequest(std::string_view line);

// One reply line each, newline-terminated.
std::string okReply(const json& id, const json& result);
std::string errorReply(const json& id, ErrorCode code, std::string_view message);
std::string errorReply(const json& id, const saccade::Error& error);
std::string eventLine(const json& event);

}  // namespace saccade::daemon::protocol
