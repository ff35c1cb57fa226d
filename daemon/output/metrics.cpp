// Prometheus text exposition of the daemon's status.
#include "output/metrics.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <utility>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace saccade::daemon::metrics {

using nlohmann::json;

namespace {

using Labels = std::vector<std::pair<std::string, std::string>>;

// Families in the order they were first seen, each with its samples: the format wants every
// family's samples together, after its HELP and TYPE.
class Exposition {
 public:
  void add(const std::string& name, const char* type, const std::string& help, const Labels& labels, double value) {
    if (!validMetricName(name)) return;
    auto it = index_.find(name);
    if (it == index_.end()) {
      it = index_.emplace(name, families_.size()).first;
      families_.push_back({name, type, help, {}});
    }
    std::string line = name;
    if (!labels.empty()) {
      line += '{';
      for (std::size_t i = 0; i < labels.size(); ++i) {
        if (!validLabelName(labels[i].first)) return;
        if (i > 0) line += ',';
        line.append(labels[i].first).append("=\"").append(escapeLabel(labels[i].second)).append("\"");
      }
      line += '}';
    }
    families_[it->second].samples.push_back(line + ' ' + number(value));
  }
  void counter(const std::string& name, const std::string& help, const json& v, const Labels& labels = {}) {
    if (v.is_number()) add(name, "counter", help, labels, v.get<double>());
  }
  void gauge(const std::string& name, const std::string& help, const json& v, const Labels& labels = {}) {
    if (v.is_number()) add(name, "gauge", help, labels, v.get<double>());
    if (v.is_boolean()) add(name, "gauge", help, labels, v.get<bool>() ? 1 : 0);
  }
  std::string text() const {
    std::string out;
    for (const auto& f : families_) {
      out += "# HELP " + f.name + " " + f.help + "\n# TYPE " + f.name + " " + f.type + "\n";
      for (const auto& s : f.samples) out += s + "\n";
    }
    return out;
  }

 private:
  static std::string number(double v) {
    if (std::isnan(v)) return "NaN";
    if (std::isinf(v)) return v > 0 ? "+Inf" : "-Inf";
    char buf[40];
    if (v == std::floor(v) && std::fabs(v) < 1e15)
      std::snprintf(buf, sizeof(buf), "%.0f", v);
    else
      std::snprintf(buf, sizeof(buf), "%.9g", v);
    return buf;
  }
  struct Family {
    std::string name, type, help;
    std::vector<std::string> samples;
  };
  std::vector<Family> families_;
  std::map<std::string, std::size_t> index_;
};

std::string sanitize(const std::string& key) {
  std::string s;
  for (char c : key) s += (std::isalnum(static_cast<unsigned char>(c)) || c == '_') ? c : '_';
  if (s.empty() || std::isdigit(static_cast<unsigned char>(s[0]))) s.insert(s.begin(), '_');
  return s;
}

// The daemon's own counters (daemon/engine/counters.h), with what each counts.
const std::map<std::string, std::string>& counterHelp() {
  static const std::map<std::string, std::string> help = {
      {"frames_grabbed", "Wide stereo pairs grabbed."},
      {"frames_dropped", "Wide pairs dropped at the grabber (no free frame or a full queue)."},
      {"maps_computed", "Saliency maps computed."},
      {"ptu_moves", "PTU moves the search sent."},
      {"verifications", "Telephoto verifications (SIFT) run."},
      {"controller_queue_full", "Requests refused because the controller's queue was full."},
      {"outbox_full", "Controller-to-server messages dropped."},
      {"clients_accepted", "Control connections accepted."},
      {"clients_rejected", "Control connections refused (control.max_clients)."},
      {"clients_dropped", "Control connections dropped (idle, oversized line, unread output)."},
      {"bad_requests", "Control requests refused as malformed."},
      {"permission_denied", "Control requests refused for lack of rights."},
      {"events_sent", "Watch events sent."},
      {"faults_injected", "Faults fired by the faults: section."},
      {"faults_reported", "Fault events reported (injected or real)."},
      {"faults_fatal", "Faults that ended a search."},
      {"live_frames_sent", "Live stream frames sent to subscribers."},
      {"live_frames_dropped", "Live stream frames not sent to a subscriber still busy with the last one."},
      {"accept_fd_exhausted", "Control connections the daemon could not accept for want of file descriptors."},
  };
  return help;
}

void cameraCounters(Exposition& x, const json& cam, const std::string& camera) {
  if (!cam.is_object()) return;
  for (auto it = cam.begin(); it != cam.end(); ++it) {
    const std::string key = sanitize(it.key());
    const json& v = it.value();
    if (v.is_object()) {
      cameraCounters(x, v, it.key());  // the stereo pair's left and right cameras
    } else if (v.is_string()) {
      // left_state, right_state, state: the camera's lifecycle state as a label.
      const std::string name = it.key() == "state" ? camera : it.key().substr(0, it.key().find("_state"));
      x.gauge("saccade_camera_state", "Camera state (1 for the current one).", 1,
              {{"camera", name}, {"state", v.get<std::string>()}});
    } else if (v.is_number()) {
      if (key.size() > 3 && key.compare(key.size() - 3, 3, "_ms") == 0)
        x.gauge("saccade_camera_" + key.substr(0, key.size() - 3) + "_seconds", "Camera " + it.key() + " (in seconds).",
                v.get<double>() / 1000.0, {{"camera", camera}});
      else
        x.counter("saccade_camera_" + key + "_total", "Camera counter " + it.key() + ".", v, {{"camera", camera}});
    }
  }
}

}  // namespace

bool validMetricName(std::string_view n) {
  if (n.empty()) return false;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const auto c = static_cast<unsigned char>(n[i]);
    const bool ok = std::isalpha(c) || c == '_' || c == ':' || (i > 0 && std::isdigit(c));
    if (!ok) return false;
  }
  return true;
}

bool validLabelName(std::string_view n) {
  if (n.empty()) return false;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const auto c = static_cast<unsigned char>(n[i]);
    const bool ok = std::isalpha(c) || c == '_' || (i > 0 && std::isdigit(c));
    if (!ok) return false;
  }
  return true;
}

std::string escapeLabel(std::string_view v) {
  std::string out;
  for (char c : v) {
    if (c == '\\')
      out += "\\\\";
    else if (c == '"')
      out += "\\\"";
    else if (c == '\n')
      out += "\\n";
    else
      out += c;
  }
  return out;
}

std::string fromStatus(const json& st) {
  Exposition x;
  if (!st.is_object()) return "";
  x.gauge("saccade_up", "1 while saccaded answers.", 1);
  x.gauge("saccade_uptime_seconds", "Seconds since saccaded started.", st.value("uptime_s", json()));
  if (st.contains("state") && st["state"].is_string())
    x.gauge("saccade_state", "The daemon's state (1 for the current one).", 1,
            {{"state", st["state"].get<std::string>()}});
  if (const auto it = st.find("counters"); it != st.end() && it->is_object()) {
    for (auto c = it->begin(); c != it->end(); ++c) {
      const auto h = counterHelp().find(c.key());
      x.counter("saccade_" + sanitize(c.key()) + "_total",
                h != counterHelp().end() ? h->second : "Daemon counter " + c.key() + ".", c.value());
    }
  }
  // status.faults: since start (search.faults has the current search's only, issue 27).
  if (const auto it = st.find("faults"); it != st.end() && it->is_object()) {
    for (const char* what : {"injected", "reported"}) {
      const json& m = it->value(what, json::object());
      if (!m.is_object()) continue;
      for (auto k = m.begin(); k != m.end(); ++k)
        x.counter(std::string("saccade_faults_") + what + "_by_kind_total",
                  std::string("Faults ") + what + " since start, by kind.", k.value(), {{"kind", k.key()}});
    }
  }
  if (const auto it = st.find("search"); it != st.end() && it->is_object()) {
    const json& s = *it;
    x.gauge("saccade_search_fixations", "Fixations of the current (or last) search.", s.value("fixations", json()));
    x.gauge("saccade_search_found", "Targets found by the current (or last) search.", s.value("found", json()));
    if (s.contains("request") && s["request"].is_object())
      x.gauge("saccade_search_count", "Targets the current (or last) search looks for.",
              s["request"].value("count", json()));
    x.gauge("saccade_search_view", "The view the search is at (from 1).", s.value("view", json()));
    x.gauge("saccade_search_views_searched", "Views the search has finished.", s.value("views_searched", json()));
    x.gauge("saccade_search_sift_runs", "SIFT verifications of the search.", s.value("sift_runs", json()));
    x.gauge("saccade_search_recombinations", "Saliency recombinations of the search.",
            s.value("recombinations", json()));
    x.gauge("saccade_search_modeled_seconds", "The search's modelled time (Tab. 2).",
            s.value("modeled_time_s", json()));
    x.gauge("saccade_search_elapsed_seconds", "Wall-clock seconds since the search started.",
            s.value("elapsed_s", json()));
    if (s.contains("machine_state") && s["machine_state"].is_string())
      x.gauge("saccade_search_machine_state", "The search machine's state (1 for the current one).", 1,
              {{"state", s["machine_state"].get<std::string>()}});
    if (s.contains("event_hop_ms") && s["event_hop_ms"].is_object()) {
      const json& h = s["event_hop_ms"];
      for (const char* q : {"p50", "p99", "max"})
        if (h.contains(q) && h[q].is_number())
          x.gauge("saccade_event_hop_seconds", "Hop of engine events to the controller over the last 1024.",
                  h[q].get<double>() / 1000.0, {{"quantile", q}});
    }
  }
  if (const auto it = st.find("devices"); it != st.end() && it->is_object()) {
    const json& d = *it;
    if (d.contains("ptu") && d["ptu"].is_object()) {
      const json& p = d["ptu"];
      const std::string driver = p.value("driver", "");
      if (p.contains("state") && p["state"].is_string())
        x.gauge("saccade_ptu_state", "PTU lifecycle state (1 for the current one).", 1,
                {{"driver", driver}, {"state", p["state"].get<std::string>()}});
      x.gauge("saccade_ptu_pan_degrees", "PTU pan, measured.", p.value("pan", json()));
      x.gauge("saccade_ptu_tilt_degrees", "PTU tilt, measured.", p.value("tilt", json()));
      if (p.contains("counters") && p["counters"].is_object())
        for (auto c = p["counters"].begin(); c != p["counters"].end(); ++c)
          x.counter("saccade_ptu_driver_" + sanitize(c.key()) + "_total", "PTU driver counter " + c.key() + ".",
                    c.value(), {{"driver", driver}});
    }
    if (d.contains("cameras") && d["cameras"].is_object()) {
      const json& c = d["cameras"];
      for (const char* cam : {"wide", "tele"})
        if (c.contains(cam)) cameraCounters(x, c[cam], cam);
    }
    if (d.contains("base") && d["base"].is_object())
      x.gauge("saccade_base_heading_degrees", "Robot base heading.", d["base"].value("heading", json()));
  }
  if (const auto it = st.find("record"); it != st.end() && it->is_object()) {
    const json& r = *it;
    x.gauge("saccade_record_active", "1 while a recording is being written.", r.value("active", false) ? 1 : 0);
    x.gauge("saccade_record_messages", "Messages in the current (or last) recording.", r.value("messages", json()));
    x.gauge("saccade_record_bytes", "Bytes of the current (or last) recording.", r.value("bytes", json()));
    x.counter("saccade_record_dropped_total", "Recorder messages dropped since start (no free slot, a full queue).",
              r.value("dropped_total", json()));
  }
  if (const auto it = st.find("threads"); it != st.end() && it->is_object()) {
    for (auto t = it->begin(); t != it->end(); ++t)
      if (t.value().is_object() && t.value().contains("heartbeat_age_ms") && t.value()["heartbeat_age_ms"].is_number())
        x.gauge("saccade_thread_heartbeat_age_seconds", "Age of each thread's last heartbeat.",
                t.value()["heartbeat_age_ms"].get<double>() / 1000.0, {{"thread", t.key()}});
  }
  return x.text();
}

std::string writeTextfile(const std::string& path, const std::string& text) {
  const std::filesystem::path p(path);
  std::string name(1, '.');
  name.append(p.filename().string()).append(".").append(std::to_string(::getpid())).append(".tmp");
  const std::string tmp = (p.parent_path() / name).string();
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (fd < 0) return "cannot create " + tmp + ": " + std::strerror(errno);
  std::size_t done = 0;
  int err = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      err = errno;
      break;
    }
    done += static_cast<std::size_t>(n);
  }
  if (err == 0 && ::fchmod(fd, 0644) != 0) err = errno;
  if (::close(fd) != 0 && err == 0) err = errno;
  if (err == 0 && ::rename(tmp.c_str(), path.c_str()) != 0) err = errno;
  if (err != 0) {
    ::unlink(tmp.c_str());
    return "cannot write " + path + ": " + std::strerror(err);
  }
  return "";
}

}  // namespace saccade::daemon::metrics
