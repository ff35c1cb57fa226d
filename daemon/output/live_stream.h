// The live stream (docs/live-view.md): what a viewer such as saccade-foxglove shows of a running
// search, at a bounded rate, without files. Three threads meet here:
// - the controller offers a raw frame (images and the search's state, copied on its thread) at
//   most every 1 / protocol::kMaxLiveRateHz s, and only while someone subscribes; offering never
//   waits: a frame the encoder has not taken yet is replaced;
// - the `live` thread (threads.h) draws the maps in false colour, encodes every image as JPEG
//   (base64 in the JSON line) and publishes the line;
// - the control server sends the latest line to each subscriber at its own rate, and drops it for
//   a subscriber that has not taken the previous one yet (ControlServer::drainLive).
// Thread-safe as described on each member.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "common/mutex.h"

namespace saccade::daemon {

class Worker;

// One raw frame, as the controller saw the search (images are the engine's own copies).
struct LiveFrame {
  std::int64_t stamp_ns = 0;  // CLOCK_REALTIME when taken
  cv::Mat wide;               // the last left wide image (BGR or grey), may be empty
  cv::Mat saliency;           // the current view's saliency map (CV_32F), may be empty
  cv::Mat object_map;         // its object map (0..255, CV_32F), may be empty
  cv::Mat tele;               // the last telephoto frame, may be empty
  // state, detail, ptu {pan, tilt}, search progress, weights {names, values}, candidates,
  // fixations (this view's), detections (with position), telephoto {fixation, verdict, quad}.
  nlohmann::json meta = nlohmann::json::object();
};

// One encoded frame: the JSON line's fields after "live" and "dropped" (see encodeLive()).
struct LiveLine {
  std::uint64_t seq = 0;
  std::string body;  // `"stamp_ns":...,...}\n`: the rest of the object and the newline
};

// The JSON of a raw frame, images as {"width","height","format":"jpeg","data":base64}; the maps
// in false colour at the wide image's size (640 x 480 without one), the telephoto downscaled to
// at most 640 pixels wide (its quad with it). Pure. Defined with the search engine
// (live_encode.cpp).
nlohmann::json encodeLive(const LiveFrame& f, int jpeg_quality = 80);
// Base64 (RFC 4648, with padding). Pure.
std::string base64(const unsigned char* data, std::size_t n);

class LiveStream {
 public:
  using Clock = std::chrono::steady_clock;
  using Encoder = std::function<nlohmann::json(const LiveFrame&)>;
  // encoder: encodeLive where the search engine is built in (liveEncoder(), engine_factory.h);
  // null where it is not (no frame is ever offered then).
  LiveStream(Encoder encoder, std::function<void()> wake_server)
      : encoder_(std::move(encoder)), wake_server_(std::move(wake_server)) {}

  // Control thread: how many connections subscribe now.
  void setSubscribers(int n) { subscribers_.store(n, std::memory_order_relaxed); }
  int subscribers() const { return subscribers_.load(std::memory_order_relaxed); }

  // Controller thread: true when a frame is wanted now (someone subscribes and the last offer is
  // at least 1 / kMaxLiveRateHz old); then offer() one. Never waits.
  bool due(Clock::time_point now);
  void offer(LiveFrame f);

  // The live thread's body: encodes what was offered, until w.stopping().
  void run(Worker& w);

  // Control thread: the latest encoded line (null before the first).
  std::shared_ptr<const LiveLine> latest() const;

  std::uint64_t encoded() const { return encoded_.load(std::memory_order_relaxed); }
  // Raw frames replaced before the encoder took them (the encoder is slower than the rate).
  std::uint64_t replaced() const { return replaced_.load(std::memory_order_relaxed); }

 private:
  Encoder encoder_;
  std::function<void()> wake_server_;
  std::atomic<int> subscribers_{0};
  Clock::time_point next_{};  // controller thread
  mutable saccade::Mutex mutex_;
  std::condition_variable changed_;
  std::optional<LiveFrame> pending_ SACCADE_GUARDED_BY(mutex_);
  std::shared_ptr<const LiveLine> latest_ SACCADE_GUARDED_BY(mutex_);
  std::uint64_t seq_ = 0;  // live thread
  std::atomic<std::uint64_t> encoded_{0};
  std::atomic<std::uint64_t> replaced_{0};
};

}  // namespace saccade::daemon
