// The control server's side of the live stream (live_stream.h): `live` subscribes a connection,
// drainLive() hands each subscriber the latest frame at its own rate. A subscriber never holds
// more than one frame in the daemon: while any of its output is still unsent, a new frame is
// dropped for it (counted), never queued, so a slow viewer costs neither memory nor the search.
#include <algorithm>

#include "control/control_server.h"

namespace saccade::daemon {

using protocol::json;

void ControlServer::subscribeLive(Client& c, const protocol::Request& req) {
  const double rate = req.body.value("rate_hz", protocol::kMaxLiveRateHz);
  c.live.on = true;
  c.live.period =
      std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(1.0 / rate));
  c.live.next = {};
  // A subscriber also gets the events (state, fixation, detection, weights, done), as `watch`.
  c.watching = true;
  answer(c, protocol::okReply(req.id, {{"live", true}, {"rate_hz", rate}, {"watching", true}}));
}

void ControlServer::drainLive() {
  if (!live_) return;
  int subscribers = 0;
  for (const auto& [id, c] : clients_) subscribers += c->live.on && !c->dead ? 1 : 0;
  live_->setSubscribers(subscribers);
  if (subscribers == 0) return;
  const auto frame = live_->latest();
  if (!frame) return;
  const auto now = std::chrono::steady_clock::now();
  for (auto& [id, cp] : clients_) {
    Client& c = *cp;
    if (!c.live.on || c.dead || c.live.seq >= frame->seq || now < c.live.next) continue;
    c.live.seq = frame->seq;
    const std::size_t unsent = c.out.size() - c.out_off;
    if (unsent > 0 || frame->body.size() + 64 > static_cast<std::size_t>(config_.max_output_bytes)) {
      ++c.live.dropped;
      bump(counters_.live_frames_dropped);
      continue;
    }
    c.live.next = now + c.live.period;
    ++c.live.sent;
    bump(counters_.live_frames_sent);
    std::string line =
        "{\"v\":1,\"live\":" + std::to_string(frame->seq) + ",\"dropped\":" + std::to_string(c.live.dropped) + ",";
    line += frame->body;
    send(c, line);
  }
}

}  // namespace saccade::daemon
