// saccaded's configuration schema: every key of the sections the daemon reads itself, declared once
// with its type, range, whether a SIGHUP applies it and its documentation line. The default is the
// one Config{} holds (its struct, or the core's parameter struct). The reader (config.cpp), the
// dump (config_json.cpp), the reload differences, docs/config.md's tables and the fuzz dictionary
// come from it (tests/unit/daemon/test_config_schema.cpp). The drivers' own sections (camera
// blocks, ptu:, base:) are declared as one Section key each, read by their parsers. Immutable
// after first use; safe to read from any thread.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include "config/config.h"

namespace saccade::daemon {

class MapReader;

enum class Type {
  Bool,
  Int,     // within [lo, hi]
  Number,  // within [lo, hi]
  String,
  Path,     // relative to the configuration file's folder
  Choice,   // one of choices
  Custom,   // a structured value with its own reader (read)
  Section,  // a driver's section, read by the driver's parser (its keys are documented there)
  Driver,   // a key of a driver's section the daemon uses too (documented with the driver's keys)
};

// Live: a SIGHUP applies the file's value. Restart: a SIGHUP keeps the running value and names the
// key in its warning; it needs a restart.
enum class Reload { Live, Restart };

struct Key {
  std::string name;  // "search.max_time_s": the sections and the key, as the file nests them
  Type type = Type::Int;
  double lo = 0, hi = 0;             // Int, Number: the one range the file may give
  std::vector<std::string> choices;  // Choice
  bool allow_empty = true;           // String, Path: "" is allowed (and usually means off)
  Reload reload = Reload::Restart;
  std::string doc;         // docs/config.md's meaning column
  std::string range_note;  // added to the range column (a cross-key condition), or the whole of it
                           // for String, Path, Custom and Section
  std::string alias_of;    // an earlier name still read into that key; not dumped or documented

  std::function<nlohmann::json(const Config&)> get;         // the value as the dump (and the file) spell it
  std::function<void(Config&, const nlohmann::json&)> set;  // a checked value (not Custom, Section)
  // Custom and Section: reads the key's node into c (field is its full name).
  std::function<void(MapReader&, const YAML::Node&, const std::string& field, Config& c)> read;
  // Section: how a restart keeps the running value (others: set(to, get(from))).
  std::function<void(Config& to, const Config& from)> keep;
  // A condition over other keys, checked once the value is set: "" or why it is refused.
  std::function<std::string(const Config&)> check;

  std::string section() const;  // "search" for "search.max_time_s", "faults.recovery" for its keys
  std::string leaf() const;     // "max_time_s"
};

// Every key, in the order the file's sections are read (a key that another's check names comes
// first).
const std::vector<Key>& configSchema();
// The key of that full name (aliases included), or nullptr.
const Key* findKey(const std::string& name);

// Reads key k (when the mapping has it) into c, range-checked, and runs its check.
void readKey(MapReader& r, const Key& k, Config& c);
// Reads every key of section (and its subsections, as mappings) from r, in schema order.
void readKeys(MapReader& r, const std::string& section, Config& c);

// docs/config.md's tables: one row per documented key whose name starts with one of prefixes
// ("search." or "search" alike), in schema order.
std::string markdownTable(const std::vector<std::string>& prefixes);
// docs text with every generated block (between "<!-- schema: PREFIX... -->" and
// "<!-- end schema -->") replaced by markdownTable() of its prefixes.
std::string regenerateDocs(const std::string& docs);
// The default (of Config{}) and the range as docs/config.md's columns show them.
std::string defaultText(const Key& k);
std::string rangeText(const Key& k);

namespace schema_detail {
// The tables, by part of the file (schema_daemon.cpp, schema_search.cpp).
void addDaemonKeys(std::vector<Key>& out);
void addAlgorithmKeys(std::vector<Key>& out);
void addRunKeys(std::vector<Key>& out);
// Numbers as the docs write them: whole numbers in full, powers of ten from a million as 1eN.
std::string numberText(double v);
}  // namespace schema_detail

}  // namespace saccade::daemon
