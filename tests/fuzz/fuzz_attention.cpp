// libFuzzer target: the "attention:" configuration section (core/attention/config.h). Errors come
// back as a Result with a message; nothing may throw, crash or hang.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "attention/config.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto r = saccade::attention::parseAttentionParamsText(text);
  if (!r && r.error().empty()) __builtin_trap();  // every refusal names what was wrong
  if (r && r.value().validate()) __builtin_trap();  // the header promises a validated result
  return 0;
}
