// The search strategies of Tab. 1 of the paper, plus B1T1K1D (beyond the paper, sec. 4.4): a plain
// value that the search and the bench switch on. Free functions; thread-safe.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace saccade::attention {

// B = bottom-up saliency, T = top-down weights, K = Kalman filter on the weights.
enum class Strategy {
  B0T0K0,   // no attention: exhaustive telephoto scan of the whole view
  B1T0K0,   // bottom-up only: w = all ones, never adapted
  B1T1K0,   // top-down, one-shot update of eq. 5 from the latest target
  B1T1K1,   // TBB: Kalman-filtered weights (eqs. 6-10); the default
  B1T1K1D,  // TBB plus negative evidence from verified distractors (docs/model.md); opt-in
};

inline constexpr Strategy kDefaultStrategy = Strategy::B1T1K1;

// Every strategy's name, in the order of the enum: the one list that the protocol, the
// configuration, saccaded's --strategy and saccadectl accept (header-only for saccadectl).
inline constexpr std::array<std::string_view, 5> kStrategyNames{"B0T0K0", "B1T0K0", "B1T1K0", "B1T1K1", "B1T1K1D"};
inline std::vector<std::string> strategyNames() { return {kStrategyNames.begin(), kStrategyNames.end()}; }
// "B0T0K0, B1T0K0, ..." for messages; sep " | " for help texts.
inline std::string strategyList(std::string_view sep = ", ") {
  std::string s;
  for (const auto n : kStrategyNames) s += (s.empty() ? "" : std::string(sep)) + std::string(n);
  return s;
}

std::string_view toString(Strategy s);
// Inverse of toString(), case-insensitive; nullopt for anything else.
std::optional<Strategy> parseStrategy(std::string_view text);

// Whether the strategy picks fixations from a saliency map at all (false: exhaustive scan).
constexpr bool usesSaliency(Strategy s) { return s != Strategy::B0T0K0; }
// Whether verified targets change the weights.
constexpr bool usesTopDown(Strategy s) {
  return s == Strategy::B1T1K0 || s == Strategy::B1T1K1 || s == Strategy::B1T1K1D;
}
constexpr bool usesKalman(Strategy s) { return s == Strategy::B1T1K1 || s == Strategy::B1T1K1D; }
// Whether regions verified as non-targets change the weights too.
constexpr bool learnsFromDistractors(Strategy s) { return s == Strategy::B1T1K1D; }

}  // namespace saccade::attention
