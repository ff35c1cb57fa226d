// saccade-foxglove's pure parts (tools/saccade-foxglove): the message data frame, the channels it
// advertises, and the translation of the daemon's live frames.
#include <cmath>

#include <gtest/gtest.h>

#include "channels.h"
#include "server.h"

namespace saccade::foxglove {
namespace {

TEST(Foxglove, MessageDataFrameIsOpcodeSubscriptionTimestampPayload) {
  const std::string f = messageData(0x01020304u, 0x1122334455667788ull, "{}");
  ASSERT_EQ(f.size(), 15u);
  EXPECT_EQ(static_cast<unsigned char>(f[0]), 0x01);
  EXPECT_EQ(static_cast<unsigned char>(f[1]), 0x04);  // little-endian
  EXPECT_EQ(static_cast<unsigned char>(f[4]), 0x01);
  EXPECT_EQ(static_cast<unsigned char>(f[5]), 0x88);
  EXPECT_EQ(static_cast<unsigned char>(f[12]), 0x11);
  EXPECT_EQ(f.substr(13), "{}");
}

TEST(Foxglove, AdvertisesEveryChannelWithAJsonSchema) {
  const json a = advertise();
  EXPECT_EQ(a["op"], "advertise");
  ASSERT_EQ(a["channels"].size(), channels().size());
  for (const auto& c : a["channels"]) {
    EXPECT_EQ(c["encoding"], "json");
    EXPECT_EQ(c["schemaEncoding"], "jsonschema");
    const json s = json::parse(c["schema"].get<std::string>());
    EXPECT_EQ(s["title"], c["schemaName"]);
    EXPECT_EQ(s["type"], "object");
  }
  EXPECT_EQ(findChannel(kWideImage)->schema_name, "foxglove.CompressedImage");
  EXPECT_EQ(findChannel(kDetections)->schema_name, "foxglove.SceneUpdate");
  EXPECT_EQ(findChannel(999), nullptr);
}

std::vector<Message> of(const std::vector<Message>& all, Channel c) {
  std::vector<Message> out;
  for (const auto& m : all)
    if (m.channel == c) out.push_back(m);
  return out;
}

TEST(Foxglove, TranslatesALiveFrame) {
  json weights = {{"names", {"CM-I", "CM-C"}}, {"values", {1.5, 1.5}}};
  json frame = {
      {"v", 1},
      {"live", 7},
      {"dropped", 2},
      {"stamp_ns", 3'000'000'007ll},
      {"state", "searching"},
      {"ptu", {{"pan", 90.0}, {"tilt", -45.0}}},
      {"search", {{"count", 4}, {"found", 1}, {"end_reason", "none"}}},
      {"weights", weights},
      {"candidates", {{{"band", 1}, {"rank", 1}, {"box", {10, 20, 30, 40}}}}},
      {"detections", {{{"target", 1}, {"fixation", 3}, {"position", {{"x", 2.0}, {"y", -1.0}, {"z", 0.5}}}}}},
      {"images", {{"wide_left", {{"width", 640}, {"height", 480}, {"data", "/9j/"}}}, {"telephoto", nullptr}}}};
  Translator t;
  auto out = t.translate(frame, 0);
  ASSERT_EQ(of(out, kWideImage).size(), 1u);
  const json img = json::parse(of(out, kWideImage)[0].json);
  EXPECT_EQ(img["data"], "/9j/");
  EXPECT_EQ(img["format"], "jpeg");
  EXPECT_EQ(img["timestamp"]["sec"], 3);
  EXPECT_EQ(img["timestamp"]["nsec"], 7);
  EXPECT_TRUE(of(out, kTeleImage).empty());  // null: nothing to send
  const json joints = json::parse(of(out, kJointState).at(0).json);
  EXPECT_NEAR(joints["position"][0].get<double>(), M_PI / 2, 1e-12);
  EXPECT_NEAR(joints["position"][1].get<double>(), -M_PI / 4, 1e-12);
  const json ann = json::parse(of(out, kWideAnnotations).at(0).json);
  ASSERT_EQ(ann["points"].size(), 1u);
  EXPECT_EQ(ann["points"][0]["type"], 2);  // LINE_LOOP
  EXPECT_EQ(ann["points"][0]["points"][2]["x"], 40.0);
  const json scene = json::parse(of(out, kDetections).at(0).json);
  EXPECT_EQ(scene["entities"][0]["spheres"][0]["pose"]["position"]["x"], 2.0);
  EXPECT_EQ(scene["entities"][0]["frame_id"], "room");
  const json state = json::parse(of(out, kSearchState).at(0).json);
  EXPECT_DOUBLE_EQ(state["progress"].get<double>(), 0.25);
  EXPECT_EQ(state["daemon_dropped"], 2);
  EXPECT_EQ(json::parse(of(out, kWeights).at(0).json)["by_name"]["CM-C"], 1.5);
  // The same weights again: no new message; changed ones: one.
  frame["live"] = 8;
  EXPECT_TRUE(of(t.translate(frame, 0), kWeights).empty());
  frame["weights"]["values"] = {2.0, 1.0};
  EXPECT_EQ(of(t.translate(frame, 0), kWeights).size(), 1u);
  EXPECT_EQ(t.frames(), 3u);
}

TEST(Foxglove, EventsPassAndOtherLinesGiveNothing) {
  Translator t;
  auto out = t.translate(json{{"v", 1}, {"event", "done"}, {"end_reason", "all_found"}}, 5'000'000'000ll);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].channel, kEvents);
  EXPECT_EQ(json::parse(out[0].json)["timestamp"]["sec"], 5);
  EXPECT_TRUE(t.translate(json{{"v", 1}, {"ok", true}}, 0).empty());
  EXPECT_TRUE(t.translate(json::array({1, 2}), 0).empty());
  EXPECT_TRUE(t.translate(json{{"live", "x"}}, 0).empty());
}

}  // namespace
}  // namespace saccade::foxglove
