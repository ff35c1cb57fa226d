// Text from outside (file names, request fields, bytes from a device) made safe to print on a
// terminal or write as one journal line: C0 controls, DEL, C1 controls, Unicode format characters
// (general category Cf: the bidirectional controls such as U+202E, zero-width characters, tag
// characters), the line and paragraph separators and bytes that are not UTF-8 become visible
// escapes (\n, \t, \r, \xNN, \u0085, \u202e, \U000e0041); everything else is kept as it is.
// A newline in a file name can no longer forge a log line, nor an escape sequence reach the
// terminal of someone reading `saccadectl watch` (issue 18). Pure, thread-safe.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace saccade {

// Unicode format characters (Cf, Unicode 15) and U+2028/U+2029: they reorder or hide what a
// terminal shows ("rtl\u202egnp.exe" reads "rtlexe.png", issue 27).
constexpr bool isFormatCharacter(std::uint32_t cp) {
  return cp == 0x00ad || (cp >= 0x0600 && cp <= 0x0605) || cp == 0x061c || cp == 0x06dd || cp == 0x070f ||
         (cp >= 0x0890 && cp <= 0x0891) || cp == 0x08e2 || cp == 0x180e || (cp >= 0x200b && cp <= 0x200f) ||
         (cp >= 0x2028 && cp <= 0x202e) || (cp >= 0x2060 && cp <= 0x2064) || (cp >= 0x2066 && cp <= 0x206f) ||
         cp == 0xfeff || (cp >= 0xfff9 && cp <= 0xfffb) || cp == 0x110bd || cp == 0x110cd ||
         (cp >= 0x13430 && cp <= 0x1343f) || (cp >= 0x1bca0 && cp <= 0x1bca3) || (cp >= 0x1d173 && cp <= 0x1d17a) ||
         cp == 0xe0001 || (cp >= 0xe0020 && cp <= 0xe007f);
}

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
    if ((cp >= 0x80 && cp <= 0x9f) || (cp <= 0xffff && isFormatCharacter(cp)))
      hex("\\u", cp, 4);
    else if (isFormatCharacter(cp))
      hex("\\U", cp, 8);
    else
      out.append(s.data() + i, len);
    i += len;
  }
  return out;
}

}  // namespace saccade
