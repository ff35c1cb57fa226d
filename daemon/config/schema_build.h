// Builders for the schema's tables (schema_*.cpp): a key from its name, the Config field it sets
// (a callable that returns a reference to it, for Config and const Config alike), its range,
// reload and documentation line. Private to daemon/config.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "config/schema.h"

// The field of a Config that a key reads and writes: SACCADE_FIELD(search.params.max_time_s).
#define SACCADE_FIELD(member) \
  [](auto& cfg) -> auto& { return cfg.member; }

namespace saccade::daemon::schema_detail {

using nlohmann::json;
constexpr Reload kLive = Reload::Live;
constexpr Reload kRestart = Reload::Restart;

inline Key base(std::string name, Type type, Reload reload, std::string doc) {
  Key k;
  k.name = std::move(name);
  k.type = type;
  k.reload = reload;
  k.doc = std::move(doc);
  return k;
}

// A key whose value is the field itself (bool, int, double, std::string).
template <typename T, typename F>
Key plain(std::string name, Type type, F field, Reload reload, std::string doc) {
  Key k = base(std::move(name), type, reload, std::move(doc));
  k.get = [field](const Config& c) { return json(field(c)); };
  k.set = [field](Config& c, const json& v) { field(c) = v.get<T>(); };
  return k;
}

template <typename F>
Key boolean(std::string name, F field, Reload reload, std::string doc) {
  return plain<bool>(std::move(name), Type::Bool, field, reload, std::move(doc));
}

template <typename F>
Key integer(std::string name, F field, double lo, double hi, Reload reload, std::string doc) {
  Key k = plain<int>(std::move(name), Type::Int, field, reload, std::move(doc));
  k.lo = lo;
  k.hi = hi;
  return k;
}

template <typename F>
Key number(std::string name, F field, double lo, double hi, Reload reload, std::string doc) {
  Key k = plain<double>(std::move(name), Type::Number, field, reload, std::move(doc));
  k.lo = lo;
  k.hi = hi;
  return k;
}

// String and Path: range_note says what the value is ("a folder", "group name").
template <typename F>
Key text(std::string name, Type type, F field, bool allow_empty, std::string range_note, Reload reload,
         std::string doc) {
  Key k = plain<std::string>(std::move(name), type, field, reload, std::move(doc));
  k.allow_empty = allow_empty;
  k.range_note = std::move(range_note);
  return k;
}

template <typename F>
Key choice(std::string name, F field, std::vector<std::string> choices, Reload reload, std::string doc) {
  Key k = plain<std::string>(std::move(name), Type::Choice, field, reload, std::move(doc));
  k.choices = std::move(choices);
  return k;
}

// A choice of two words that sets a flag: off_word false, on_word true.
template <typename F>
Key flag(std::string name, F field, std::string off_word, std::string on_word, Reload reload, std::string doc) {
  Key k = base(std::move(name), Type::Choice, reload, std::move(doc));
  k.choices = {off_word, on_word};
  k.get = [field, off_word, on_word](const Config& c) { return json(field(c) ? on_word : off_word); };
  k.set = [field, on_word](Config& c, const json& v) { field(c) = v.get<std::string>() == on_word; };
  return k;
}

// A structured value: its reader, its dump and (for a restart) how the running value is kept.
inline Key custom(std::string name, std::string range_note, Reload reload, std::string doc, decltype(Key::read) read,
                  decltype(Key::get) get, decltype(Key::set) set) {
  Key k = base(std::move(name), Type::Custom, reload, std::move(doc));
  k.range_note = std::move(range_note);
  k.read = std::move(read);
  k.get = std::move(get);
  k.set = std::move(set);
  return k;
}

}  // namespace saccade::daemon::schema_detail
