#include "attention/params.h"

#include <cmath>
#include <sstream>

namespace saccade::attention {
namespace {

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

constexpr std::array<const char*, saliency::kNumGroups> kGroupKeys{"cm", "fm_i", "fm_c", "fm_o"};

}  // namespace

std::optional<std::string> validateKalman(const KalmanParams& kalman, const std::string& prefix) {
  for (int g = 0; g < saliency::kNumGroups; ++g) {
    const auto gi = static_cast<std::size_t>(g);
    const std::string key = std::string(kGroupKeys[gi]);
    if (!std::isfinite(kalman.q[gi]) || kalman.q[gi] < 0) {
      return prefix + ".q." + key + ": " + num(kalman.q[gi]) + " is negative (noise must be >= 0)";
    }
    if (!std::isfinite(kalman.r[gi]) || kalman.r[gi] < 0) {
      return prefix + ".r." + key + ": " + num(kalman.r[gi]) + " is negative (noise must be > 0)";
    }
    if (kalman.r[gi] == 0) {
      return prefix + ".r." + key + ": 0 (measurement noise must be > 0)";
    }
    if (!std::isfinite(kalman.p0[gi]) || kalman.p0[gi] < 0) {
      return prefix + ".p0." + key + ": " + num(kalman.p0[gi]) + " is negative (covariance must be >= 0)";
    }
  }
  return std::nullopt;
}

Status AttentionParams::validate() const {
  const std::string prefix = "attention";
  if (bands.empty()) return invalidArgument(prefix + ".bands: empty band list (need at least one [tmin, tmax])");
  for (std::size_t i = 0; i < bands.size(); ++i) {
    const Band& b = bands[i];
    const std::string field = prefix + ".bands[" + std::to_string(i) + "]";
    if (!std::isfinite(b.tmin) || !std::isfinite(b.tmax)) return invalidArgument(field + ": not a finite number");
    if (b.tmin < 0 || b.tmin > 255) return invalidArgument(field + ".tmin: " + num(b.tmin) + " outside 0..255");
    if (b.tmax < 0 || b.tmax > 255) return invalidArgument(field + ".tmax: " + num(b.tmax) + " outside 0..255");
    if (b.tmin > b.tmax) return invalidArgument(field + ": tmin " + num(b.tmin) + " > tmax " + num(b.tmax));
    if (b.tmin == b.tmax) return invalidArgument(field + ": empty band, tmin = tmax = " + num(b.tmin));
    if (i > 0) {
      const Band& prev = bands[i - 1];
      if (b.tmin >= prev.tmax) {
        return invalidArgument(field + ": not descending (tmin " + num(b.tmin) + " >= bands[" + std::to_string(i - 1) +
                               "].tmax " + num(prev.tmax) + ")");
      }
      if (b.tmax > prev.tmin) {
        return invalidArgument(field + ": overlaps bands[" + std::to_string(i - 1) + "] (tmax " + num(b.tmax) +
                               " > tmin " + num(prev.tmin) + ")");
      }
    }
  }
  if (!std::isfinite(min_region_px) || min_region_px < 0) {
    return invalidArgument(prefix + ".min_region_px: " + num(min_region_px) + " must be >= 0");
  }
  if (max_candidates < 1)
    return invalidArgument(prefix + ".max_candidates: " + std::to_string(max_candidates) + " must be >= 1");
  if (inhibition_radius < 0 || inhibition_radius > 64) {
    return invalidArgument(prefix + ".inhibition_radius: " + std::to_string(inhibition_radius) + " outside 0..64");
  }
  if (auto err = validateKalman(kalman, prefix + ".kalman")) return invalidArgument(*err);
  if (!std::isfinite(distractor_noise_scale) || distractor_noise_scale < 1) {
    return invalidArgument(prefix + ".distractor_noise_scale: " + num(distractor_noise_scale) + " must be >= 1");
  }
  return Ok{};
}

}  // namespace saccade::attention
