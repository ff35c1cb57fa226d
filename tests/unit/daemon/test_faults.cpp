// FaultInjector (the faults: section's schedule and seeded draws) and FaultReporter (the one
// way both engines report a fault: event fields, journal line, counters).
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "engine/counters.h"
#include "engine/faults.h"
#include "engine/search_engine.h"

namespace saccade::daemon {
namespace {

std::vector<int> firings(FaultInjector& inj, FaultKind k, int opportunities) {
  std::vector<int> fired;
  for (int i = 1; i <= opportunities; ++i)
    if (inj.fire(k)) fired.push_back(i);
  return fired;
}

TEST(FaultInjector, ScheduledOpportunitiesFireWithTheirCount) {
  FaultsConfig c;
  c[FaultKind::PtuRefused].at = {2, 7};
  c[FaultKind::PtuRefused].count = 2;
  FaultInjector inj(c);
  EXPECT_EQ(firings(inj, FaultKind::PtuRefused, 10), (std::vector<int>{2, 3, 7, 8}));
  EXPECT_EQ(inj.injected(FaultKind::PtuRefused), 4u);
  // Other kinds were given nothing: they never fire and count nothing.
  EXPECT_TRUE(firings(inj, FaultKind::CameraFrozen, 10).empty());
  EXPECT_EQ(inj.injectedTotal(), 4u);
}

TEST(FaultInjector, NothingConfiguredNeverFires) {
  FaultInjector inj(FaultsConfig{});
  for (int k = 0; k < kNumFaultKinds; ++k) EXPECT_TRUE(firings(inj, static_cast<FaultKind>(k), 1000).empty()) << k;
  EXPECT_EQ(inj.injectedTotal(), 0u);
}

TEST(FaultInjector, DrawsAreSeededAndEachKindHasItsOwn) {
  FaultsConfig c;
  c.seed = 42;
  c[FaultKind::CameraDisconnect].probability = 0.1;
  c[FaultKind::VerifierThrows].probability = 0.1;
  FaultInjector a(c), b(c);
  const auto fa = firings(a, FaultKind::CameraDisconnect, 2000);
  // Same seed, same firings, even with another kind drawing in between on b.
  std::vector<int> fb;
  for (int i = 1; i <= 2000; ++i) {
    b.fire(FaultKind::VerifierThrows);
    if (b.fire(FaultKind::CameraDisconnect)) fb.push_back(i);
  }
  EXPECT_EQ(fa, fb);
  // About the configured rate (binomial: 200 +- 13.4 sd; 6 sd either way).
  EXPECT_GT(fa.size(), 120u);
  EXPECT_LT(fa.size(), 280u);
  c.seed = 43;
  FaultInjector other(c);
  EXPECT_NE(firings(other, FaultKind::CameraDisconnect, 2000), fa);
}

struct Captured {
  std::string kind, line;
  nlohmann::json fields;
};

TEST(FaultReporter, EveryReportIsAnEventALineAndACounter) {
  Counters counters;
  FaultReporter reporter(counters);
  std::vector<Captured> seen;
  EngineSink sink;
  sink.event = [&](const std::string& kind, const nlohmann::json& fields, const std::string& line) {
    seen.push_back({kind, line, fields});
  };
  reporter.report(sink, {"ptu", "ptu_refused", "drive refused the move; re-sending", "retry"});
  reporter.report(sink, {"ptu", "ptu_refused", "drive refused the move; 1 retries spent", "fault"});
  reporter.report(sink, {"verifier", "verify_timeout", "over 1 s", "skip"});
  reporter.report(sink, {"cameras", "camera_error", "grab failed (no search running)", "ignored"});
  ASSERT_EQ(seen.size(), 4u);
  EXPECT_EQ(seen[1].kind, "fault");
  EXPECT_EQ(seen[1].fields, (nlohmann::json{{"device", "ptu"},
                                            {"fault", "ptu_refused"},
                                            {"action", "fault"},
                                            {"detail", "drive refused the move; 1 retries spent"}}));
  EXPECT_EQ(seen[1].line, "fault: ptu: drive refused the move; 1 retries spent [fault]");
  EXPECT_EQ(seen[3].line, "fault: cameras: grab failed (no search running) [ignored]");
  // Only the report that ended a search is fatal; ignored, retried and skipped ones are not.
  EXPECT_EQ(counters.faults_reported.load(), 4u);
  EXPECT_EQ(counters.faults_fatal.load(), 1u);
  EXPECT_EQ(counters.faults_injected.load(), 0u);
  EXPECT_EQ(reporter.reported(),
            (std::map<std::string, std::uint64_t>{{"camera_error", 1}, {"ptu_refused", 2}, {"verify_timeout", 1}}));
}

}  // namespace
}  // namespace saccade::daemon
