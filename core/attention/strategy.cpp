#include "attention/strategy.h"

#include <array>
#include <cctype>
#include <utility>

namespace saccade::attention {
namespace {
constexpr std::array<std::pair<Strategy, std::string_view>, 5> kNames{{
    {Strategy::B0T0K0, kStrategyNames[0]},
    {Strategy::B1T0K0, kStrategyNames[1]},
    {Strategy::B1T1K0, kStrategyNames[2]},
    {Strategy::B1T1K1, kStrategyNames[3]},
    {Strategy::B1T1K1D, kStrategyNames[4]},
}};

bool equalsIgnoreCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::toupper(static_cast<unsigned char>(a[i])) != std::toupper(static_cast<unsigned char>(b[i]))) {
      return false;
    }
  }
  return true;
}
}  // namespace

std::string_view toString(Strategy s) {
  for (const auto& [value, name] : kNames) {
    if (value == s) return name;
  }
  return "unknown";
}

std::optional<Strategy> parseStrategy(std::string_view text) {
  for (const auto& [value, name] : kNames) {
    if (equalsIgnoreCase(text, name)) return value;
  }
  return std::nullopt;
}

}  // namespace saccade::attention
