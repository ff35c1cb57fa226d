// Control protocol parsing and validation.
#include "control/protocol.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <set>
#include <utility>
#include <vector>

#include "attention/strategy.h"

namespace saccade::daemon::protocol {

namespace {

constexpr std::array<std::pair<Command, std::string_view>, 15> kCommands{{
    {Command::Status, "status"},
    {Command::Search, "search"},
    {Command::Stop, "stop"},
    {Command::Pause, "pause"},
    {Command::Resume, "resume"},
    {Command::Weights, "weights"},
    {Command::Snapshot, "snapshot"},
    {Command::Watch, "watch"},
    {Command::Config, "config"},
    {Command::Version, "version"},
    {Command::BaseConfirm, "base_confirm"},
    {Command::View, "view"},
    {Command::Metrics, "metrics"},
    {Command::Record, "record"},
    {Command::Live, "live"},
}};

using Parsed = saccade::Result<Request, Error>;

Parsed bad(const json& id, ErrorCode code, std::string message) {
  return Parsed::failure(Error{{code, std::move(message)}, id});
}

// Checks the fields a command allows: Ok, or bad_request and why.
Status checkFields(Command cmd, const json& j) {
  auto allowOnly = [&](std::initializer_list<std::string_view> extra) -> Status {
    for (auto it = j.begin(); it != j.end(); ++it) {
      const std::string& k = it.key();
      if (k == "v" || k == "cmd" || k == "id") continue;
      bool ok = false;
      for (auto e : extra) ok = ok || k == e;
      if (!ok) return fail(ErrorCode::BadRequest, "unknown field '" + k + "' for " + std::string(toString(cmd)));
    }
    return Ok{};
  };
  switch (cmd) {
    case Command::Search: {
      if (Status m = allowOnly({"sample", "count", "strategy", "views", "fd"}); !m) return m;
      if (j.contains("fd") && !j["fd"].is_boolean())
        return fail(ErrorCode::BadRequest,
                    "\"fd\" must be true (the sample's descriptor comes with the line) or false");
      if (!j.contains("sample") || !j["sample"].is_string() || j["sample"].get<std::string>().empty())
        return fail(ErrorCode::BadRequest, "search needs \"sample\": the path of the sample image");
      if (!j.contains("count") || !j["count"].is_number_integer())
        return fail(ErrorCode::BadRequest, "search needs \"count\": the number of objects, an integer");
      if (j["count"].get<long long>() < 1 || j["count"].get<long long>() > 1000)
        return fail(ErrorCode::BadRequest, "\"count\" must be in [1, 1000]");
      if (j.contains("strategy")) {
        const json& s = j["strategy"];
        const auto& names = attention::kStrategyNames;
        if (!s.is_string() || std::find(names.begin(), names.end(), s.get<std::string>()) == names.end())
          return fail(ErrorCode::BadRequest, "\"strategy\" must be one of " + attention::strategyList());
      }
      if (j.contains("views")) {
        if (!j["views"].is_number_integer() || j["views"].get<long long>() < 1 || j["views"].get<long long>() > 64)
          return fail(ErrorCode::BadRequest, "\"views\" must be an integer in [1, 64]");
      }
      return Ok{};
    }
    case Command::Weights: {
      if (Status m = allowOnly({"set"}); !m) return m;
      if (j.contains("set")) {
        const json& s = j["set"];
        if (!s.is_array() || s.size() != 45)
          return fail(ErrorCode::BadRequest, "\"set\" must be an array of the 45 weights of eq. (1)");
        // Bounded so that no sum of a group overflows and no weight prints as null (issue 18).
        for (const auto& w : s) {
          if (!w.is_number() || !std::isfinite(w.get<double>()) || w.get<double>() < 0 || w.get<double>() > kMaxWeight)
            return fail(ErrorCode::BadRequest, "\"set\": every weight must be a number in [0, 1e6]");
        }
      }
      return Ok{};
    }
    case Command::Snapshot:
    case Command::View: {
      if (Status m = allowOnly({"dir", "fd"}); !m) return m;
      if (j.contains("fd") && !j["fd"].is_boolean())
        return fail(ErrorCode::BadRequest,
                    "\"fd\" must be true (the folder's descriptor comes with the line) or false");
      if (!j.contains("dir") || !j["dir"].is_string() || j["dir"].get<std::string>().empty() ||
          j["dir"].get<std::string>()[0] != '/')
        return fail(ErrorCode::BadRequest, std::string(toString(cmd)) + " needs \"dir\": an absolute folder path");
      return Ok{};
    }
    case Command::Record: {
      // The daemon never opens a client's path: start takes the file's descriptor only.
      if (Status m = allowOnly({"action", "file", "fd"}); !m) return m;
      if (!j.contains("action") || !j["action"].is_string() || (j["action"] != "start" && j["action"] != "stop"))
        return fail(ErrorCode::BadRequest, "record needs \"action\": \"start\" or \"stop\"");
      if (j["action"] == "stop") {
        if (j.contains("file") || j.contains("fd"))
          return fail(ErrorCode::BadRequest, "record stop takes no \"file\" or \"fd\"");
        return Ok{};
      }
      if (!j.contains("fd") || j["fd"] != true)
        return fail(ErrorCode::BadRequest,
                    "record start needs \"fd\": true, the bag's descriptor with the line (the daemon opens no client's "
                    "path)");
      if (!j.contains("file") || !j["file"].is_string() || j["file"].get<std::string>().empty())
        return fail(ErrorCode::BadRequest, "record start needs \"file\": the name of the file the descriptor is");
      return Ok{};
    }
    case Command::BaseConfirm: {
      // The answer to a rotate_request event (drivers.base: external). The request's number is
      // "request", not "id": "id" stays the protocol's echo field for every command.
      if (Status m = allowOnly({"request", "ok", "heading", "reason"}); !m) return m;
      if (!j.contains("request") || !j["request"].is_number_integer() || j["request"].get<long long>() < 1)
        return fail(ErrorCode::BadRequest,
                    "base_confirm needs \"request\": the number of the rotate_request event, an integer >= 1");
      if (!j.contains("ok") || !j["ok"].is_boolean())
        return fail(ErrorCode::BadRequest, "base_confirm needs \"ok\": true (rotated) or false (failed)");
      if (j.contains("heading")) {
        const json& h = j["heading"];
        if (!h.is_number() || !std::isfinite(h.get<double>()) || h.get<double>() < -360 || h.get<double>() > 360)
          return fail(ErrorCode::BadRequest, "\"heading\" must be a number of degrees in [-360, 360]");
      }
      if (j.contains("reason") && !j["reason"].is_string())
        return fail(ErrorCode::BadRequest, "\"reason\" must be a string");
      return Ok{};
    }
    case Command::Live: {
      if (Status m = allowOnly({"rate_hz"}); !m) return m;
      if (j.contains("rate_hz")) {
        const json& r = j["rate_hz"];
        if (!r.is_number() || !std::isfinite(r.get<double>()) || r.get<double>() < 0.1 ||
            r.get<double>() > kMaxLiveRateHz)
          return fail(ErrorCode::BadRequest, "\"rate_hz\" must be a number of frames a second in [0.1, " +
                                                 std::to_string(static_cast<int>(kMaxLiveRateHz)) + "]");
      }
      return Ok{};
    }
    default:
      return allowOnly({});
  }
}

}  // namespace

std::string_view toString(Command c) {
  for (const auto& [cmd, name] : kCommands) {
    if (cmd == c) return name;
  }
  return "?";
}

std::optional<Command> commandFromString(std::string_view s) {
  for (const auto& [cmd, name] : kCommands) {
    if (name == s) return cmd;
  }
  return std::nullopt;
}

bool isMutating(Command c, const json& request) {
  switch (c) {
    case Command::Search:
    case Command::Stop:
    case Command::Pause:
    case Command::Resume:
    case Command::Snapshot:
    case Command::View:
    case Command::BaseConfirm:
    case Command::Record:
    case Command::Live:  // the cameras' images, as snapshot gives them
      return true;
    case Command::Weights:
      return request.contains("set");
    default:
      return false;
  }
}

namespace {

// Why a line that is no JSON for the parser is valid JSON after all: a number out of the range of
// a double (1e999), which the grammar allows (issue 27). "" when that is not it.
std::string outOfRange(std::string_view line) {
  try {
    const json parsed =
        json::parse(line.begin(), line.end(), [](int depth, json::parse_event_t, json&) { return depth < kMaxDepth; });
    if (!parsed.is_discarded()) return "";
  } catch (const json::out_of_range& e) {
    const std::string what = e.what();
    const auto at = what.find("] ");
    return "a number in the request is out of range: " + (at == std::string::npos ? what : what.substr(at + 2));
  } catch (const json::exception&) {
  }
  return "";
}

// The message for a "v" that is there but not the integer it must be ("v": 1.0, "v": "1").
std::string notAVersion(const json& v) {
  std::string shown = v.dump();
  if (shown.size() > 40) shown = shown.substr(0, 40) + "...";
  return "\"v\" (the protocol version) must be the integer 1, not the " + std::string(v.type_name()) + " " + shown;
}

}  // namespace

saccade::Result<Request, Error> parseRequest(std::string_view line) {
  // The parser is iterative, but copying, comparing and printing a json value recurse: nesting is
  // bounded while parsing, before any of those (70 000 levels in an id overflowed the control
  // thread's stack). Duplicate keys and NUL characters are refused, not resolved: with the last
  // key winning, {"cmd":"status","cmd":"stop"} stopped the search a reader took for a status.
  std::string problem;
  std::vector<std::set<std::string>> keys;
  const json::parser_callback_t check = [&](int depth, json::parse_event_t event, json& parsed) {
    if (!problem.empty()) return false;
    switch (event) {
      case json::parse_event_t::object_start:
      case json::parse_event_t::array_start:
        if (depth >= kMaxDepth) {
          problem = "the request is nested deeper than " + std::to_string(kMaxDepth) + " levels";
          return false;
        }
        if (event == json::parse_event_t::object_start) keys.emplace_back();
        return true;
      case json::parse_event_t::object_end:
        if (!keys.empty()) keys.pop_back();
        return true;
      case json::parse_event_t::key: {
        const auto& k = parsed.get_ref<const std::string&>();
        if (k.find('\0') != std::string::npos) {
          problem = "a key contains a NUL character";
          return false;
        }
        if (!keys.empty() && !keys.back().insert(k).second) {
          problem = "the key \"" + k + "\" appears twice in one object";
          return false;
        }
        return true;
      }
      case json::parse_event_t::value:
        if (parsed.is_string() && parsed.get_ref<const std::string&>().find('\0') != std::string::npos) {
          problem = "a string contains a NUL character";
          return false;
        }
        return true;
      default:
        return true;
    }
  };
  json j = json::parse(line.begin(), line.end(), check, /*allow_exceptions=*/false);
  if (!problem.empty()) return bad(nullptr, ErrorCode::BadRequest, problem);
  if (j.is_discarded()) {
    if (std::string range = outOfRange(line); !range.empty()) return bad(nullptr, ErrorCode::BadRequest, range);
    return bad(nullptr, ErrorCode::BadJson, "the request is not valid JSON");
  }
  if (!j.is_object()) return bad(nullptr, ErrorCode::BadRequest, "a request is a JSON object");
  json id = j.contains("id") ? j["id"] : json(nullptr);
  if (!id.is_null() && !id.is_string() && !id.is_number_integer())
    return bad(nullptr, ErrorCode::BadRequest, "\"id\" must be a string or an integer");
  if (!j.contains("v")) return bad(id, ErrorCode::BadRequest, "\"v\" (the protocol version, 1) is missing");
  if (!j["v"].is_number_integer()) return bad(id, ErrorCode::BadRequest, notAVersion(j["v"]));
  if (j["v"].get<long long>() != kVersion)
    return bad(id, ErrorCode::UnsupportedVersion,
               "protocol version " + j["v"].dump() + " is not supported; this daemon speaks 1");
  if (!j.contains("cmd") || !j["cmd"].is_string())
    return bad(id, ErrorCode::BadRequest, "\"cmd\" is missing or not a string");
  const auto cmd = commandFromString(j["cmd"].get<std::string>());
  if (!cmd) return bad(id, ErrorCode::UnknownCommand, "unknown command '" + j["cmd"].get<std::string>() + "'");
  if (Status m = checkFields(*cmd, j); !m) return bad(id, m.error().code, m.error().message);
  return Request{*cmd, std::move(id), std::move(j)};
}

std::string okReply(const json& id, const json& result) {
  json r = {{"v", kVersion}, {"ok", true}, {"result", result}};
  if (!id.is_null()) r["id"] = id;
  return r.dump(-1, ' ', false, json::error_handler_t::replace) + "\n";
}

std::string errorReply(const json& id, ErrorCode code, std::string_view message) {
  json r = {{"v", kVersion}, {"ok", false}, {"error", {{"code", toString(code)}, {"message", message}}}};
  if (!id.is_null()) r["id"] = id;
  return r.dump(-1, ' ', false, json::error_handler_t::replace) + "\n";
}

std::string errorReply(const json& id, const saccade::Error& error) {
  return errorReply(id, error.code, error.message);
}

std::string eventLine(const json& event) { return event.dump(-1, ' ', false, json::error_handler_t::replace) + "\n"; }

}  // namespace saccade::daemon::protocol
