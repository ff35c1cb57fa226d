// A strict reader of the Prometheus text exposition format (version 0.0.4) for the tests of
// daemon/output/metrics.h and of the daemon's `metrics` request and textfile: every line is a # HELP or
// # TYPE comment or a sample `name{label="value",...} value`; names are valid; each family's TYPE
// comes before its samples and the family's samples are together; counters end in _total.
#pragma once

#include <cstdlib>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>

namespace saccade::test {

struct PromText {
  std::string error;                      // "" when every line is valid
  std::map<std::string, double> samples;  // "name{labels}" (as written) -> value
  std::map<std::string, std::string> types;
  // The value of a sample by its full key, or -1 when absent.
  double value(const std::string& key) const {
    const auto it = samples.find(key);
    return it == samples.end() ? -1 : it->second;
  }
};

inline PromText parseProm(const std::string& text) {
  PromText p;
  static const std::regex help(R"(^# HELP ([a-zA-Z_:][a-zA-Z0-9_:]*) .+$)");
  static const std::regex type(R"(^# TYPE ([a-zA-Z_:][a-zA-Z0-9_:]*) (counter|gauge|untyped|histogram|summary)$)");
  static const std::regex sample(
      R"(^([a-zA-Z_:][a-zA-Z0-9_:]*)(\{[a-zA-Z_][a-zA-Z0-9_]*="(?:[^"\\\n]|\\.)*"(?:,[a-zA-Z_][a-zA-Z0-9_]*="(?:[^"\\\n]|\\.)*")*\})? ([-+]?[0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?|NaN|\+Inf|-Inf)$)");
  std::istringstream in(text);
  std::string line, current;
  std::set<std::string> done;
  int n = 0;
  auto fail = [&](const std::string& why) {
    if (p.error.empty()) p.error = "line " + std::to_string(n) + ": " + why + ": " + line;
  };
  if (!text.empty() && text.back() != '\n') p.error = "the text does not end with a newline";
  while (std::getline(in, line)) {
    ++n;
    std::smatch m;
    if (std::regex_match(line, m, help)) {
      if (m[1] != current) {
        if (done.count(m[1])) fail("family seen twice");
        if (!current.empty()) done.insert(current);
        current = m[1];
      }
      continue;
    }
    if (std::regex_match(line, m, type)) {
      if (m[1] != current) fail("TYPE without its HELP");
      p.types[m[1]] = m[2];
      if (m[2] == "counter" && std::string(m[1]).size() > 6 &&
          std::string(m[1]).compare(std::string(m[1]).size() - 6, 6, "_total") != 0)
        fail("counter not ending in _total");
      continue;
    }
    if (std::regex_match(line, m, sample)) {
      if (m[1] != current || !p.types.count(m[1])) fail("sample outside its family");
      p.samples[std::string(m[1]) + std::string(m[2])] = std::strtod(std::string(m[3]).c_str(), nullptr);
      continue;
    }
    fail("neither a comment nor a sample");
  }
  return p;
}

}  // namespace saccade::test
