// saccadectl: sends one command to saccaded over its UNIX socket and prints the reply, readable by
// default or as JSON (--json); `watch` prints one line per event. Exit codes follow sysexits.h.
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/time.h>
#include <sys/un.h>
#include <sysexits.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "attention/strategy.h"
#include "common/printable.h"
#include "control/fd_passing.h"

#ifndef SACCADE_VERSION
#define SACCADE_VERSION "0"
#endif

namespace {

using nlohmann::json;

struct Options {
  std::string socket = "/run/saccade/control.sock";
  bool json_out = false;
  double timeout_s = 10;
};

std::string fmtSeconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g", s);
  return buf;
}

class Connection {
 public:
  ~Connection() {
    if (fd_ >= 0) ::close(fd_);
  }
  // "" or what went wrong; waits at most timeout_s for the daemon to take the connection.
  std::string open(const std::string& path, double timeout_s) {
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    if (path.size() >= sizeof(addr.sun_path)) return "socket path too long: " + path;
    std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
    fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd_ < 0) return std::string("socket: ") + std::strerror(errno);
    // A full backlog blocks connect(); on a UNIX socket it waits SO_SNDTIMEO at most, then fails
    // with EAGAIN (issue 27: --timeout did not cover it, and saccadectl hung).
    const auto usec = static_cast<long long>(std::max(0.001, timeout_s) * 1e6);
    timeval tv{static_cast<time_t>(usec / 1000000), static_cast<suseconds_t>(usec % 1000000)};
    ::setsockopt(fd_, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof(tv));
    const int rc = ::connect(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr));
    const int err = errno;
    timeval none{};
    ::setsockopt(fd_, SOL_SOCKET, SO_SNDTIMEO, &none, sizeof(none));
    errno = err;
    if (rc < 0 && (errno == EAGAIN || errno == EWOULDBLOCK))
      return "cannot connect to " + path + ": the daemon did not take the connection within " + fmtSeconds(timeout_s) +
             " s (its queue of new connections is full; --timeout)";
    if (rc < 0) {
      // Say what the errno means for the user: a permission problem is not a daemon that is down.
      if (errno == EACCES || errno == EPERM)
        return "permission denied on " + path +
               ": only root and members of the control group (control.group, usually saccade) may connect";
      return "cannot connect to " + path + ": " + std::strerror(errno) +
             " (is saccaded running? --socket or SACCADE_SOCKET)";
    }
    return "";
  }
  // Sends one line, with fd beside it (SCM_RIGHTS) when fd >= 0.
  bool sendLine(const std::string& line, int fd = -1) {
    const std::string s = line + "\n";
    return saccade::daemon::sendWithFd(fd_, s.data(), s.size(), fd);
  }
  // Reads one line; timeout_ms < 0 waits forever. Returns false on EOF, error or timeout.
  bool readLine(std::string& out, int timeout_ms) {
    for (;;) {
      const auto nl = buf_.find('\n');
      if (nl != std::string::npos) {
        out = buf_.substr(0, nl);
        buf_.erase(0, nl + 1);
        return true;
      }
      pollfd p{fd_, POLLIN, 0};
      const int r = ::poll(&p, 1, timeout_ms);
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0) {
        timed_out_ = r == 0;
        return false;
      }
      char tmp[8192];
      const ssize_t n = ::recv(fd_, tmp, sizeof(tmp), 0);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) return false;
      buf_.append(tmp, static_cast<std::size_t>(n));
    }
  }
  bool timedOut() const { return timed_out_; }

 private:
  int fd_ = -1;
  std::string buf_;
  bool timed_out_ = false;
};

int exitCodeFor(const std::string& code) {
  if (code == "permission_denied") return EX_NOPERM;
  if (code == "bad_json" || code == "bad_request" || code == "unknown_command" || code == "line_too_long")
    return EX_DATAERR;
  if (code == "unsupported_version") return EX_PROTOCOL;
  if (code == "busy" || code == "timeout" || code == "too_many_clients" || code == "slow_reader") return EX_TEMPFAIL;
  if (code == "no_engine") return EX_UNAVAILABLE;
  if (code == "not_found") return EX_NOINPUT;
  if (code == "io_error") return EX_IOERR;
  if (code == "invalid_state") return 1;
  return EX_SOFTWARE;
}

// Everything shown comes from the daemon, and names of files from anyone: control characters and
// escape sequences are shown as escapes, never sent to the terminal (issue 18).
using saccade::printable;

std::string scalar(const json& v) {
  if (v.is_string()) return printable(v.get<std::string>());
  if (v.is_number_float()) {
    std::ostringstream os;
    os.precision(4);
    os << v.get<double>();
    return os.str();
  }
  return v.dump();
}

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.4f", v);
  return buf;
}

// Readable form of a result: nested objects indented, arrays of scalars on one line.
void printHuman(const json& j, int indent = 0) {
  const std::string pad(static_cast<std::size_t>(indent), ' ');
  if (!j.is_object()) {
    std::cout << pad << scalar(j) << "\n";
    return;
  }
  for (auto it = j.begin(); it != j.end(); ++it) {
    const json& v = it.value();
    if (v.is_object() && !v.empty()) {
      std::cout << pad << printable(it.key()) << ":\n";
      printHuman(v, indent + 2);
    } else if (v.is_array()) {
      std::string line;
      for (const auto& e : v) line += (line.empty() ? "" : " ") + (e.is_array() ? e.dump() : scalar(e));
      std::cout << pad << printable(it.key()) << ": " << line << "\n";
    } else {
      std::cout << pad << printable(it.key()) << ": " << scalar(v) << "\n";
    }
  }
}

void printStatus(const json& r) {
  std::cout << "state:   " << printable(r.value("state", "?"));
  if (!r.value("detail", std::string()).empty()) std::cout << " (" << printable(r["detail"].get<std::string>()) << ")";
  std::cout << "\nengine:  " << (r.value("engine", false) ? "yes" : "none built in") << "\n";
  if (r.contains("uptime_s")) std::cout << "uptime:  " << scalar(r["uptime_s"]) << " s\n";
  if (r.contains("search") && !r["search"].is_null()) {
    std::cout << "search:\n";
    printHuman(r["search"], 2);
  }
  if (r.contains("devices") && r["devices"].is_object()) {
    // The hardware engine's devices: PTU state, counters and last fault; base; camera counters.
    const json& d = r["devices"];
    if (d.contains("ptu")) {
      const json& p = d["ptu"];
      std::cout << "ptu:     " << p.value("driver", "?") << " " << p.value("state", "?") << ", pan "
                << scalar(p.value("pan", json(0.0))) << " tilt " << scalar(p.value("tilt", json(0.0)))
                << "\n  counters:";
      if (p.contains("counters"))
        for (auto it = p["counters"].begin(); it != p["counters"].end(); ++it)
          std::cout << " " << it.key() << "=" << scalar(it.value());
      std::cout << "\n  last fault: "
                << (p.contains("last_fault") && p["last_fault"].is_string()
                        ? printable(p["last_fault"].get<std::string>())
                        : "none")
                << "\n";
    }
    if (d.contains("base")) {
      const json& b = d["base"];
      std::cout << "base:    " << b.value("driver", "?") << ", heading " << scalar(b.value("heading", json(0.0)));
      if (b.contains("pending") && b["pending"].is_object())
        std::cout << " (waiting for base_confirm of request " << scalar(b["pending"]["request"]) << ": heading "
                  << scalar(b["pending"]["heading"]) << ")";
      std::cout << "\n";
    }
    if (d.contains("cameras")) {
      std::cout << "cameras:\n";
      printHuman(d["cameras"], 2);
    }
  }
  if (r.contains("record") && r["record"].is_object()) {
    const json& rec = r["record"];
    std::cout << "record:  "
              << (rec.value("active", false)
                      ? printable(rec.value("file", std::string())) + (rec.value("auto", false) ? " (record.dir)" : "")
                      : std::string("off"))
              << ", " << scalar(rec.value("messages", json(0))) << " messages, "
              << scalar(rec.value("dropped", json(0))) << " dropped (" << scalar(rec.value("dropped_total", json(0)))
              << " in all)";
    if (rec.contains("error") && rec["error"].is_string())
      std::cout << ", " << printable(rec["error"].get<std::string>());
    std::cout << "\n";
  }
  if (r.contains("threads")) {
    std::cout << "threads:";
    for (auto it = r["threads"].begin(); it != r["threads"].end(); ++it)
      std::cout << " " << it.key() << " (" << scalar(it.value().value("heartbeat_age_ms", 0.0)) << " ms)";
    std::cout << "\n";
  }
  if (r.contains("counters")) {
    std::cout << "counters:";
    for (auto it = r["counters"].begin(); it != r["counters"].end(); ++it)
      std::cout << " " << it.key() << "=" << scalar(it.value());
    std::cout << "\n";
  }
}

void printWeights(const json& r) {
  const auto& names = r["names"];
  const auto& values = r["values"];
  if (!names.is_array() || !values.is_array()) {
    std::fprintf(stderr, "saccadectl: malformed weights reply\n");
    return;
  }
  for (std::size_t i = 0; i < names.size() && i < values.size(); ++i) {
    const std::string name = names[i].is_string() ? printable(names[i].get<std::string>()) : "?";
    // A value that is not a number (null from an older daemon) is shown, not fatal.
    const std::string value = values[i].is_number() ? fmt(values[i].get<double>()) : scalar(values[i]);
    std::printf("%-14s %7s%s", name.c_str(), value.c_str(), (i % 3 == 2 || i + 1 == names.size()) ? "\n" : "   ");
  }
}

// A search's result (status.search; state: the daemon's state) for people, and the exit code of
// `results` and `search --wait`: 0 every object found, 1 objects left (or no search yet), 70 the
// search failed, 75 it was stopped.
int printResult(const Options& o, const json& s, const std::string& state) {
  if (!s.is_object()) {
    if (!o.json_out) std::printf("no search yet\n");
    return 1;
  }
  const int found = s.value("found", 0), count = s.contains("request") ? s["request"].value("count", 0) : 0;
  if (o.json_out) {
    std::cout << s.dump(-1, ' ', true, json::error_handler_t::replace) << std::endl;
  } else {
    std::printf("search %s (%s): found %d of %d in %d fixations, %d views, modelled %.1f s, %.1f s\n",
                printable(state).c_str(), scalar(s.value("end_reason", json("?"))).c_str(), found, count,
                s.value("fixations", 0), s.value("views_searched", 0), s.value("modeled_time_s", 0.0),
                s.value("elapsed_s", 0.0));
    const json t = s.value("time_s", json()), c = s.value("coverage", json());
    if (t.is_object())
      std::printf("  robot time %.1f s: turn %.1f, saccade %.1f, stabilise %.1f, compute %.1f\n", t.value("total", 0.0),
                  t.value("turn", 0.0), t.value("saccade", 0.0), t.value("stabilise", 0.0), t.value("compute", 0.0));
    if (c.is_object() && c.contains("covered") && c["covered"].is_array()) {
      std::string views;
      for (const auto& v : c["covered"])
        views += v.is_number() ? " " + std::to_string(std::lround(v.get<double>() * 100)) + "%" : "";
      std::printf("  covered by the telephoto, per view:%s; tiles %d fixated of %d planned, %d left\n", views.c_str(),
                  c.value("tiles_fixated", 0), c.value("tiles_planned", 0), c.value("tiles_left", 0));
    }
    if (s.contains("detections") && s["detections"].is_array())
      for (const auto& d : s["detections"])
        std::printf("  at azimuth %.1f elevation %.1f (fixation %s, %s inliers)\n", d.value("azimuth", 0.0),
                    d.value("elevation", 0.0), scalar(d.value("fixation", json(0))).c_str(),
                    scalar(d.value("inliers", json(0))).c_str());
  }
  if (state == "failed") return EX_SOFTWARE;
  if (state == "stopped") return EX_TEMPFAIL;
  if (state == "done") return found >= count ? EX_OK : 1;
  return 1;  // still running or idle: no result yet
}

int request(const Options& o, json req, const std::string& cmd, int fd) {
  Connection c;
  if (auto err = c.open(o.socket, o.timeout_s); !err.empty()) {
    std::fprintf(stderr, "saccadectl: %s\n", err.c_str());
    return EX_UNAVAILABLE;
  }
  req["v"] = 1;
  req["cmd"] = cmd == "results" ? "status" : cmd;  // results: the last search's, from status
  req["id"] = 1;
  if (fd >= 0) req["fd"] = true;
  // A daemon that refuses the connection (too_many_clients) says why before it closes: the
  // reason is read even when the send fails.
  const bool sent = c.sendLine(req.dump(), fd);
  std::string line;
  if (!c.readLine(line, sent ? static_cast<int>(o.timeout_s * 1000) : 1000)) {
    if (!sent) {
      std::fprintf(stderr, "saccadectl: the daemon closed the connection\n");
      return EX_UNAVAILABLE;
    }
    std::fprintf(stderr, "saccadectl: %s\n",
                 c.timedOut() ? "no reply in time" : "the daemon closed the connection without a reply");
    return c.timedOut() ? EX_TEMPFAIL : EX_UNAVAILABLE;
  }
  json reply = json::parse(line, nullptr, false);
  if (reply.is_discarded() || !reply.is_object() || !reply.contains("ok")) {
    std::fprintf(stderr, "saccadectl: malformed reply: %s\n", printable(line).c_str());
    return EX_PROTOCOL;
  }
  if (cmd == "results" && reply.value("ok", false) && reply.contains("result") && reply["result"].is_object())
    return printResult(o, reply["result"].value("search", json()), reply["result"].value("state", ""));
  // ensure_ascii: no byte of a file name reaches the terminal unescaped.
  if (o.json_out) std::cout << reply.dump(-1, ' ', true, json::error_handler_t::replace) << "\n";
  if (!reply["ok"].is_boolean() || !reply["ok"].get<bool>()) {
    const json err = reply.contains("error") && reply["error"].is_object() ? reply["error"] : json::object();
    const std::string code = err.value("code", "internal");
    if (!o.json_out)
      std::fprintf(stderr, "saccadectl: %s: %s\n", printable(code).c_str(),
                   printable(err.value("message", "")).c_str());
    return exitCodeFor(code);
  }
  if (!o.json_out) {
    const json& r = reply["result"];
    if (cmd == "status")
      printStatus(r);
    else if (cmd == "weights")
      printWeights(r);
    else if (cmd == "metrics" && r.contains("text") && r["text"].is_string())
      std::cout << r["text"].get<std::string>();  // the exposition format (daemon/output/metrics.h), as is
    else if (cmd == "version")
      std::cout << scalar(r.value("daemon", json("saccaded"))) << " " << scalar(r.value("version", json("?")))
                << " (protocol " << scalar(r["protocol"]) << ")\n";
    else
      printHuman(r);
  }
  return EX_OK;
}

// A search's progress as the watch stream tells it: found k of M, fixations, view v of V, time.
struct Progress {
  int count = 0, views = 0, found = 0, fixations = 0, view = 0;
  double started = -1, t = 0;
  bool take(const json& e) {  // true when the event moved the search on
    const std::string kind = e.value("event", "");
    auto num = [&](const char* k) { return e.contains(k) && e[k].is_number_integer() ? e[k].get<int>() : 0; };
    if (e.contains("t") && e["t"].is_number()) t = e["t"].get<double>();
    if (kind == "search") {
      *this = Progress{};
      count = num("count");
      views = num("views");
      started = e.contains("t") && e["t"].is_number() ? e["t"].get<double>() : 0;
      return false;
    }
    if (kind == "fixation")
      fixations = std::max(fixations, num("fixation"));
    else if (kind == "detection")
      found = std::max(found, num("target"));
    else if (kind == "view")
      view = num("view");
    else
      return false;
    return count > 0;
  }
  std::string line() const {
    char buf[160];
    std::snprintf(buf, sizeof(buf), "[found %d/%d, %d fixation%s, view %d/%d, %.1f s]", found, count, fixations,
                  fixations == 1 ? "" : "s", std::max(view, 1), views, started >= 0 ? t - started : 0.0);
    return buf;
  }
};

// A watch connection, acknowledged; "" or why not (and the exit code in code).
std::string openWatch(const Options& o, Connection& c, int& code) {
  code = EX_UNAVAILABLE;
  if (auto err = c.open(o.socket, o.timeout_s); !err.empty()) return err;
  if (!c.sendLine(R"({"v":1,"cmd":"watch","id":1})")) return "the daemon closed the connection";
  std::string line;
  if (!c.readLine(line, static_cast<int>(o.timeout_s * 1000))) return "no answer to watch";
  json ack = json::parse(line, nullptr, false);
  if (ack.is_discarded() || !ack.value("ok", false)) {
    code = EX_PROTOCOL;
    return "watch refused: " + printable(line);
  }
  return "";
}

void printEvent(const Options& o, const json& e, Progress& p) {
  const bool moved = p.take(e);
  if (o.json_out) {
    std::cout << e.dump(-1, ' ', true, json::error_handler_t::replace) << std::endl;
    return;
  }
  const double t = e.contains("t") && e["t"].is_number() ? e["t"].get<double>() : 0.0;
  std::printf("%9.3f  %-10s %s%s%s\n", t, scalar(e.value("event", json("?"))).c_str(),
              scalar(e.value("message", json(""))).c_str(), moved ? "  " : "", moved ? p.line().c_str() : "");
  std::fflush(stdout);
}

int watch(const Options& o, int max_events) {
  Connection c;
  int code = EX_OK;
  if (auto err = openWatch(o, c, code); !err.empty()) {
    std::fprintf(stderr, "saccadectl: %s\n", err.c_str());
    return code;
  }
  std::string line;
  Progress p;
  int seen = 0;
  while (max_events <= 0 || seen < max_events) {
    if (!c.readLine(line, -1)) return EX_OK;  // the daemon went away: the stream ends
    ++seen;
    json e = json::parse(line, nullptr, false);
    if (e.is_discarded() || !e.is_object()) continue;
    printEvent(o, e, p);
  }
  return EX_OK;
}

// search --wait: watch first (no event is missed), start the search, follow it to its end, then
// print the result. Exit 0: every object found; 1: the search ended with objects left; 70
// (EX_SOFTWARE): it failed; 75 (EX_TEMPFAIL): someone stopped it; 69: the daemon went away.
int searchAndWait(const Options& o, const json& req, int fd) {
  Connection w;
  int code = EX_OK;
  if (auto err = openWatch(o, w, code); !err.empty()) {
    std::fprintf(stderr, "saccadectl: %s\n", err.c_str());
    return code;
  }
  if (int rc = request(o, req, "search", fd); rc != EX_OK) return rc;
  std::string line, end;
  Progress p;
  while (end.empty()) {
    if (!w.readLine(line, -1)) {
      std::fprintf(stderr, "saccadectl: the daemon went away during the search\n");
      return EX_UNAVAILABLE;
    }
    json e = json::parse(line, nullptr, false);
    if (e.is_discarded() || !e.is_object()) continue;
    printEvent(o, e, p);
    const std::string state = e.value("event", "") == "state" ? e.value("state", "") : "";
    if (state == "done" || state == "failed" || state == "stopped") end = state;
  }
  // The search's result, from status.
  Connection c;
  if (c.open(o.socket, o.timeout_s).empty() && c.sendLine(R"({"v":1,"cmd":"status","id":1})") &&
      c.readLine(line, static_cast<int>(o.timeout_s * 1000))) {
    const json st = json::parse(line, nullptr, false);
    if (st.is_object() && st.contains("result") && st["result"].is_object())
      return printResult(o, st["result"].value("search", json()), end);
  }
  return end == "failed" ? EX_SOFTWARE : end == "stopped" ? EX_TEMPFAIL : EX_OK;
}

// Levenshtein distance, for suggesting a command.
// saccadectl view --watch: the view request every `every_s` seconds on one connection, the
// folder's descriptor passed with each (the daemon uses one per request). Before the first maps
// the daemon has nothing to show (invalid_state): that is waited out, not an error. Ends after
// `count` refreshes (0: never) or at the first other error, with its exit code.
int viewLoop(const Options& o, json req, int fd, double every_s, int count) {
  Connection c;
  if (auto err = c.open(o.socket, o.timeout_s); !err.empty()) {
    std::fprintf(stderr, "saccadectl: %s\n", err.c_str());
    return EX_UNAVAILABLE;
  }
  req["v"] = 1;
  req["cmd"] = "view";
  req["fd"] = true;
  for (int n = 1;; ++n) {
    req["id"] = n;
    std::string line;
    if (!c.sendLine(req.dump(), fd) || !c.readLine(line, static_cast<int>(o.timeout_s * 1000))) {
      std::fprintf(stderr, "saccadectl: %s\n", c.timedOut() ? "no reply in time" : "the daemon closed the connection");
      return c.timedOut() ? EX_TEMPFAIL : EX_UNAVAILABLE;
    }
    const json reply = json::parse(line, nullptr, false);
    if (reply.is_discarded() || !reply.is_object() || !reply.contains("ok")) {
      std::fprintf(stderr, "saccadectl: malformed reply: %s\n", printable(line).c_str());
      return EX_PROTOCOL;
    }
    if (o.json_out) std::cout << reply.dump(-1, ' ', true, json::error_handler_t::replace) << std::endl;
    if (!reply.value("ok", false)) {
      const json err = reply.contains("error") && reply["error"].is_object() ? reply["error"] : json::object();
      const std::string code = err.value("code", "internal");
      if (code != "invalid_state") {
        if (!o.json_out)
          std::fprintf(stderr, "saccadectl: %s: %s\n", printable(code).c_str(),
                       printable(err.value("message", "")).c_str());
        return exitCodeFor(code);
      }
      if (!o.json_out) std::printf("view %d: nothing to show yet\n", n);
    } else if (!o.json_out) {
      std::string names;
      const json& files = reply["result"].value("files", json::object());
      for (auto it = files.begin(); it != files.end(); ++it) names += (names.empty() ? "" : ", ") + it.key();
      std::printf("view %d: %s\n", n, printable(names).c_str());
    }
    std::fflush(stdout);
    if (count > 0 && n >= count) return EX_OK;
    ::usleep(static_cast<useconds_t>(every_s * 1e6));
  }
}

std::size_t editDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

}  // namespace

// What the subcommands parsed (filled by CLI11's callbacks).
struct Args {
  json req = json::object();
  std::string cmd;
  std::string sample, strategy, dir, confirm_reason, record_file;
  int count = 1, views = 0, view_count = 0, max_events = 0;
  bool wait = false, view_watch = false, confirm_failed = false;
  double every_s = 2, confirm_heading = 0;
  std::uint64_t confirm_request = 0;
  std::vector<double> set;
};

// status, stop, ..., weights, base-confirm, watch.
void addControlCommands(CLI::App& app, Args& a) {
  auto simple = [&](const char* name, const char* help) {
    app.add_subcommand(name, help)->callback([&a, name] { a.cmd = name; });
  };
  simple("status", "state, search progress, thread heartbeats and counters");
  simple("stop", "stop the search (and the PTU)");
  simple("pause", "pause the search");
  simple("resume", "resume a paused search");
  simple("config", "the daemon's effective configuration");
  simple("version", "daemon and protocol version");
  simple("metrics", "the daemon's counters in the Prometheus text format");
  simple("results", "the last search's result: found k of M, why it ended, each detection (exit as search --wait)");

  auto* weights = app.add_subcommand("weights", "show (or --set) the 45 saliency weights of eq. (1)");
  weights->add_option("--set", a.set, "45 weights, comma separated")->delimiter(',')->expected(45);
  weights->callback([&a] {
    a.cmd = "weights";
    if (!a.set.empty()) a.req["set"] = a.set;
  });

  auto* confirm = app.add_subcommand("base-confirm", "answer a rotate_request of the external robot base");
  confirm->add_option("request", a.confirm_request, "the request number of the rotate_request event")
      ->required()
      ->check(CLI::PositiveNumber);
  auto* heading_opt = confirm->add_option("--heading", a.confirm_heading, "where the base really is now, degrees")
                          ->check(CLI::Range(-360.0, 360.0));
  confirm->add_flag("--failed", a.confirm_failed, "the base could not turn (fails the search)");
  confirm->add_option("--reason", a.confirm_reason, "why, with --failed");
  confirm->callback([&a, heading_opt] {
    a.cmd = "base_confirm";
    a.req["request"] = a.confirm_request;
    a.req["ok"] = !a.confirm_failed;
    if (heading_opt->count() > 0) a.req["heading"] = a.confirm_heading;
    if (!a.confirm_reason.empty()) a.req["reason"] = a.confirm_reason;
  });

  auto* w = app.add_subcommand("watch", "print one line per event until interrupted");
  w->add_option("--count", a.max_events, "exit after this many events");
  w->callback([&a] { a.cmd = "watch"; });
}

// search: timeout is --timeout, whose default a search changes (it waits for the sample's SIFT).
void addSearchCommand(CLI::App& app, Options& o, CLI::Option* timeout, Args& a) {
  auto* search = app.add_subcommand("search", "search for COUNT objects like the SAMPLE image");
  search->add_option("sample", a.sample, "sample image (saccadectl opens it and passes it to the daemon)")->required();
  auto* count_opt =
      search->add_option("-n,--count", a.count, "number of objects to find (default 1)")->check(CLI::Range(1, 1000));
  search->add_option("--strategy", a.strategy, saccade::attention::strategyList(" | "))
      ->check(CLI::IsMember(saccade::attention::strategyNames()));
  search->add_option("--views", a.views, "robot base views to search")->check(CLI::Range(1, 64));
  search->add_flag("--wait", a.wait,
                   "follow the search to its end and print its result (exit 0: all found, 1: objects left, "
                   "70: failed, 75: stopped)");
  search->callback([&a, &o, timeout, count_opt] {
    a.cmd = "search";
    // Answered once the daemon has the sample's SIFT features (control.search_reply_timeout_s).
    if (timeout->count() == 0) o.timeout_s = 35;
    if (count_opt->count() == 0) std::fprintf(stderr, "saccadectl: no --count given: searching for 1 object\n");
    std::error_code ec;
    auto abs = std::filesystem::absolute(a.sample, ec);
    a.req["sample"] = ec ? a.sample : abs.string();
    a.req["count"] = a.count;
    if (!a.strategy.empty()) a.req["strategy"] = a.strategy;
    if (a.views > 0) a.req["views"] = a.views;
  });
}

void addPictureCommands(CLI::App& app, Args& a) {
  auto* snapshot = app.add_subcommand("snapshot", "write saliency map, object map and telephoto frame as PNGs");
  snapshot
      ->add_option("dir", a.dir,
                   "output folder (created where missing; saccadectl opens it and passes it to the daemon)")
      ->required();
  snapshot->callback([&a] {
    a.cmd = "snapshot";
    std::error_code ec;
    auto abs = std::filesystem::absolute(a.dir, ec);
    a.req["dir"] = ec ? a.dir : abs.string();
  });

  auto* view = app.add_subcommand(
      "view", "write the live pictures (wide_overlay.png, telephoto_outline.png) into DIR; --watch refreshes them");
  view->add_option("dir", a.dir, "output folder (created where missing; passed to the daemon as a descriptor)")
      ->required();
  view->add_flag("--watch", a.view_watch, "refresh the pictures until interrupted (or --count times)");
  auto* every_opt = view->add_option("--every", a.every_s, "seconds between refreshes (implies --watch; default 2)")
                        ->check(CLI::Range(0.1, 3600.0));
  view->add_option("--count", a.view_count, "stop after this many refreshes")->check(CLI::PositiveNumber);
  view->callback([&a, every_opt] {
    a.cmd = "view";
    if (every_opt->count() > 0 || a.view_count > 0) a.view_watch = true;
    std::error_code ec;
    auto abs = std::filesystem::absolute(a.dir, ec);
    a.req["dir"] = ec ? a.dir : abs.string();
  });
}

// record start FILE | record stop (docs/recording.md).
void addRecordCommand(CLI::App& app, Args& a) {
  auto* rec = app.add_subcommand("record", "record what the search uses into a ROS bag (start FILE | stop)");
  rec->require_subcommand(1);
  auto* start = rec->add_subcommand("start", "start recording into FILE (saccadectl opens it and passes it)");
  start->add_option("file", a.record_file, "the bag to write (created, or overwritten when the recording stops)")
      ->required();
  start->callback([&a] {
    a.cmd = "record";
    a.req["action"] = "start";
    std::error_code ec;
    auto abs = std::filesystem::absolute(a.record_file, ec);
    a.req["file"] = ec ? a.record_file : abs.string();
  });
  rec->add_subcommand("stop", "stop recording; the bag is complete when this returns")->callback([&a] {
    a.cmd = "record";
    a.req["action"] = "stop";
  });
}

// record start: FILE opened (created) with the user's own rights, never truncated here: the daemon
// writes the whole bag into it when the recording stops. created: it did not exist before. -1, or
// the exit code.
int openRecordFile(const std::string& file, int& fd, bool& created) {
  struct stat st {};
  created = ::stat(file.c_str(), &st) != 0 && errno == ENOENT;
  fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_NOCTTY | O_NONBLOCK | O_CLOEXEC, 0644);
  if (fd < 0) {
    std::fprintf(stderr, "saccadectl: record %s: %s\n", printable(file).c_str(), std::strerror(errno));
    return EX_CANTCREAT;
  }
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    std::fprintf(stderr, "saccadectl: record %s: not a regular file\n", printable(file).c_str());
    ::close(fd);
    return EX_CANTCREAT;
  }
  return -1;
}

// A misspelt command: names the closest one (as git and systemctl do) and returns EX_USAGE; -1
// where there is none to suggest.
int suggestCommand(CLI::App& app, int argc, char** argv) {
  // A misspelt command: name the closest one (as git and systemctl do).
  std::string typed;  // the first word that is neither an option nor an option's value
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "-s" || a == "--socket" || a == "--timeout") {
      ++i;
      continue;
    }
    if (!a.empty() && a[0] != '-') {
      typed = a;
      break;
    }
  }
  if (!typed.empty()) {
    std::string best;
    std::size_t best_d = 3;  // suggest within two edits
    for (const auto* sc : app.get_subcommands([](const CLI::App*) { return true; })) {
      const std::string& n = sc->get_name();
      if (n == typed) {
        best.clear();
        break;
      }
      const std::size_t d = editDistance(typed, n);
      if (d < best_d) best_d = d, best = n;
    }
    if (!best.empty()) {
      std::fprintf(stderr, "saccadectl: unknown command '%s'; did you mean '%s'?\n", printable(typed).c_str(),
                   best.c_str());
      return EX_USAGE;
    }
  }
  return -1;
}

// Files are opened here, with the user's own rights, and passed to the daemon (SCM_RIGHTS): the
// daemon reads and writes only through them (docs/protocol.md, "Descriptors"). -1, or the exit
// code.
int openForRequest(const Args& a, int& fd) {
  if (a.cmd == "search") {
    fd = ::open(a.sample.c_str(), O_RDONLY | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    struct stat st {};
    if (fd < 0) {
      std::fprintf(stderr, "saccadectl: sample %s: %s\n", printable(a.sample).c_str(), std::strerror(errno));
      return EX_NOINPUT;
    }
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
      std::fprintf(stderr, "saccadectl: sample %s: not a regular file\n", printable(a.sample).c_str());
      return EX_NOINPUT;
    }
  } else if (a.cmd == "snapshot" || a.cmd == "view") {
    std::error_code ec;
    std::filesystem::create_directories(a.dir, ec);
    if (ec) {
      std::fprintf(stderr, "saccadectl: cannot create %s: %s\n", printable(a.dir).c_str(), ec.message().c_str());
      return EX_CANTCREAT;
    }
    fd = ::open(a.dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0) {
      std::fprintf(stderr, "saccadectl: cannot open %s: %s\n", printable(a.dir).c_str(), std::strerror(errno));
      return EX_CANTCREAT;
    }
  }
  return -1;
}

int main(int argc, char** argv) {
  CLI::App app{"saccadectl: control saccaded (the active vision search daemon)"};
  Options o;
  if (const char* env = std::getenv("SACCADE_SOCKET")) o.socket = env;
  app.add_option("-s,--socket", o.socket, "control socket (env SACCADE_SOCKET)");
  app.add_flag("--json", o.json_out, "print the daemon's JSON reply");
  auto* timeout = app.add_option("--timeout", o.timeout_s, "seconds to wait for a reply (search: 35, others: 10)")
                      ->check(CLI::PositiveNumber);
  app.require_subcommand(1);
  // The global options may also come after the subcommand: `saccadectl status --json`.
  app.fallthrough();
  bool print_version = false;
  app.add_flag("--version", print_version, "print saccadectl's version and exit");

  Args a;
  addControlCommands(app, a);
  addSearchCommand(app, o, timeout, a);
  addPictureCommands(app, a);
  addRecordCommand(app, a);

  try {
    if (argc == 2 && std::string(argv[1]) == "--version") {
      std::printf("saccadectl %s (protocol 1)\n", SACCADE_VERSION);
      return EX_OK;
    }
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (int rc = suggestCommand(app, argc, argv); rc >= 0) return rc;
    return app.exit(e) == 0 ? EX_OK : EX_USAGE;
  }
  if (a.cmd == "watch") return watch(o, a.max_events);
  if (a.cmd == "record" && a.req.value("action", "") == "start") {
    int fd = -1;
    bool created = false;
    if (int rc = openRecordFile(a.record_file, fd, created); rc >= 0) return rc;
    const int rc = request(o, a.req, a.cmd, fd);
    // Refused: a file made for nothing is not left behind.
    if (rc != EX_OK && created) ::unlink(a.record_file.c_str());
    return rc;
  }
  int fd = -1;
  if (int rc = openForRequest(a, fd); rc >= 0) return rc;
  if (a.cmd == "search" && a.wait) return searchAndWait(o, a.req, fd);
  if (a.cmd == "view" && a.view_watch) return viewLoop(o, a.req, fd, a.every_s, a.view_count);
  return request(o, a.req, a.cmd, fd);
}
