// The bag's messages as live channels (replay.h).
#include "replay.h"

#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

namespace saccade::foxglove {

namespace {

constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

std::string base64(const std::vector<unsigned char>& in) {
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 3 <= in.size(); i += 3) {
    const unsigned v = (unsigned{in[i]} << 16) | (unsigned{in[i + 1]} << 8) | in[i + 2];
    for (int s = 18; s >= 0; s -= 6) out += kAlphabet[(v >> s) & 63];
  }
  if (const std::size_t rest = in.size() - i; rest > 0) {
    unsigned v = unsigned{in[i]} << 16;
    if (rest == 2) v |= unsigned{in[i + 1]} << 8;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += rest == 2 ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

Message jpegMessage(const bag::Message& m, Channel c, const char* frame, std::int64_t ns) {
  const int channels = m.encoding == "mono8" ? 1 : 3;
  if (m.width <= 0 || m.height <= 0 || m.step < static_cast<std::size_t>(m.width * channels) ||
      m.data.size() < m.step * static_cast<std::size_t>(m.height))
    return {};
  const cv::Mat img(m.height, m.width, channels == 1 ? CV_8UC1 : CV_8UC3, const_cast<std::uint8_t*>(m.data.data()),
                    m.step);
  std::vector<unsigned char> jpeg;
  if (!cv::imencode(".jpg", img, jpeg, {cv::IMWRITE_JPEG_QUALITY, 80})) return {};
  const json payload = {{"timestamp", stamp(ns)}, {"frame_id", frame}, {"data", base64(jpeg)}, {"format", "jpeg"}};
  return Message{c, ns, payload.dump()};
}

}  // namespace

bool replayWants(const std::string& topic) {
  return topic == "/wide/left/image_raw" || topic == "/tele/image_raw" || topic == "/ptu/joint_states" ||
         topic == "/saccade/events";
}

std::vector<Message> replayMessages(const bag::Message& m, std::int64_t ns) {
  std::vector<Message> out;
  if (m.topic == "/wide/left/image_raw") {
    if (auto msg = jpegMessage(m, kWideImage, "wide_left", ns); msg.channel) out.push_back(std::move(msg));
  } else if (m.topic == "/tele/image_raw") {
    if (auto msg = jpegMessage(m, kTeleImage, "telephoto", ns); msg.channel) out.push_back(std::move(msg));
  } else if (m.topic == "/ptu/joint_states") {
    json deg = json::array();
    for (double p : m.position) deg.push_back(p * 180.0 / M_PI);
    out.push_back(Message{kJointState, ns,
                          json{{"timestamp", stamp(ns)},
                               {"name", m.names},
                               {"position", m.position},
                               {"position_deg", deg},
                               {"state", "replay"}}
                              .dump()});
  } else if (m.topic == "/saccade/events") {
    json e = json::parse(m.text, nullptr, false);
    if (!e.is_object()) return out;
    e["timestamp"] = stamp(ns);
    out.push_back(Message{kEvents, ns, e.dump(-1, ' ', false, json::error_handler_t::replace)});
    if (e.value("event", "") == "state")
      out.push_back(Message{
          kSearchState, ns,
          json{{"timestamp", stamp(ns)}, {"state", e.value("state", "")}, {"detail", e.value("detail", "")}}.dump(
              -1, ' ', false, json::error_handler_t::replace)});
  }
  return out;
}

}  // namespace saccade::foxglove
