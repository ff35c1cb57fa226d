// Text from outside (file names, request fields, bytes from a device) made safe to print on a
// terminal or write as one journal line: C0 controls, DEL, C1 controls and bytes that are not
// UTF-8 become visible escapes (\n, \t, \r, \xNN, \u0085); everything else is kept as it is.
// A newline in a file name can no longer forge a log line, nor an escape sequence reach the
// terminal of someone reading `saccadectl watch` (issue 18). Pure, thread-safe.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace saccade {

inline std::string printable(std::string_view s) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  out.reserve(s.size());
  auto hex = [&](const char* prefix, unsigned v, int digits) {
    out += prefix;
    for (int d = digits - 1; d >= 0; --d) out += kHex[(v >> (4 * d)) & 0xfu];
  };
  const auto* p = reinterpret_cast<const std::uint8_t*>(s.data());
  const std::size_t n = s.size();
  for (std::size_t i = 0; i < n;) {
    const std::uint8_t b = p[i];
    if (b < 0x80) {
      if (b == '\n')
        out += "\\n";
      else if (b == '\t')
        out += "\\t";
      else if (b == '\r')
        out += "\\r";
      else if (b < 0x20 || b == 0x7f)
        hex("\\x", b, 2);
      else
        out += static_cast<char>(b);
      ++i;
      continue;
    }
    // The length and first bits of a UTF-8 sequence; anything malformed is shown byte by byte.
    std::size_t len = 0;
    std::uint32_t cp = 0;
    if (b >= 0xc2 && b <= 0xdf)
      len = 2, cp = b & 0x1fu;
    else if (b >= 0xe0 && b <= 0xef)
      len = 3, cp = b & 0x0fu;
    else if (b >= 0xf0 && b <= 0xf4)
      len = 4, cp = b & 0x07u;
    bool ok = len > 0 && i + len <= n;
    for (std::size_t k = 1; ok && k < len; ++k) {
      ok = (p[i + k] & 0xc0u) == 0x80u;
      cp = (cp << 6) | (p[i + k] & 0x3fu);
    }
    // Overlong forms, surrogates and code points past U+10FFFF are not UTF-8.
    ok = ok && !(len == 3 && cp < 0x800) && !(len == 4 && (cp < 0x10000 || cp > 0x10ffff)) &&
         !(cp >= 0xd800 && cp <= 0xdfff);
    if (!ok) {
      hex("\\x", b, 2);
      ++i;
      continue;
    }
    if (cp >= 0x80 && cp <= 0x9f)
      hex("\\u", cp, 4);
    else
      out.append(s.data() + i, len);
    i += len;
  }
  return out;
}

}  // namespace saccade
