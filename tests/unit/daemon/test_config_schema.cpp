// The configuration schema (daemon/config/schema.h) is the one declaration of every key: the reader
// takes each key at its range's ends and refuses it just outside, the core's validate() agrees with
// that range, the dump shows every key, the reload differences name every restart key, and
// docs/config.md's tables and the fuzz dictionary are the schema's.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "config/config.h"
#include "config/config_json.h"
#include "config/schema.h"

namespace saccade::daemon {
namespace {

bool numeric(const Key& k) { return k.type == Type::Int || k.type == Type::Number; }
bool inFile(const Key& k) { return k.type != Type::Section && k.type != Type::Driver; }

// A configuration with sim.scene and the key set to value (a YAML scalar).
std::string withKey(const std::string& name, const std::string& value) {
  YAML::Node root;
  root["sim"]["scene"] = "s.yaml";
  std::vector<std::string> parts;
  std::stringstream ss(name);
  for (std::string p; std::getline(ss, p, '.');) parts.push_back(p);
  YAML::Node node = root;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    YAML::Node next = node[parts[i]];
    node.reset(next);
  }
  node[parts.back()] = YAML::Load(value);
  YAML::Emitter out;
  out << root;
  return std::string(out.c_str()) + "\n";
}

std::string numberYaml(const Key& k, double v) {
  std::ostringstream os;
  os.precision(17);
  if (k.type == Type::Int) {
    os << static_cast<long long>(v);
  } else {
    os << v;
  }
  return os.str();
}

double justOutside(const Key& k, double bound, int side) {
  if (k.type == Type::Int) return bound + side;
  return bound + side * std::max(1e-9, std::abs(bound) * 1e-6);
}

Config parse(const std::string& text) { return parseConfig(text, "t.yaml", "."); }

std::string refusal(const std::string& text) {
  try {
    parse(text);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

double numberOf(const nlohmann::json& v) { return v.get<double>(); }

// A few keys are checked against others (evidence_weak <= evidence_min): at such an end of its
// range the other key takes a value that makes it valid.
std::vector<std::pair<std::string, double>> companions(const std::string& name, double v) {
  if (name == "search.evidence_weak" && v > search::SearchParams{}.evidence_min) return {{"search.evidence_min", v}};
  if (name == "search.evidence_min" && v < search::SearchParams{}.evidence_weak) return {{"search.evidence_weak", v}};
  return {};
}
// verify.min_inliers may not pass the verifier's min_sample_features (30, not a key of the file).
bool boundedByTheVerifier(const Key& k, double v) {
  return k.name == "verify.min_inliers" && v > verify::VerifierParams{}.min_sample_features;
}

TEST(ConfigSchema, EveryNumericKeyIsReadAtItsEndsAndRefusedOutside) {
  int checked = 0;
  for (const Key& k : configSchema()) {
    if (!numeric(k) || !inFile(k)) continue;
    const Key& target = k.alias_of.empty() ? k : *findKey(k.alias_of);
    for (double v : {k.lo, k.hi}) {
      std::string text = withKey(k.name, numberYaml(k, v));
      if (boundedByTheVerifier(k, v)) {
        EXPECT_NE(refusal(text).find("verify.min_sample_features: must be >= min_inliers"), std::string::npos);
        continue;
      }
      for (const auto& [other, value] : companions(k.name, v)) {
        YAML::Node root = YAML::Load(text);
        root[other.substr(0, other.find('.'))][other.substr(other.find('.') + 1)] = value;
        YAML::Emitter out;
        out << root;
        text = out.c_str();
      }
      Config c;
      try {
        c = parse(text);
      } catch (const ConfigError& e) {
        ADD_FAILURE() << k.name << " = " << v << " refused: " << e.what();
        continue;
      }
      EXPECT_DOUBLE_EQ(numberOf(target.get(c)), v) << k.name;
      ++checked;
    }
    for (int side : {-1, 1}) {
      const double out = justOutside(k, side < 0 ? k.lo : k.hi, side);
      const std::string msg = refusal(withKey(k.name, numberYaml(k, out)));
      EXPECT_NE(msg.find(k.name + ": "), std::string::npos) << k.name << " = " << out << " -> '" << msg << "'";
      EXPECT_NE(msg.find("is outside ["), std::string::npos) << msg;
    }
  }
  EXPECT_GT(checked, 150);
}

TEST(ConfigSchema, EveryChoiceAndFlagIsRead) {
  for (const Key& k : configSchema()) {
    if (!inFile(k)) continue;
    if (k.type == Type::Bool) {
      for (const char* v : {"true", "false"}) {
        // sim.mock_hardware: true needs the drivers it mocks (checkAcrossSections).
        if (k.name == "sim.mock_hardware" && std::string(v) == "true") continue;
        const Config c = parse(withKey(k.name, v));
        EXPECT_EQ(k.get(c), std::string(v) == "true") << k.name;
      }
    }
    if (k.type == Type::Choice) {
      // drivers.* need their devices' sections; the simulated ones are read here, the rest by the
      // integration tests.
      for (const std::string& v : k.choices) {
        if (k.name.rfind("drivers.", 0) == 0 && v != "sim") continue;
        const Config c = parse(withKey(k.name, v));
        EXPECT_EQ(k.get(c), v) << k.name;
      }
      const std::string msg = refusal(withKey(k.name, "no_such_value"));
      EXPECT_NE(msg.find(k.name + ": 'no_such_value' is not one of: "), std::string::npos) << msg;
    }
  }
}

TEST(ConfigSchema, TheEarlierNameOfMaxTimeIsStillRead) {
  const Config c = parse(withKey("search.max_modelled_s", "90"));
  EXPECT_EQ(c.search.params.max_time_s, 90);
  EXPECT_FALSE(toJson(c)["search"].contains("max_modelled_s"));
}

// The core's validate() has either the schema's bound or none on each side: a value the file may
// give passes it, and where it refuses just outside the schema's range it refuses there and not
// somewhere else (issue 28: search.max_fixations was 0 = unlimited in the core, 1..100000 in the
// reader).
TEST(ConfigSchema, CoreValidationAgreesWithTheSchemasRanges) {
  auto coreError = [](const Config& c) -> std::string {
    if (Status v = c.verify.params.validate(); !v) return v.error().message;
    if (Status v = machineParams(c).validate(); !v) return v.error().message;
    return "";
  };
  int bounded = 0;
  for (const Key& k : configSchema()) {
    if (!numeric(k) || !inFile(k) || !k.alias_of.empty()) continue;
    for (double v : {k.lo, k.hi}) {
      if (boundedByTheVerifier(k, v)) continue;
      Config c;
      k.set(c, v);
      for (const auto& [other, value] : companions(k.name, v)) findKey(other)->set(c, value);
      EXPECT_EQ(coreError(c), "") << k.name << " = " << v;
    }
    for (int side : {-1, 1}) {
      const double bound = side < 0 ? k.lo : k.hi;
      Config near, far;
      double far_value = bound + side * std::max(1.0, std::abs(bound)) * 1000;
      if (k.type == Type::Int) far_value = std::clamp(far_value, -2e9, 2e9);
      k.set(near, justOutside(k, bound, side));
      k.set(far, far_value);
      const bool refuses_near = !coreError(near).empty(), refuses_far = !coreError(far).empty();
      if (refuses_near) ++bounded;
      EXPECT_TRUE(refuses_near || !refuses_far)
          << k.name << ": the core refuses " << numberYaml(k, far_value) << " (" << coreError(far) << ") but not "
          << numberYaml(k, justOutside(k, bound, side)) << ": its bound differs from the schema's "
          << numberYaml(k, bound);
    }
  }
  EXPECT_GT(bounded, 20);  // the core checks many of them itself
}

// Every key is in the dump at its place, and the dump has nothing the schema does not declare.
TEST(ConfigSchema, TheDumpIsTheSchema) {
  const Config c = parse(withKey("search.max_time_s", "100"));
  const nlohmann::json j = toJson(c);
  std::set<std::string> dumped;
  const nlohmann::json flat = j.flatten();
  for (const auto& item : flat.items()) {
    std::string name = item.key().substr(1);
    for (auto& ch : name)
      if (ch == '/') ch = '.';
    dumped.insert(name);
  }
  for (const Key& k : configSchema()) {
    if (!k.alias_of.empty()) continue;
    bool found = false;
    for (const auto& d : dumped) found = found || d == k.name || d.rfind(k.name + ".", 0) == 0;
    EXPECT_TRUE(found) << k.name << " is not in the dump";
  }
  for (const auto& d : dumped) {
    if (d == "path") continue;
    std::string n = d;
    while (!n.empty() && findKey(n) == nullptr) {
      const auto dot = n.rfind('.');
      n = dot == std::string::npos ? "" : n.substr(0, dot);
    }
    EXPECT_FALSE(n.empty()) << d << " is dumped but not declared";
  }
}

// A SIGHUP names and keeps every restart key that changed and applies every live one.
TEST(ConfigSchema, ReloadKeepsTheRestartKeysAndAppliesTheLiveOnes) {
  const Config running;
  int restart = 0, live = 0;
  for (const Key& k : configSchema()) {
    if (!k.alias_of.empty() || !(numeric(k) || k.type == Type::Bool || k.type == Type::Driver)) continue;
    Config loaded = running;
    const nlohmann::json before = k.get(running);
    nlohmann::json changed;
    if (before.is_boolean()) {
      changed = !before.get<bool>();
    } else {
      changed = before.get<double>() == k.hi ? k.lo : k.hi;
      if (k.type == Type::Driver) changed = before.get<double>() + 1;
      if (k.type == Type::Int || before.is_number_integer()) changed = static_cast<int>(changed.get<double>());
    }
    k.set(loaded, changed);
    ASSERT_NE(k.get(loaded), before) << k.name;
    const std::string diff = unsafeReloadDifferences(running, loaded);
    const Config applied = reloadedConfig(running, loaded);
    if (k.reload == Reload::Restart) {
      EXPECT_EQ(diff, k.name);
      EXPECT_EQ(k.get(applied), before) << k.name;
      ++restart;
    } else {
      EXPECT_EQ(diff, "") << k.name;
      EXPECT_EQ(k.get(applied), k.get(loaded)) << k.name;
      ++live;
    }
  }
  EXPECT_GT(restart, 30);
  EXPECT_GT(live, 50);
  // A driver's section is kept whole, less its live keys.
  Config loaded = running;
  loaded.ptu.driver.limits.pan.max_deg = 100;
  loaded.ptu.driver.stabilisation.max_wait_s = loaded.ptu.stabilisation_s = 0.5;
  EXPECT_EQ(unsafeReloadDifferences(running, loaded), "ptu");
  const Config applied = reloadedConfig(running, loaded);
  EXPECT_EQ(applied.ptu.driver.limits.pan.max_deg, running.ptu.driver.limits.pan.max_deg);
  EXPECT_EQ(applied.ptu.stabilisation_s, 0.5);
  EXPECT_EQ(applied.ptu.driver.stabilisation.max_wait_s, 0.5);
}

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// docs/config.md's key tables are generated from the schema: the committed file is what
// regenerateDocs() makes of it. On a difference the test writes the regenerated file beside the
// test binary; copy it over docs/config.md.
TEST(ConfigSchema, DocsAgreeWithTheSchema) {
  const std::string path = std::string(SACCADE_SOURCE_DIR) + "/docs/config.md";
  const std::string docs = readFile(path);
  ASSERT_FALSE(docs.empty()) << path;
  const std::string generated = regenerateDocs(docs);
  if (generated != docs) {
    const std::string out = std::string(SACCADE_BIN_DIR) + "/config.md.generated";
    std::ofstream(out) << generated;
    ADD_FAILURE() << "docs/config.md disagrees with the schema; the regenerated file is " << out
                  << " (diff it, then copy it over docs/config.md)";
  }
  // Every documented key is in exactly one generated table.
  std::string tables;
  for (std::size_t at = docs.find("<!-- schema:"); at != std::string::npos; at = docs.find("<!-- schema:", at + 1))
    tables += docs.substr(at, docs.find("<!-- end schema -->", at) - at);
  for (const Key& k : configSchema()) {
    if (!k.alias_of.empty() || k.type == Type::Driver) continue;
    const std::string row = "| " + (k.type == Type::Section ? k.name + ".*" : k.name) + " |";
    const auto first = tables.find(row);
    EXPECT_NE(first, std::string::npos) << k.name << " has no row in docs/config.md's generated tables";
    EXPECT_EQ(tables.find(row, first + 1), std::string::npos) << k.name << " has two rows";
  }
}

TEST(ConfigSchema, TheFuzzDictionaryHasEveryKey) {
  const std::string dict = readFile(std::string(SACCADE_SOURCE_DIR) + "/tests/fuzz/fuzz_config.dict");
  ASSERT_FALSE(dict.empty());
  for (const Key& k : configSchema()) {
    std::stringstream ss(k.name);
    for (std::string part; std::getline(ss, part, '.');)
      EXPECT_NE(dict.find("\"" + part + ":\""), std::string::npos) << part << " (" << k.name << ") is not in the dict";
  }
}

}  // namespace
}  // namespace saccade::daemon
