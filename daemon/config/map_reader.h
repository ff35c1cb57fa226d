// The configuration file's YAML reading: a mapping whose every key must be read, and errors that
// say FILE:LINE:COL: KEY: why (ConfigError). Used by loadConfig() and the schema's custom readers.
// Thread-compatible; exceptions here only.
#pragma once

#include <filesystem>
#include <functional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "config/config.h"

namespace saccade::daemon {

// Carries the file name so every message can say file:line:column.
struct Ctx {
  std::string name;
  std::string base_dir;
};

[[noreturn]] void fail(const Ctx& ctx, const YAML::Mark& mark, const std::string& field, const std::string& what);

// "a mapping", "the scalar 'x'", ...: what a node is, for messages.
std::string typeName(const YAML::Node& n);

// Reads one YAML mapping: every key must be consumed by a reader call, or finish() names it.
class MapReader {
 public:
  MapReader(const Ctx& ctx, const YAML::Node& node, std::string path) : ctx_(ctx), node_(node), path_(std::move(path)) {
    if (!node_.IsMap()) fail(ctx_, node_.Mark(), path_, "expected a mapping, got " + typeName(node_));
    for (auto it = node_.begin(); it != node_.end(); ++it) {
      const std::string key = it->first.as<std::string>();
      if (!keys_.insert(key).second) fail(ctx_, it->first.Mark(), field(key), "duplicate key");
    }
  }

  std::string field(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

  // Calls fn with the node of key when present.
  void with(const std::string& key, const std::function<void(const YAML::Node&, const std::string&)>& fn) {
    for (auto it = node_.begin(); it != node_.end(); ++it) {
      if (it->first.as<std::string>() == key) {
        used_.insert(key);
        fn(it->second, field(key));
        return;
      }
    }
  }

  void boolean(const std::string& key, bool& out) {
    with(key, [&](const YAML::Node& n, const std::string& f) { out = toBool(n, f); });
  }

  void integer(const std::string& key, int& out, long lo, long hi) {
    with(key, [&](const YAML::Node& n, const std::string& f) { out = toInt(n, f, lo, hi); });
  }

  void number(const std::string& key, double& out, double lo, double hi) {
    with(key, [&](const YAML::Node& n, const std::string& f) { out = toDouble(n, f, lo, hi); });
  }

  void section(const std::string& key, const std::function<void(MapReader&)>& fn) {
    with(key, [&](const YAML::Node& n, const std::string& f) {
      MapReader sub(ctx_, n, f);
      fn(sub);
      sub.finish();
    });
  }

  void finish() const {
    for (auto it = node_.begin(); it != node_.end(); ++it) {
      const std::string key = it->first.as<std::string>();
      if (!used_.count(key)) fail(ctx_, it->first.Mark(), field(key), "unknown key");
    }
  }

  bool toBool(const YAML::Node& n, const std::string& f) const {
    bool v = false;
    if (!n.IsScalar() || !YAML::convert<bool>::decode(n, v))
      fail(ctx_, n.Mark(), f, "expected true or false, got " + typeName(n));
    return v;
  }

  std::string toText(const YAML::Node& n, const std::string& f, bool allow_empty) const {
    if (n.IsNull() && allow_empty) return "";
    if (!n.IsScalar()) fail(ctx_, n.Mark(), f, "expected a string, got " + typeName(n));
    if (n.Scalar().empty() && !allow_empty) fail(ctx_, n.Mark(), f, "must not be empty");
    return n.Scalar();
  }

  std::string toChoice(const YAML::Node& n, const std::string& f, const std::vector<std::string>& allowed) const {
    if (!n.IsScalar()) fail(ctx_, n.Mark(), f, "expected a string, got " + typeName(n));
    for (const auto& a : allowed) {
      if (n.Scalar() == a) return a;
    }
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
    fail(ctx_, n.Mark(), f, "'" + n.Scalar() + "' is not one of: " + list);
  }

  // A file path; relative paths are taken against the configuration file's folder.
  std::string toPath(const YAML::Node& n, const std::string& f, bool allow_empty) const {
    if (!n.IsScalar() || (n.Scalar().empty() && !allow_empty))
      fail(ctx_, n.Mark(), f, "expected a path, got " + typeName(n));
    // The system calls would see the path cut at the NUL (issue 27: control.socket bound a
    // truncated path).
    if (n.Scalar().find('\0') != std::string::npos) fail(ctx_, n.Mark(), f, "the path contains a NUL character");
    if (n.Scalar().empty()) return "";
    std::filesystem::path p(n.Scalar());
    return p.is_absolute() || ctx_.base_dir.empty()
               ? p.string()
               : (std::filesystem::path(ctx_.base_dir) / p).lexically_normal().string();
  }

  int toInt(const YAML::Node& n, const std::string& f, long lo, long hi) const {
    long v = 0;
    if (!n.IsScalar() || !YAML::convert<long>::decode(n, v))
      fail(ctx_, n.Mark(), f, "expected an integer, got " + typeName(n));
    if (v < lo || v > hi)
      fail(ctx_, n.Mark(), f,
           std::to_string(v) + " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return static_cast<int>(v);
  }

  double toDouble(const YAML::Node& n, const std::string& f, double lo, double hi) const {
    double v = 0;
    if (!n.IsScalar() || !YAML::convert<double>::decode(n, v) || v != v)
      fail(ctx_, n.Mark(), f, "expected a number, got " + typeName(n));
    if (v < lo || v > hi) {
      std::ostringstream os;
      os << n.Scalar() << " is outside [" << lo << ", " << hi << "]";
      fail(ctx_, n.Mark(), f, os.str());
    }
    return v;
  }

  const Ctx& ctx() const { return ctx_; }

 private:
  const Ctx& ctx_;
  YAML::Node node_;
  std::string path_;
  std::set<std::string> keys_;
  std::set<std::string> used_;
};

}  // namespace saccade::daemon
