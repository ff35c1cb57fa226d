#include "attention/config.h"

#include <array>
#include <set>
#include <sstream>

#include <yaml-cpp/yaml.h>

namespace saccade::attention {
namespace {

using R = Result<AttentionParams, std::string>;

constexpr std::array<const char*, saliency::kNumGroups> kGroupKeys{"cm", "fm_i", "fm_c", "fm_o"};

struct FieldError {
  std::string message;
};

double toDouble(const YAML::Node& n, const std::string& field) {
  if (!n.IsScalar()) throw FieldError{field + ": expected a number"};
  try {
    return n.as<double>();
  } catch (const YAML::Exception&) {
    throw FieldError{field + ": '" + n.Scalar() + "' is not a number"};
  }
}

int toInt(const YAML::Node& n, const std::string& field) {
  if (!n.IsScalar()) throw FieldError{field + ": expected an integer"};
  try {
    return n.as<int>();
  } catch (const YAML::Exception&) {
    throw FieldError{field + ": '" + n.Scalar() + "' is not an integer"};
  }
}

void checkKeys(const YAML::Node& map, const std::string& field, const std::set<std::string>& allowed) {
  for (const auto& kv : map) {
    const std::string key = kv.first.as<std::string>();
    if (!allowed.contains(key)) throw FieldError{field + "." + key + ": unknown key"};
  }
}

// A scalar (all four groups) or a mapping {cm, fm_i, fm_c, fm_o}.
void readPerGroup(const YAML::Node& n, const std::string& field, std::array<double, saliency::kNumGroups>& out) {
  if (n.IsScalar()) {
    out.fill(toDouble(n, field));
    return;
  }
  if (!n.IsMap()) throw FieldError{field + ": expected a number or a mapping {cm, fm_i, fm_c, fm_o}"};
  checkKeys(n, field, {"cm", "fm_i", "fm_c", "fm_o"});
  for (std::size_t g = 0; g < out.size(); ++g) {
    if (n[kGroupKeys[g]]) out[g] = toDouble(n[kGroupKeys[g]], field + "." + kGroupKeys[g]);
  }
}

KalmanParams parseKalman(const YAML::Node& k, const std::string& field) {
  KalmanParams out;
  if (!k || k.IsNull()) return out;
  if (!k.IsMap()) throw FieldError{field + ": expected a mapping"};
  checkKeys(k, field, {"q", "r", "p0"});
  if (k["q"]) readPerGroup(k["q"], field + ".q", out.q);
  if (k["p0"]) readPerGroup(k["p0"], field + ".p0", out.p0);
  if (k["r"]) {
    // In weight units, like q and p0: R (in units of c, eq. 8) = r / n^2 for a group of n, which
    // gives every group the same gain for the same r (docs/model.md).
    std::array<double, saliency::kNumGroups> r{};
    for (int g = 0; g < saliency::kNumGroups; ++g) {  // defaults, in weight units
      const double n = saliency::groupRange(static_cast<saliency::Group>(g)).size;
      r[static_cast<std::size_t>(g)] = out.r[static_cast<std::size_t>(g)] * n * n;
    }
    readPerGroup(k["r"], field + ".r", r);
    for (int g = 0; g < saliency::kNumGroups; ++g) {
      const auto gi = static_cast<std::size_t>(g);
      if (!(r[gi] > 0) || !std::isfinite(r[gi])) {
        std::ostringstream v;
        v << r[gi];
        throw FieldError{field + ".r." + kGroupKeys[gi] + ": " + v.str() + " must be > 0 (noise)"};
      }
      const double n = saliency::groupRange(static_cast<saliency::Group>(g)).size;
      out.r[gi] = r[gi] / (n * n);
    }
  }
  return out;
}

AttentionParams parse(const YAML::Node& node, const std::string& prefix) {
  AttentionParams p;
  if (!node || node.IsNull()) return p;
  if (!node.IsMap()) throw FieldError{prefix + ": expected a mapping"};
  checkKeys(node, prefix,
            {"strategy", "bands", "min_region_px", "max_candidates", "inhibition_radius", "kalman",
             "distractor_noise_scale"});
  if (const auto s = node["strategy"]) {
    const auto parsed = s.IsScalar() ? parseStrategy(s.Scalar()) : std::nullopt;
    if (!parsed) {
      throw FieldError{prefix + ".strategy: '" + (s.IsScalar() ? s.Scalar() : std::string("?")) +
                       "' is not one of B0T0K0, B1T0K0, B1T1K0, B1T1K1, B1T1K1D"};
    }
    p.strategy = *parsed;
  }
  if (const auto b = node["bands"]) {
    if (!b.IsSequence()) throw FieldError{prefix + ".bands: expected a list of [tmin, tmax]"};
    p.bands.clear();
    for (std::size_t i = 0; i < b.size(); ++i) {
      const std::string field = prefix + ".bands[" + std::to_string(i) + "]";
      const YAML::Node e = b[i];
      if (!e.IsSequence() || e.size() != 2) throw FieldError{field + ": expected [tmin, tmax]"};
      p.bands.push_back({toDouble(e[0], field + ".tmin"), toDouble(e[1], field + ".tmax")});
    }
  }
  if (const auto v = node["min_region_px"]) p.min_region_px = toDouble(v, prefix + ".min_region_px");
  if (const auto v = node["max_candidates"]) p.max_candidates = toInt(v, prefix + ".max_candidates");
  if (const auto v = node["inhibition_radius"]) p.inhibition_radius = toInt(v, prefix + ".inhibition_radius");
  if (const auto v = node["distractor_noise_scale"]) {
    p.distractor_noise_scale = toDouble(v, prefix + ".distractor_noise_scale");
  }
  if (const auto k = node["kalman"]) p.kalman = parseKalman(k, prefix + ".kalman");
  return p;
}

}  // namespace

Result<AttentionParams, std::string> parseAttentionParams(const YAML::Node& node, const std::string& prefix) {
  try {
    AttentionParams p = parse(node, prefix);
    if (auto err = p.validate(prefix)) return R::failure(*err);
    return p;
  } catch (const FieldError& e) {
    return R::failure(e.message);
  } catch (const YAML::Exception& e) {
    return R::failure(prefix + ": " + e.what());
  }
}

Result<KalmanParams, std::string> parseKalmanParams(const YAML::Node& node, const std::string& prefix) {
  using RK = Result<KalmanParams, std::string>;
  try {
    KalmanParams k = parseKalman(node, prefix);
    if (auto err = validateKalman(k, prefix)) return RK::failure(*err);
    return k;
  } catch (const FieldError& e) {
    return RK::failure(e.message);
  } catch (const YAML::Exception& e) {
    return RK::failure(prefix + ": " + e.what());
  }
}

Result<AttentionParams, std::string> parseAttentionParamsText(std::string_view yaml, const std::string& prefix) {
  YAML::Node node;
  try {
    node = YAML::Load(std::string(yaml));
  } catch (const YAML::Exception& e) {
    return R::failure(prefix + ": YAML syntax error at line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  return parseAttentionParams(node, prefix);
}

}  // namespace saccade::attention
