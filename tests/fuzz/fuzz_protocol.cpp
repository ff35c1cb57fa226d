// libFuzzer target: one control-protocol request line (daemon/control/protocol.h), as the control server
// handles it: parse and validate, classify, and format the reply the client would get.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "control/protocol.h"

namespace proto = saccade::daemon::protocol;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view line(reinterpret_cast<const char*>(data), size);
  auto parsed = proto::parseRequest(line);
  std::string reply;
  if (parsed) {
    const proto::Request& r = parsed.value();
    // Accepted requests are shallow: copying and printing them cannot exhaust the stack.
    const auto depth = [](const auto& self, const proto::json& j) -> int {
      int d = 0;
      if (j.is_structured())
        for (const auto& e : j) d = std::max(d, self(self, e));
      return d + (j.is_structured() ? 1 : 0);
    };
    if (depth(depth, r.body) > proto::kMaxDepth + 1) __builtin_trap();
    (void)proto::isMutating(r.cmd, r.body);
    (void)proto::toString(r.cmd);
    reply = proto::okReply(r.id, r.body);
  } else {
    const proto::Error& e = parsed.error();
    if (e.message.empty()) __builtin_trap();  // every refusal says why
    reply = proto::errorReply(e.id, e.code, e.message);
  }
  // A reply is exactly one line: the client reads up to the newline.
  if (reply.empty() || reply.back() != '\n' || reply.find('\n') != reply.size() - 1) __builtin_trap();
  return 0;
}
