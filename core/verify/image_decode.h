// Sample images decoded from memory under an allow-list of formats (issue 27): the format is told
// from the first bytes, the dimensions are read from the header here, and a sample larger than the
// pixel limit is refused before any decoder runs. Only formats whose OpenCV decoder reads from a
// memory buffer are allowed (PNG, JPEG, BMP, PBM/PGM/PPM), so no decoder writes a temporary file
// (OpenCV's Radiance HDR decoder, for one, copies a buffer into /tmp first). Thread-safe.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include <opencv2/core.hpp>

#include "common/result.h"

namespace saccade::verify {

struct ImageHeader {
  std::string format;  // "PNG", "JPEG", "BMP", "PNM"
  std::int64_t width = 0;
  std::int64_t height = 0;
};

// The default pixel limit (verify.max_sample_pixels): 40 MP, 120 MB decoded.
inline constexpr std::int64_t kDefaultMaxSamplePixels = 40'000'000;

// The formats a sample may have, for messages and docs.
inline constexpr const char* kAllowedImageFormats = "PNG, JPEG, BMP, PBM/PGM/PPM";

// The format and dimensions from the first bytes, or why not: an unknown or refused format (named
// where known, e.g. Radiance HDR, TIFF, WebP), a truncated header, zero dimensions.
Result<ImageHeader, std::string> readImageHeader(std::span<const unsigned char> bytes);

// Decodes bytes as a colour image (CV_8UC3) after readImageHeader() and the check that
// width x height is at most max_pixels (<= 0: no limit); the error says which limit was passed.
Result<cv::Mat, std::string> decodeImage(std::span<const unsigned char> bytes, std::int64_t max_pixels);

// Reads path, a regular file of at most max_bytes (symbolic links followed), and decodes it as
// decodeImage() does.
Result<cv::Mat, std::string> readImageFile(const std::string& path, std::int64_t max_pixels,
                                           std::uintmax_t max_bytes = std::uintmax_t{256} << 20);

}  // namespace saccade::verify
