// Reads AttentionParams from the "attention" section of a YAML configuration (docs/config.md).
// Free functions; thread-safe. Errors come back as one message naming the field.
#pragma once

#include <string>
#include <string_view>

#include "attention/params.h"
#include "common/result.h"

namespace YAML {
class Node;
}

namespace saccade::attention {

// Missing keys keep their defaults; unknown keys, wrong types and invalid values are errors, e.g.
// "attention.kalman.q.cm: -1 is negative (noise must be >= 0)". The result has passed validate().
Result<AttentionParams, std::string> parseAttentionParams(const YAML::Node& node,
                                                          const std::string& prefix = "attention");
// A Kalman section alone ({q, r, p0}, each a number or {cm, fm_i, fm_c, fm_o}; r in weight units,
// R = r / n^2 per group of n), for a configuration that keeps it outside "attention".
Result<KalmanParams, std::string> parseKalmanParams(const YAML::Node& node, const std::string& prefix = "kalman");
// The same from YAML text holding the section's content (the mapping under "attention:").
Result<AttentionParams, std::string> parseAttentionParamsText(std::string_view yaml,
                                                              const std::string& prefix = "attention");

}  // namespace saccade::attention
