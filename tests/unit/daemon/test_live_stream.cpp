// The live stream's pieces (daemon/output/live_stream.h, `live` in protocol.h): base64, the request's
// validation, the controller -> live thread -> server hand-off, and the encoding of a frame.
#include <atomic>
#include <chrono>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "control/protocol.h"
#include "engine_factory.h"
#include "output/live_stream.h"
#include "runtime/workers.h"

namespace saccade::daemon {
namespace {

using nlohmann::json;

std::string b64(const std::string& s) { return base64(reinterpret_cast<const unsigned char*>(s.data()), s.size()); }

TEST(LiveStream, Base64IsRfc4648) {
  EXPECT_EQ(b64(""), "");
  EXPECT_EQ(b64("f"), "Zg==");
  EXPECT_EQ(b64("fo"), "Zm8=");
  EXPECT_EQ(b64("foo"), "Zm9v");
  EXPECT_EQ(b64("foobar"), "Zm9vYmFy");
  EXPECT_EQ(b64(std::string("\xff\xd8\xff", 3)), "/9j/");
}

TEST(LiveStream, RequestIsValidatedAndNeedsTheGroup) {
  auto ok = protocol::parseRequest(R"({"v":1,"cmd":"live","rate_hz":2.5})");
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok.value().cmd, protocol::Command::Live);
  EXPECT_TRUE(protocol::isMutating(protocol::Command::Live, ok.value().body));
  EXPECT_TRUE(protocol::parseRequest(R"({"v":1,"cmd":"live"})"));
  for (const char* bad : {R"({"v":1,"cmd":"live","rate_hz":0})", R"({"v":1,"cmd":"live","rate_hz":10.5})",
                          R"({"v":1,"cmd":"live","rate_hz":"fast"})", R"({"v":1,"cmd":"live","every":1})"}) {
    auto r = protocol::parseRequest(bad);
    ASSERT_FALSE(r) << bad;
    EXPECT_EQ(r.error().code, protocol::ErrorCode::BadRequest) << bad;
  }
}

TEST(LiveStream, DueOnlyWithSubscribersAndAtMostTenASecond) {
  LiveStream live(nullptr, nullptr);
  const auto t0 = LiveStream::Clock::now();
  EXPECT_FALSE(live.due(t0));
  live.setSubscribers(2);
  EXPECT_TRUE(live.due(t0));
  EXPECT_FALSE(live.due(t0 + std::chrono::milliseconds(50)));
  EXPECT_TRUE(live.due(t0 + std::chrono::milliseconds(101)));
}

TEST(LiveStream, TheEncoderTakesTheLatestOfferAndWakesTheServer) {
  std::atomic<int> wakes{0};
  LiveStream live(
      [](const LiveFrame& f) {
        return json{{"mark", f.meta.value("mark", 0)}, {"stamp_ns", f.stamp_ns}};
      },
      [&] { ++wakes; });
  LiveFrame a, b;
  a.meta["mark"] = 1;
  b.meta["mark"] = 2;
  b.stamp_ns = 42;
  live.offer(std::move(a));
  live.offer(std::move(b));  // the encoder has not run: the first is replaced, never waited for
  EXPECT_EQ(live.replaced(), 1u);
  EXPECT_EQ(live.latest(), nullptr);
  std::atomic<bool> stop{false};
  Worker w("live", stop);
  std::thread t([&] { live.run(w); });
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (!live.latest() && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  stop = true;
  t.join();
  const auto line = live.latest();
  ASSERT_NE(line, nullptr);
  EXPECT_EQ(line->seq, 1u);
  EXPECT_EQ(live.encoded(), 1u);
  EXPECT_GE(wakes.load(), 1);
  ASSERT_EQ(line->body.back(), '\n');
  const json j = json::parse("{\"v\":1,\"live\":1,\"dropped\":0," + line->body);
  EXPECT_EQ(j["mark"], 2);
  EXPECT_EQ(j["stamp_ns"], 42);
}

TEST(LiveStream, EncodesImagesAsJpegAndScalesTheTelephotoOutline) {
  const auto encode = liveEncoder();
  if (!encode) GTEST_SKIP() << "no search engine in this build";
  LiveFrame f;
  f.wide = cv::Mat(480, 640, CV_8UC3, cv::Scalar(10, 200, 30));
  f.tele = cv::Mat(960, 1280, CV_8UC3, cv::Scalar(90, 90, 90));
  f.saliency = cv::Mat(30, 40, CV_32F, cv::Scalar(0.5));
  f.saliency.at<float>(3, 4) = 2;
  f.meta["telephoto"] = {{"fixation", 1}, {"quad", {{100, 200}, {300, 200}, {300, 400}, {100, 400}}}};
  const json j = encode(f);
  ASSERT_TRUE(j["images"]["wide_left"].is_object());
  EXPECT_EQ(j["images"]["wide_left"]["width"], 640);
  EXPECT_EQ(j["images"]["wide_left"]["height"], 480);
  EXPECT_EQ(j["images"]["wide_left"]["data"].get<std::string>().substr(0, 4), "/9j/");  // FF D8 FF
  EXPECT_EQ(j["images"]["saliency"]["width"], 640);                                     // at the wide image's size
  EXPECT_TRUE(j["images"]["object_map"].is_null());                                     // not there yet
  EXPECT_EQ(j["images"]["telephoto"]["width"], 640);
  EXPECT_EQ(j["images"]["telephoto"]["height"], 480);
  EXPECT_DOUBLE_EQ(j["telephoto"]["quad"][2][0].get<double>(), 150.0);
  EXPECT_DOUBLE_EQ(j["telephoto"]["quad"][2][1].get<double>(), 200.0);
}

}  // namespace
}  // namespace saccade::daemon
