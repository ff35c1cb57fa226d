// The 45 saliency weights of eq. (1): 3 conspicuity-map weights and 42 feature-map weights,
// with the fixed group sums of eq. (4). A plain value type; thread-compatible.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <string_view>

namespace saccade::saliency {

// The seven feature channels, in the order their feature maps appear in the weight vector.
enum class Feature : int { I = 0, RG, BY, O0, O45, O90, O135 };
// The three conspicuity maps.
enum class Channel : int { Intensity = 0, Colour, Orientation };

inline constexpr int kNumFeatures = 7;
inline constexpr int kScalesPerFeature = 6;  // (c, s) in {(2,5),(2,6),(3,6),(3,7),(4,7),(4,8)}
inline constexpr int kNumFeatureMaps = kNumFeatures * kScalesPerFeature;  // 42
inline constexpr int kNumConspicuity = 3;
inline constexpr int kNumWeights = kNumConspicuity + kNumFeatureMaps;  // 45

// Centre and surround pyramid levels of the k-th (0..5) centre-surround pair.
constexpr int centreLevel(int k) { return 2 + k / 2; }
constexpr int surroundLevel(int k) { return centreLevel(k) + 3 + k % 2; }

// Index of a feature map's weight in the 45-vector (3 + 6 * feature + k).
constexpr int fmIndex(Feature f, int k) { return kNumConspicuity + static_cast<int>(f) * kScalesPerFeature + k; }
constexpr int cmIndex(Channel c) { return static_cast<int>(c); }
// Index of feature map number m (0..41) in the 45-vector.
constexpr int fmIndex(int m) { return kNumConspicuity + m; }
// Which conspicuity map a feature feeds.
constexpr Channel channelOf(Feature f) {
  return f == Feature::I ? Channel::Intensity
                         : (f == Feature::RG || f == Feature::BY) ? Channel::Colour : Channel::Orientation;
}

// The four constrained groups of eq. (4): CM (sum 3), FM-I (6), FM-C = RG+BY (12), FM-O (24).
enum class Group : int { CM = 0, FmI, FmC, FmO };
inline constexpr int kNumGroups = 4;
struct GroupRange {
  int begin;   // first index in the 45-vector
  int size;    // number of weights; also the fixed group sum (eq. 4)
};
constexpr GroupRange groupRange(Group g) {
  switch (g) {
    case Group::CM: return {0, 3};
    case Group::FmI: return {3, 6};
    case Group::FmC: return {9, 12};
    case Group::FmO: return {21, 24};
  }
  return {0, 0};
}
constexpr Group groupOf(int index) {
  return index < 3 ? Group::CM : index < 9 ? Group::FmI : index < 21 ? Group::FmC : Group::FmO;
}

class Weights {
 public:
  // All ones: pure bottom-up saliency (every group sum holds).
  Weights() { values_.fill(1.0); }
  static Weights bottomUp() { return Weights{}; }

  double& operator[](int i) { return values_[static_cast<std::size_t>(i)]; }
  double operator[](int i) const { return values_[static_cast<std::size_t>(i)]; }
  double cm(Channel c) const { return (*this)[cmIndex(c)]; }
  double& cm(Channel c) { return (*this)[cmIndex(c)]; }
  double fm(Feature f, int k) const { return (*this)[fmIndex(f, k)]; }
  double& fm(Feature f, int k) { return (*this)[fmIndex(f, k)]; }

  const std::array<double, kNumWeights>& values() const { return values_; }
  std::array<double, kNumWeights>& values() { return values_; }

  double groupSum(Group g) const;
  // True when every group sums to its size (eq. 4) within tol and no weight is negative or NaN.
  bool satisfiesGroupSums(double tol = 1e-9) const;
  // Projects onto the constraint set: clamps negatives to 0 and rescales each group to its sum;
  // a group that is all zero goes back to all ones.
  void enforceGroupSums();

  // "CM-I", "CM-C", "CM-O", "FM-I[2-5]" ... "FM-O135[4-8]".
  static std::string name(int index);
  // Inverse of name(); -1 when unknown.
  static int indexOf(std::string_view name);

  bool operator==(const Weights&) const = default;

 private:
  std::array<double, kNumWeights> values_{};
};

std::string_view featureName(Feature f);  // "I", "RG", "BY", "O0", "O45", "O90", "O135"
std::string_view channelName(Channel c);  // "I", "C", "O"

}  // namespace saccade::saliency
