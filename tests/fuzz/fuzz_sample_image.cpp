// libFuzzer target: a sample image as a client sends it (core/verify/image_decode.h): the header
// read under the allow-list, the pixel limit checked before decoding (issue 27). Traps when a
// refusal comes without a reason, when an image is decoded though its header declares more pixels
// than the limit, or when the decoded size differs from what the header declared.
#include <cstddef>
#include <cstdint>
#include <span>

#include <opencv2/core.hpp>

#include "verify/image_decode.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  constexpr std::int64_t kLimit = 1 << 16;  // 256 x 256: decoding stays fast
  const std::span<const unsigned char> bytes(data, size);
  const auto header = saccade::verify::readImageHeader(bytes);
  const auto img = saccade::verify::decodeImage(bytes, kLimit);
  if (!img) {
    if (img.error().empty()) __builtin_trap();
    return 0;
  }
  if (!header || header->width * header->height > kLimit) __builtin_trap();  // decoded past the check
  if (img->cols != header->width || img->rows != header->height || img->type() != CV_8UC3) __builtin_trap();
  return 0;
}
