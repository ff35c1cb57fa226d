#include "verify/image_decode.h"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string_view>
#include <vector>

#include <opencv2/imgcodecs.hpp>

namespace saccade::verify {

namespace {

using Bytes = std::span<const unsigned char>;
using HeaderResult = Result<ImageHeader, std::string>;

bool startsWith(Bytes b, std::string_view magic) {
  return b.size() >= magic.size() && std::memcmp(b.data(), magic.data(), magic.size()) == 0;
}

std::uint32_t be32(Bytes b, std::size_t at) {
  return (std::uint32_t{b[at]} << 24) | (std::uint32_t{b[at + 1]} << 16) | (std::uint32_t{b[at + 2]} << 8) |
         std::uint32_t{b[at + 3]};
}
std::uint32_t be16(Bytes b, std::size_t at) { return (std::uint32_t{b[at]} << 8) | std::uint32_t{b[at + 1]}; }
std::uint32_t le32(Bytes b, std::size_t at) {
  return std::uint32_t{b[at]} | (std::uint32_t{b[at + 1]} << 8) | (std::uint32_t{b[at + 2]} << 16) |
         (std::uint32_t{b[at + 3]} << 24);
}
std::uint32_t le16(Bytes b, std::size_t at) { return std::uint32_t{b[at]} | (std::uint32_t{b[at + 1]} << 8); }

HeaderResult fail(std::string why) { return HeaderResult::failure(std::move(why)); }

// Formats OpenCV could decode but a sample may not have, by their first bytes.
std::optional<std::string> refusedFormat(Bytes b) {
  if (startsWith(b, "#?RADIANCE") || startsWith(b, "#?RGBE")) return "Radiance HDR";
  if (startsWith(b, std::string_view("II*\0", 4)) || startsWith(b, std::string_view("MM\0*", 4))) return "TIFF";
  if (b.size() >= 12 && startsWith(b, "RIFF") && std::memcmp(b.data() + 8, "WEBP", 4) == 0) return "WebP";
  if (startsWith(b, "\x76\x2f\x31\x01")) return "OpenEXR";
  if (startsWith(b, "GIF8")) return "GIF";
  if (startsWith(b, "\x59\xa6\x6a\x95")) return "Sun raster";
  if (startsWith(b, std::string_view("\0\0\0\x0cjP  ", 8)) || startsWith(b, "\xff\x4f\xff\x51")) return "JPEG 2000";
  if (startsWith(b, "PF") || startsWith(b, "Pf")) return "PFM";
  if (startsWith(b, "P7")) return "PAM";
  return std::nullopt;
}

HeaderResult pngHeader(Bytes b) {
  // Signature (8), then the IHDR chunk: length (4), "IHDR", width (4), height (4).
  if (b.size() < 24 || std::memcmp(b.data() + 12, "IHDR", 4) != 0) return fail("PNG header truncated (no IHDR)");
  return ImageHeader{"PNG", be32(b, 16), be32(b, 20)};
}

HeaderResult jpegHeader(Bytes b) {
  // Markers after SOI up to the first frame header (SOF0..SOF15 but DHT C4, JPG C8, DAC CC).
  std::size_t at = 2;
  while (at < b.size()) {
    if (b[at] != 0xFF) return fail("JPEG header damaged (no marker where one belongs)");
    while (at < b.size() && b[at] == 0xFF) ++at;  // fill bytes
    if (at >= b.size()) break;
    const unsigned m = b[at++];
    if (m == 0x01 || (m >= 0xD0 && m <= 0xD8)) continue;  // no length
    if (m == 0xD9 || m == 0xDA) return fail("JPEG without a frame header before its scan");
    if (at + 2 > b.size()) break;
    const std::uint32_t len = be16(b, at);
    if (len < 2) return fail("JPEG header damaged (segment length below 2)");
    if (m >= 0xC0 && m <= 0xCF && m != 0xC4 && m != 0xC8 && m != 0xCC) {
      if (at + 7 > b.size()) break;
      return ImageHeader{"JPEG", be16(b, at + 5), be16(b, at + 3)};
    }
    at += len;
  }
  return fail("JPEG header truncated (no frame header)");
}

HeaderResult bmpHeader(Bytes b) {
  // File header (14), then the DIB header: its size (4); the OS/2 core header has 16-bit sides.
  if (b.size() < 26) return fail("BMP header truncated");
  const std::uint32_t dib = le32(b, 14);
  if (dib == 12) return ImageHeader{"BMP", le16(b, 18), le16(b, 20)};
  if (dib < 16) return fail("BMP header damaged (DIB header of " + std::to_string(dib) + " bytes)");
  const auto w = static_cast<std::int32_t>(le32(b, 18));
  const auto h = static_cast<std::int32_t>(le32(b, 22));  // negative: rows top-down
  return ImageHeader{"BMP", w, h < 0 ? -static_cast<std::int64_t>(h) : h};
}

HeaderResult pnmHeader(Bytes b) {
  // "P1".."P6", then width and height as decimal numbers between blanks and # comments, read as
  // OpenCV's decoder reads them: the byte after a number's last digit ends it and is consumed
  // whatever it is ("2#x\n3" is 2 x 3 there, not a comment).
  std::size_t at = 2;
  const std::size_t end = std::min<std::size_t>(b.size(), 64 * 1024);
  const auto damaged = [] { return fail("PBM/PGM/PPM header damaged or truncated"); };
  std::int64_t v[2] = {0, 0};
  for (std::int64_t& out : v) {
    if (at >= end) return damaged();
    int code = b[at++];
    while (!std::isdigit(code)) {
      if (code == '#') {
        do {
          if (at >= end) return damaged();
          code = b[at++];
        } while (code != '\n' && code != '\r');
        if (at >= end) return damaged();
        code = b[at++];
      } else if (std::isspace(code)) {
        while (std::isspace(code)) {
          if (at >= end) return damaged();
          code = b[at++];
        }
      } else {
        return damaged();
      }
    }
    int digits = 0;
    do {
      if (++digits > 10) return fail("PBM/PGM/PPM header declares a side of more than 10 digits");
      out = out * 10 + (code - '0');
      if (at >= end) return damaged();
      code = b[at++];
    } while (std::isdigit(code));
  }
  return ImageHeader{"PNM", v[0], v[1]};
}

}  // namespace

Result<ImageHeader, std::string> readImageHeader(Bytes bytes) {
  if (bytes.empty()) return fail("empty file");
  if (auto refused = refusedFormat(bytes))
    return fail("format " + *refused + " is not allowed for a sample (allowed: " + kAllowedImageFormats + ")");
  HeaderResult h = fail("");
  if (startsWith(bytes, "\x89PNG\r\n\x1a\n"))
    h = pngHeader(bytes);
  else if (startsWith(bytes, "\xff\xd8\xff"))
    h = jpegHeader(bytes);
  else if (startsWith(bytes, "BM"))
    h = bmpHeader(bytes);
  else if (bytes.size() >= 2 && bytes[0] == 'P' && bytes[1] >= '1' && bytes[1] <= '6')
    h = pnmHeader(bytes);
  else
    return fail(std::string("not an image of an allowed format (") + kAllowedImageFormats + ")");
  if (h && (h->width <= 0 || h->height <= 0))
    return fail(h->format + " header declares " + std::to_string(h->width) + " x " + std::to_string(h->height) +
                " pixels");
  return h;
}

Result<cv::Mat, std::string> decodeImage(Bytes bytes, std::int64_t max_pixels) {
  using R = Result<cv::Mat, std::string>;
  const auto header = readImageHeader(bytes);
  if (!header) return R::failure(header.error());
  const std::int64_t pixels = header->width * header->height;
  if (max_pixels > 0 && pixels > max_pixels)
    return R::failure(header->format + " of " + std::to_string(header->width) + " x " + std::to_string(header->height) +
                      " = " + std::to_string(pixels) + " pixels, more than the " + std::to_string(max_pixels) +
                      " allowed (verify.max_sample_pixels)");
  cv::Mat img;
  try {
    const cv::Mat buf(1, static_cast<int>(bytes.size()), CV_8U, const_cast<unsigned char*>(bytes.data()));
    img = cv::imdecode(buf, cv::IMREAD_COLOR);
  } catch (const cv::Exception& e) {
    return R::failure("cannot decode the " + header->format + " image: " + e.what());
  }
  if (img.empty()) return R::failure("cannot decode the " + header->format + " image (damaged or truncated)");
  return img;
}

Result<cv::Mat, std::string> readImageFile(const std::string& path, std::int64_t max_pixels, std::uintmax_t max_bytes) {
  using R = Result<cv::Mat, std::string>;
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);  // a FIFO is never opened
  if (ec) return R::failure(path + ": " + ec.message());
  if (!fs::is_regular_file(st)) return R::failure(path + ": not a regular file");
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) return R::failure(path + ": " + ec.message());
  if (size > max_bytes) return R::failure(path + ": larger than " + std::to_string(max_bytes) + " bytes");
  std::ifstream in(path, std::ios::binary);
  if (!in) return R::failure(path + ": cannot open");
  std::vector<unsigned char> bytes(static_cast<std::size_t>(size));
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  bytes.resize(static_cast<std::size_t>(in.gcount()));
  auto img = decodeImage(bytes, max_pixels);
  if (!img) return R::failure(path + ": " + img.error());
  return img;
}

}  // namespace saccade::verify
