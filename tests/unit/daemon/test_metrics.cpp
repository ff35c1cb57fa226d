// The Prometheus exposition of the daemon's status (daemon/output/metrics.h): valid text, the counters
// and device counters under their names, and the textfile replaced atomically.
#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include <sys/stat.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/counters.h"
#include "output/metrics.h"
#include "prom_check.h"

namespace saccade::daemon::metrics {
namespace {

using nlohmann::json;
using saccade::test::parseProm;

json statusWithoutFaultTotals(std::uint64_t frames) {
  Counters c;
  c.frames_grabbed = frames;
  c.ptu_moves = 3;
  c.faults_reported = 2;
  return {
      {"state", "searching"},
      {"uptime_s", 12.5},
      {"counters", c.toJson()},
      {"search",
       {{"request", {{"count", 4}}},
        {"machine_state", "Verifying"},
        {"view", 2},
        {"fixations", 7},
        {"found", 2},
        {"sift_runs", 30},
        {"recombinations", 1},
        {"views_searched", 1},
        {"modeled_time_s", 9.25},
        {"elapsed_s", 3.5},
        {"faults", {{"injected", {{"camera_frozen", 1}}}, {"reported", {{"camera_frozen", 1}, {"ptu_timeout", 1}}}}},
        {"event_hop_ms", {{"p50", 0.2}, {"p99", 1.5}, {"max", 3.0}, {"events", 40}}}}},
      {"devices",
       {{"ptu",
         {{"driver", "sim"},
          {"state", "active"},
          {"pan", -12.5},
          {"tilt", 3.0},
          {"counters", {{"moves", 7}, {"timeouts", 1}, {"link_errors", 0}}},
          {"last_fault", nullptr}}},
        {"cameras",
         {{"driver", "v4l2"},
          {"wide",
           {{"left", {{"frames", 100}, {"dropped", 1}}},
            {"left_state", "streaming"},
            {"right", {{"frames", 99}}},
            {"right_state", "streaming"},
            {"pairs", 98},
            {"max_skew_ms", 4.0}}},
          {"tele", {{"frames", 50}, {"state", "streaming"}}}}},
        {"base", {{"driver", "sim"}, {"heading", 90.0}}}}},
      {"record",
       {{"active", true},
        {"file", "/tmp/a.bag"},
        {"messages", 120},
        {"bytes", 5000000},
        {"dropped", 2},
        {"error", nullptr},
        {"auto", false},
        {"dropped_total", 5}}},
      {"threads", {{"grab", {{"heartbeat_age_ms", 12}}}, {"ptu", {{"heartbeat_age_ms", 3}}}}}};
}

// With faults by kind since start (status.faults): more than the current search's (search.faults).
json sampleStatus(std::uint64_t frames) {
  json st = statusWithoutFaultTotals(frames);
  st["faults"] = {{"injected", {{"camera_frozen", 1}}}, {"reported", {{"camera_frozen", 1}, {"ptu_timeout", 3}}}};
  return st;
}

TEST(MetricsTest, StatusBecomesValidExpositionText) {
  const std::string text = fromStatus(sampleStatus(42));
  const auto p = parseProm(text);
  ASSERT_EQ(p.error, "") << text;
  EXPECT_EQ(p.value("saccade_frames_grabbed_total"), 42) << text;
  EXPECT_EQ(p.types.at("saccade_frames_grabbed_total"), "counter");
  EXPECT_EQ(p.value("saccade_ptu_moves_total"), 3) << text;  // the daemon's counter of moves sent
  EXPECT_EQ(p.value("saccade_faults_reported_total"), 2);
  EXPECT_EQ(p.value("saccade_state{state=\"searching\"}"), 1);
  EXPECT_EQ(p.value("saccade_search_fixations"), 7);
  EXPECT_EQ(p.types.at("saccade_search_fixations"), "gauge");
  EXPECT_EQ(p.value("saccade_search_modeled_seconds"), 9.25);
  EXPECT_EQ(p.value("saccade_faults_reported_by_kind_total{kind=\"ptu_timeout\"}"), 3);  // since start
  EXPECT_EQ(p.value("saccade_faults_injected_by_kind_total{kind=\"camera_frozen\"}"), 1);
  EXPECT_EQ(p.value("saccade_ptu_driver_timeouts_total{driver=\"sim\"}"), 1) << text;
  EXPECT_EQ(p.value("saccade_ptu_state{driver=\"sim\",state=\"active\"}"), 1);
  EXPECT_EQ(p.value("saccade_ptu_pan_degrees"), -12.5);
  EXPECT_EQ(p.value("saccade_camera_frames_total{camera=\"left\"}"), 100) << text;
  EXPECT_EQ(p.value("saccade_camera_frames_total{camera=\"tele\"}"), 50);
  EXPECT_EQ(p.value("saccade_camera_pairs_total{camera=\"wide\"}"), 98);
  EXPECT_EQ(p.value("saccade_camera_max_skew_seconds{camera=\"wide\"}"), 0.004);
  EXPECT_EQ(p.value("saccade_camera_state{camera=\"left\",state=\"streaming\"}"), 1);
  EXPECT_EQ(p.value("saccade_event_hop_seconds{quantile=\"p99\"}"), 0.0015);
  EXPECT_EQ(p.value("saccade_thread_heartbeat_age_seconds{thread=\"grab\"}"), 0.012);
  EXPECT_EQ(p.value("saccade_record_active"), 1) << text;
  EXPECT_EQ(p.value("saccade_record_messages"), 120);
  EXPECT_EQ(p.value("saccade_record_bytes"), 5000000);
  EXPECT_EQ(p.value("saccade_record_dropped_total"), 5);
  EXPECT_EQ(p.types.at("saccade_record_dropped_total"), "counter");
  // Every HELP is followed by its TYPE, and each counter's family once.
  EXPECT_NE(text.find("# HELP saccade_frames_grabbed_total Wide stereo pairs grabbed.\n"
                      "# TYPE saccade_frames_grabbed_total counter\n"),
            std::string::npos)
      << text;
}

TEST(MetricsTest, NamesAndLabelValuesAreChecked) {
  EXPECT_TRUE(validMetricName("saccade_frames_grabbed_total"));
  EXPECT_TRUE(validMetricName("a:b_c9"));
  EXPECT_FALSE(validMetricName("9lives"));
  EXPECT_FALSE(validMetricName("has-dash"));
  EXPECT_FALSE(validMetricName(""));
  EXPECT_TRUE(validLabelName("kind"));
  EXPECT_FALSE(validLabelName("a:b"));
  EXPECT_EQ(escapeLabel("a\"b\\c\nd"), "a\\\"b\\\\c\\nd");
  // A state with odd characters stays one valid line.
  json st = sampleStatus(1);
  st["state"] = "odd \"state\"\nwith a newline\\";
  const auto p = parseProm(fromStatus(st));
  EXPECT_EQ(p.error, "");
  EXPECT_EQ(p.value("saccade_state{state=\"odd \\\"state\\\"\\nwith a newline\\\\\"}"), 1);
  // Nothing but the keys of an idle daemon without an engine.
  const auto idle = parseProm(fromStatus({{"state", "idle"}, {"uptime_s", 1}, {"counters", Counters().toJson()}}));
  EXPECT_EQ(idle.error, "");
  EXPECT_EQ(idle.value("saccade_frames_grabbed_total"), 0);
  EXPECT_EQ(fromStatus(json()), "");
}

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(MetricsTest, TextfileIsReplacedAtomically) {
  char tmpl[] = "/tmp/saccade-metrics-XXXXXX";
  ASSERT_NE(::mkdtemp(tmpl), nullptr);
  const std::string dir = tmpl;
  const std::string path = dir + "/saccade.prom";
  const std::string a = fromStatus(sampleStatus(1));
  const std::string b = fromStatus(sampleStatus(2)) + std::string(64 * 1024, '#') + "\n";  // long enough to tear
  ASSERT_EQ(writeTextfile(path, a), "");
  EXPECT_EQ(slurp(path), a);
  struct stat st1 {};
  ASSERT_EQ(::stat(path.c_str(), &st1), 0);
  EXPECT_EQ(st1.st_mode & 0777, 0644u);
  ASSERT_EQ(writeTextfile(path, b), "");
  struct stat st2 {};
  ASSERT_EQ(::stat(path.c_str(), &st2), 0);
  EXPECT_NE(st1.st_ino, st2.st_ino) << "replaced by a rename, not rewritten in place";
  // A reader never sees a file that is neither version.
  std::atomic<bool> stop{false};
  std::atomic<int> torn{0}, reads{0};
  std::thread reader([&] {
    while (!stop.load()) {
      const std::string s = slurp(path);
      if (s != a && s != b) ++torn;
      ++reads;
    }
  });
  for (int i = 0; i < 300; ++i) ASSERT_EQ(writeTextfile(path, i % 2 ? a : b), "");
  stop = true;
  reader.join();
  EXPECT_EQ(torn.load(), 0) << "of " << reads.load() << " reads";
  EXPECT_GT(reads.load(), 0);
  // No temporary file is left, and none ends in .prom (node_exporter would read it).
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    ++files;
    EXPECT_EQ(e.path().filename(), "saccade.prom");
  }
  EXPECT_EQ(files, 1);
  // A folder that is not there: an error naming the file, nothing thrown.
  const std::string err = writeTextfile(dir + "/missing/saccade.prom", a);
  EXPECT_NE(err.find("missing"), std::string::npos) << err;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace saccade::daemon::metrics
