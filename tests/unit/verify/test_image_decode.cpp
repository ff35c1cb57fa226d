// Samples decoded from memory under an allow-list (issue 27): the header's dimensions are read
// before any decoder runs, a format whose decoder needs a temporary file is refused, and a
// decompression bomb is refused in microseconds instead of 20 s and 3 GB.
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "verify/image_decode.h"

namespace saccade::verify {
namespace {

using Bytes = std::vector<unsigned char>;

Bytes bytesOf(const std::string& s) { return Bytes(s.begin(), s.end()); }

void be32(Bytes& b, std::uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) b.push_back(static_cast<unsigned char>(v >> s));
}

// A PNG signature and IHDR declaring w x h, then a few bytes of a broken IDAT.
Bytes pngDeclaring(std::uint32_t w, std::uint32_t h) {
  Bytes b = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  be32(b, 13);
  for (char c : std::string("IHDR")) b.push_back(static_cast<unsigned char>(c));
  be32(b, w);
  be32(b, h);
  for (unsigned char c : {8, 2, 0, 0, 0}) b.push_back(c);  // 8-bit RGB
  be32(b, 0);                                              // CRC (not checked here)
  b.resize(b.size() + 64, 0);
  return b;
}

Bytes encoded(const std::string& ext, const cv::Mat& img) {
  Bytes out;
  EXPECT_TRUE(cv::imencode(ext, img, out)) << ext;
  return out;
}

cv::Mat pattern(int w, int h) {
  cv::Mat m(h, w, CV_8UC3);
  cv::randu(m, 0, 255);
  return m;
}

TEST(ImageDecode, ReadsTheDimensionsOfEveryAllowedFormatFromItsHeader) {
  const cv::Mat img = pattern(37, 23);
  for (const auto& [ext, format] : std::vector<std::pair<std::string, std::string>>{
           {".png", "PNG"}, {".jpg", "JPEG"}, {".bmp", "BMP"}, {".ppm", "PNM"}, {".pgm", "PNM"}, {".pbm", "PNM"}}) {
    cv::Mat grey;
    cv::cvtColor(img, grey, cv::COLOR_BGR2GRAY);
    const Bytes b = encoded(ext, ext == ".pgm" || ext == ".pbm" ? grey : img);
    const auto h = readImageHeader(b);
    ASSERT_TRUE(h) << ext << ": " << h.error();
    EXPECT_EQ(h->format, format) << ext;
    EXPECT_EQ(h->width, 37) << ext;
    EXPECT_EQ(h->height, 23) << ext;
    const auto d = decodeImage(b, 10000);
    ASSERT_TRUE(d) << ext << ": " << d.error();
    EXPECT_EQ(d->size(), cv::Size(37, 23)) << ext;
    EXPECT_EQ(d->type(), CV_8UC3) << ext;
  }
  // PNM comments between the numbers.
  const auto c = readImageHeader(bytesOf("P6\n# made by hand\n 5 # wide\n7\n255\n"));
  ASSERT_TRUE(c) << c.error();
  EXPECT_EQ(c->width, 5);
  EXPECT_EQ(c->height, 7);
  // The byte after a number ends it, whatever it is, as in OpenCV's reader: "2#" is 2, and what
  // follows is no comment (fuzz_sample_image found the header saying 2 x 255 for a 2 x 2 image).
  const std::string odd = std::string("P6\n# c\n2# 2\n255\n") + std::string(12, '\x10');
  const auto o = readImageHeader(bytesOf(odd));
  ASSERT_TRUE(o) << o.error();
  EXPECT_EQ(o->width, 2);
  EXPECT_EQ(o->height, 2);
  const auto od = decodeImage(bytesOf(odd), 4);
  ASSERT_TRUE(od) << od.error();
  EXPECT_EQ(od->size(), cv::Size(2, 2));
}

TEST(ImageDecode, RefusesADecompressionBombBeforeDecoding) {
  // 32000 x 32000 took 21.6 s and 3.1 GB of RSS in the daemon.
  const Bytes bomb = pngDeclaring(32000, 32000);
  const auto t0 = std::chrono::steady_clock::now();
  const auto d = decodeImage(bomb, 40'000'000);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_FALSE(d);
  EXPECT_NE(d.error().find("32000 x 32000"), std::string::npos) << d.error();
  EXPECT_NE(d.error().find("40000000 allowed (verify.max_sample_pixels)"), std::string::npos) << d.error();
  EXPECT_LT(ms, 50.0);
  // At the limit it is let through to the decoder, which says this one is damaged.
  const auto small = decodeImage(pngDeclaring(100, 100), 10000);
  ASSERT_FALSE(small);
  EXPECT_NE(small.error().find("cannot decode the PNG image"), std::string::npos) << small.error();
  // A JPEG, a BMP and a PNM are measured the same way.
  const cv::Mat img = pattern(200, 100);
  for (const char* ext : {".jpg", ".bmp", ".ppm"}) {
    const auto r = decodeImage(encoded(ext, img), 19999);
    ASSERT_FALSE(r) << ext;
    EXPECT_NE(r.error().find("200 x 100 = 20000 pixels"), std::string::npos) << r.error();
  }
}

TEST(ImageDecode, RefusesFormatsOutsideTheAllowList) {
  // OpenCV's HDR decoder copies the buffer into /tmp first and leaked the file and a descriptor.
  const std::string big_header = "#?RADIANCE\n" + std::string(100000, 'A') + "\n\n-Y 2 +X 2\n";
  for (const auto& [bytes, name] :
       std::vector<std::pair<std::string, std::string>>{{big_header, "Radiance HDR"},
                                                        {"#?RGBE\n", "Radiance HDR"},
                                                        {std::string("II*\0\x08\0\0\0", 8), "TIFF"},
                                                        {std::string("MM\0*\0\0\0\x08", 8), "TIFF"},
                                                        {std::string("RIFF\x10\0\0\0WEBPVP8 ", 16), "WebP"},
                                                        {"\x76\x2f\x31\x01\x02\0\0\0", "OpenEXR"},
                                                        {"GIF89a\x01\0\x01\0", "GIF"},
                                                        {"PF\n2 2\n-1\n", "PFM"},
                                                        {"P7\nWIDTH 2\n", "PAM"}}) {
    const auto d = decodeImage(bytesOf(bytes), 0);
    ASSERT_FALSE(d) << name;
    EXPECT_NE(d.error().find("format " + name + " is not allowed"), std::string::npos) << d.error();
    EXPECT_NE(d.error().find("PNG, JPEG, BMP, PBM/PGM/PPM"), std::string::npos) << d.error();
  }
  const auto text = decodeImage(bytesOf("hello, world\n"), 0);
  ASSERT_FALSE(text);
  EXPECT_NE(text.error().find("not an image of an allowed format"), std::string::npos) << text.error();
  EXPECT_FALSE(decodeImage(Bytes{}, 0));
}

TEST(ImageDecode, RefusesTruncatedOrEmptyHeaders) {
  for (const std::string& b : {std::string("\x89PNG\r\n\x1a\n\0\0", 10), std::string("\xff\xd8\xff\xe0\0\x10JFIF", 10),
                               std::string("\xff\xd8\xff\xda\0\x02", 6), std::string("BM\0\0", 4),
                               std::string("P6\n12"), std::string("P5 x")}) {
    const auto h = readImageHeader(bytesOf(b));
    EXPECT_FALSE(h) << "accepted " << b.size() << " bytes";
  }
  const auto zero = readImageHeader(pngDeclaring(0, 5));
  ASSERT_FALSE(zero);
  EXPECT_NE(zero.error().find("0 x 5"), std::string::npos) << zero.error();
  const auto huge_side = readImageHeader(bytesOf("P6 99999999999 1 255\n"));
  ASSERT_FALSE(huge_side);
}

TEST(ImageDecode, ReadImageFileRefusesWhatIsNoRegularFile) {
  const auto dev = readImageFile("/dev/zero", 0);
  ASSERT_FALSE(dev);
  EXPECT_NE(dev.error().find("not a regular file"), std::string::npos) << dev.error();
  const auto dir = readImageFile("/", 0);
  ASSERT_FALSE(dir);
  EXPECT_NE(dir.error().find("not a regular file"), std::string::npos) << dir.error();
  const auto ok = readImageFile(std::string(SACCADE_DATA_DIR) + "/box.png", kDefaultMaxSamplePixels);
  ASSERT_TRUE(ok) << ok.error();
  const auto too_big = readImageFile(std::string(SACCADE_DATA_DIR) + "/box.png", 0, 100);
  ASSERT_FALSE(too_big);
  EXPECT_NE(too_big.error().find("larger than 100 bytes"), std::string::npos) << too_big.error();
}

}  // namespace
}  // namespace saccade::verify
