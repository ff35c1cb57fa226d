// saccade-foxglove's channels (docs/live-view.md): the topics it advertises, their JSON schemas,
// and the translation of saccaded's live stream (`live` frames and events, docs/protocol.md) into
// messages of those schemas. Pure: no I/O, no threads.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace saccade::foxglove {

using nlohmann::json;

enum Channel : std::uint32_t {
  kWideImage = 1,
  kWideAnnotations,
  kSaliencyImage,
  kObjectMapImage,
  kTeleImage,
  kTeleAnnotations,
  kJointState,
  kTransforms,
  kDetections,
  kSearchState,
  kWeights,
  kEvents,
  kViewerStats,
};

struct ChannelInfo {
  std::uint32_t id;
  std::string topic;
  std::string schema_name;
  json schema;  // JSON Schema (sent as text, schemaEncoding jsonschema)
};

// Every channel, in id order.
const std::vector<ChannelInfo>& channels();
const ChannelInfo* findChannel(std::uint32_t id);
// The `advertise` operation naming every channel.
json advertise();

// One message for one channel; json is the payload (JSON encoding).
struct Message {
  std::uint32_t channel = 0;
  std::int64_t stamp_ns = 0;
  std::string json;
};

// Turns saccaded's lines into messages. Remembers what it needs to send a channel only on change
// (the weights after each Kalman update, the detections when one is added).
class Translator {
 public:
  // A parsed line from the control socket: a `live` frame ({"live": N, ...}) or an event
  // ({"event": ...}); replies and anything else give nothing. now_ns: the time for an event.
  std::vector<Message> translate(const json& line, std::int64_t now_ns);

  std::uint64_t frames() const { return frames_; }
  std::uint64_t daemonDropped() const { return daemon_dropped_; }

 private:
  void liveFrame(const json& f, std::vector<Message>& out);
  json weights_;
  std::size_t detections_ = 0;
  std::string state_;
  std::uint64_t frames_ = 0;
  std::uint64_t daemon_dropped_ = 0;
};

// The {sec, nsec} of a time in nanoseconds.
json stamp(std::int64_t ns);

}  // namespace saccade::foxglove
