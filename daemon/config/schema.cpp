// The configuration schema (schema.h): lookup, the generic reader of a key, and docs/config.md's
// tables.
#include "config/schema.h"

#include <cmath>
#include <map>
#include <sstream>
#include <stdexcept>

#include "config/map_reader.h"

namespace saccade::daemon {

using schema_detail::numberText;

namespace {

bool under(const std::string& name, const std::string& prefix) {
  std::string p = prefix;
  if (!p.empty() && p.back() == '.') p.pop_back();
  return name == p || name.rfind(p + ".", 0) == 0;
}

std::string jsonText(const nlohmann::json& v) {
  if (v.is_string()) return v.get<std::string>().empty() ? "\"\"" : v.get<std::string>();
  if (v.is_number_float()) {
    // 1.0 stays "1.0": the docs show a real number as one.
    const double d = v.get<double>();
    std::string s = numberText(d);
    return s.find_first_of(".e") == std::string::npos ? s + ".0" : s;
  }
  if (v.is_array()) {
    std::string s = "[";
    for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + jsonText(v[i]);
    return s + "]";
  }
  if (v.is_object()) {
    std::string s = "{";
    bool first = true;
    for (auto it = v.begin(); it != v.end(); ++it) {
      s += (first ? "" : ", ") + it.key() + ": " + jsonText(it.value());
      first = false;
    }
    return s + "}";
  }
  return v.dump();
}

std::vector<Key> build() {
  std::vector<Key> keys;
  schema_detail::addDaemonKeys(keys);
  schema_detail::addAlgorithmKeys(keys);
  schema_detail::addRunKeys(keys);
  return keys;
}

}  // namespace

// Numbers as the docs write them: whole numbers in full, powers of ten from a million as 1eN.
std::string schema_detail::numberText(double v) {
  if (v == std::floor(v) && std::abs(v) < 1e16) {
    if (std::abs(v) >= 1e6) {
      const double e = std::log10(std::abs(v));
      if (e == std::floor(e)) return std::string(v < 0 ? "-" : "") + "1e" + std::to_string(static_cast<int>(e));
    }
    return std::to_string(static_cast<long long>(v));
  }
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

std::string Key::section() const {
  const auto dot = name.rfind('.');
  return dot == std::string::npos ? std::string() : name.substr(0, dot);
}

std::string Key::leaf() const {
  const auto dot = name.rfind('.');
  return dot == std::string::npos ? name : name.substr(dot + 1);
}

const std::vector<Key>& configSchema() {
  static const std::vector<Key> keys = build();
  return keys;
}

const Key* findKey(const std::string& name) {
  static const std::map<std::string, const Key*> index = [] {
    std::map<std::string, const Key*> m;
    for (const Key& k : configSchema()) m.emplace(k.name, &k);
    return m;
  }();
  const auto it = index.find(name);
  return it == index.end() ? nullptr : it->second;
}

void readKey(MapReader& r, const Key& k, Config& c) {
  const Key& target = k.alias_of.empty() ? k : *findKey(k.alias_of);
  r.with(k.leaf(), [&](const YAML::Node& n, const std::string& f) {
    switch (k.type) {
      case Type::Bool:
        target.set(c, r.toBool(n, f));
        break;
      case Type::Int:
        target.set(c, r.toInt(n, f, static_cast<long>(k.lo), static_cast<long>(k.hi)));
        break;
      case Type::Number:
        target.set(c, r.toDouble(n, f, k.lo, k.hi));
        break;
      case Type::String:
        target.set(c, r.toText(n, f, k.allow_empty));
        break;
      case Type::Path:
        target.set(c, r.toPath(n, f, k.allow_empty));
        break;
      case Type::Choice:
        target.set(c, r.toChoice(n, f, k.choices));
        break;
      case Type::Custom:
        k.read(r, n, f, c);
        break;
      case Type::Section:
      case Type::Driver:
        throw std::logic_error(k.name + ": a driver's key, read by the driver's parser");
    }
    if (k.check) {
      if (const std::string why = k.check(c); !why.empty()) fail(r.ctx(), n.Mark(), f, why);
    }
  });
}

void readKeys(MapReader& r, const std::string& section, Config& c) {
  std::vector<std::string> subsections;
  for (const Key& k : configSchema()) {
    if (k.type == Type::Section || k.type == Type::Driver) continue;
    const std::string s = k.section();
    if (s == section) {
      readKey(r, k, c);
      continue;
    }
    if (s.rfind(section + ".", 0) != 0) continue;
    const std::string rest = s.substr(section.size() + 1);
    const std::string sub = rest.substr(0, rest.find('.'));
    bool seen = false;
    for (const auto& done : subsections) seen = seen || done == sub;
    if (seen) continue;
    subsections.push_back(sub);
    r.section(sub, [&](MapReader& m) { readKeys(m, section + "." + sub, c); });
  }
}

std::string defaultText(const Key& k) {
  if (k.type == Type::Section) return "";
  static const Config defaults;
  return jsonText(k.get(defaults));
}

std::string rangeText(const Key& k) {
  std::string range;
  switch (k.type) {
    case Type::Int:
    case Type::Number:
      range = numberText(k.lo) + ".." + numberText(k.hi);
      break;
    case Type::Bool:
      range = "true, false";
      break;
    case Type::Choice:
      for (const auto& v : k.choices) range += (range.empty() ? "" : ", ") + v;
      break;
    default:
      return k.range_note;
  }
  return k.range_note.empty() ? range : range + "; " + k.range_note;
}

std::string markdownTable(const std::vector<std::string>& prefixes) {
  std::string out = "| key | default | range / values | reload | meaning |\n|---|---|---|---|---|\n";
  for (const Key& k : configSchema()) {
    if (!k.alias_of.empty() || k.type == Type::Driver) continue;
    bool wanted = false;
    for (const auto& p : prefixes) wanted = wanted || under(k.name, p);
    if (!wanted) continue;
    const std::string name = k.type == Type::Section ? k.name + ".*" : k.name;
    out += "| " + name + " | " + defaultText(k) + " | " + rangeText(k) + " | " +
           (k.reload == Reload::Live ? "live" : "restart") + " | " + k.doc + " |\n";
  }
  return out;
}

std::string regenerateDocs(const std::string& docs) {
  static const std::string kOpen = "<!-- schema:", kEnd = "<!-- end schema -->";
  std::string out;
  std::size_t pos = 0;
  for (;;) {
    const std::size_t open = docs.find(kOpen, pos);
    if (open == std::string::npos) break;
    const std::size_t close = docs.find("-->\n", open);
    const std::size_t end = close == std::string::npos ? close : docs.find(kEnd, close);
    if (end == std::string::npos) break;
    std::istringstream words(docs.substr(open + kOpen.size(), close - open - kOpen.size()));
    std::vector<std::string> prefixes;
    for (std::string w; words >> w;) prefixes.push_back(w);
    out += docs.substr(pos, close + 4 - pos) + markdownTable(prefixes);
    pos = end;
  }
  return out + docs.substr(pos);
}

}  // namespace saccade::daemon
