#include "saliency/weights.h"

#include <cmath>

namespace saccade::saliency {

namespace {
constexpr std::array<std::string_view, kNumFeatures> kFeatureNames = {"I", "RG", "BY", "O0", "O45", "O90", "O135"};
constexpr std::array<std::string_view, kNumConspicuity> kChannelNames = {"I", "C", "O"};
constexpr std::array<Group, kNumGroups> kGroups = {Group::CM, Group::FmI, Group::FmC, Group::FmO};
}  // namespace

std::string_view featureName(Feature f) { return kFeatureNames[static_cast<std::size_t>(f)]; }
std::string_view channelName(Channel c) { return kChannelNames[static_cast<std::size_t>(c)]; }

double Weights::groupSum(Group g) const {
  const GroupRange r = groupRange(g);
  double sum = 0.0;
  for (int i = r.begin; i < r.begin + r.size; ++i) sum += (*this)[i];
  return sum;
}

bool Weights::satisfiesGroupSums(double tol) const {
  for (double v : values_) {
    if (!std::isfinite(v) || v < 0.0) return false;
  }
  for (Group g : kGroups) {
    if (std::abs(groupSum(g) - groupRange(g).size) > tol * groupRange(g).size) return false;
  }
  return true;
}

void Weights::enforceGroupSums() {
  for (double& v : values_) {
    if (!std::isfinite(v) || v < 0.0) v = 0.0;
  }
  for (Group g : kGroups) {
    const GroupRange r = groupRange(g);
    const double sum = groupSum(g);
    // A group that sums to zero, to a subnormal or to infinity has no direction to keep: it is
    // reset to equal weights (1e-320 once gave inf and then null weights).
    const bool usable = std::isnormal(sum) && std::isnormal(r.size / sum);
    const double scale = usable ? r.size / sum : 0.0;
    for (int i = r.begin; i < r.begin + r.size; ++i) (*this)[i] = usable ? (*this)[i] * scale : 1.0;
  }
}

std::string Weights::name(int index) {
  if (index < 0 || index >= kNumWeights) return "?";
  if (index < kNumConspicuity) return "CM-" + std::string(kChannelNames[static_cast<std::size_t>(index)]);
  const int m = index - kNumConspicuity;
  const int k = m % kScalesPerFeature;
  return "FM-" + std::string(kFeatureNames[static_cast<std::size_t>(m / kScalesPerFeature)]) + "[" +
         std::to_string(centreLevel(k)) + "-" + std::to_string(surroundLevel(k)) + "]";
}

int Weights::indexOf(std::string_view n) {
  for (int i = 0; i < kNumWeights; ++i) {
    if (name(i) == n) return i;
  }
  return -1;
}

}  // namespace saccade::saliency
