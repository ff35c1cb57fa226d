// One list of strategy names (issue 15): what the search machine knows, the protocol, the
// configuration and the command lines accept. B1T1K1D was refused by the protocol and by
// saccaded --strategy while the docs and saccadectl offered it.
#include <string>

#include <gtest/gtest.h>

#include "attention/strategy.h"
#include "config/config.h"
#include "control/protocol.h"

namespace saccade::daemon {
namespace {

std::string searchLine(const std::string& strategy) {
  return "{\"v\":1,\"cmd\":\"search\",\"sample\":\"/x.png\",\"count\":1,\"strategy\":\"" + strategy + "\"}";
}

TEST(StrategyNames, EveryStrategyOfTheMachineIsAcceptedEverywhere) {
  ASSERT_EQ(attention::kStrategyNames.size(), 5u);
  for (const auto name : attention::kStrategyNames) {
    const std::string n(name);
    const auto s = attention::parseStrategy(n);
    ASSERT_TRUE(s) << n;
    EXPECT_EQ(attention::toString(*s), name);
    EXPECT_TRUE(protocol::parseRequest(searchLine(n))) << n;
    const Config c = parseConfig("sim:\n  scene: s.yaml\nsearch:\n  strategy: " + n + "\n", "test.yaml", ".");
    EXPECT_EQ(c.search.strategy, n);
  }
  EXPECT_EQ(attention::strategyList(), "B0T0K0, B1T0K0, B1T1K0, B1T1K1, B1T1K1D");
}

TEST(StrategyNames, AnUnknownNameIsRefusedWithTheList) {
  const auto r = protocol::parseRequest(searchLine("B2T2K2"));
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find(attention::strategyList()), std::string::npos) << r.error().message;
}

}  // namespace
}  // namespace saccade::daemon
