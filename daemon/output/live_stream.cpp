// The live stream: the encoder thread and the hand-offs (live_stream.h).
#include "output/live_stream.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "control/protocol.h"
#include "runtime/workers.h"

namespace saccade::daemon {

using nlohmann::json;

std::string base64(const unsigned char* data, std::size_t n) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((n + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 3 <= n; i += 3) {
    const unsigned v = (unsigned{data[i]} << 16) | (unsigned{data[i + 1]} << 8) | data[i + 2];
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  if (const std::size_t rest = n - i; rest > 0) {
    unsigned v = unsigned{data[i]} << 16;
    if (rest == 2) v |= unsigned{data[i + 1]} << 8;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += rest == 2 ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

bool LiveStream::due(Clock::time_point now) {
  if (subscribers() <= 0 || now < next_) return false;
  next_ =
      now + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / protocol::kMaxLiveRateHz));
  return true;
}

void LiveStream::offer(LiveFrame f) {
  {
    MutexLock lock(mutex_);
    if (pending_) replaced_.fetch_add(1, std::memory_order_relaxed);
    pending_ = std::move(f);
  }
  changed_.notify_one();
}

std::shared_ptr<const LiveLine> LiveStream::latest() const {
  MutexLock lock(mutex_);
  return latest_;
}

void LiveStream::run(Worker& w) {
  while (!w.stopping()) {
    w.beat();
    std::optional<LiveFrame> f;
    {
      MutexLock lock(mutex_);
      if (!pending_) changed_.wait_for(lock.native(), std::chrono::milliseconds(100));
      if (!pending_) continue;
      f = std::move(pending_);
      pending_.reset();
    }
    auto line = std::make_shared<LiveLine>();
    line->seq = ++seq_;
    if (!encoder_) continue;
    std::string body = encoder_(*f).dump(-1, ' ', false, json::error_handler_t::replace);
    // The object's opening brace goes: the server writes "v", "live" and "dropped" before it.
    line->body = body.size() > 2 ? body.substr(1) : "}";
    line->body += '\n';
    {
      MutexLock lock(mutex_);
      latest_ = std::move(line);
    }
    encoded_.fetch_add(1, std::memory_order_relaxed);
    if (wake_server_) wake_server_();
  }
}

}  // namespace saccade::daemon
