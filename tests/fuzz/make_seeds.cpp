// Writes the small images of tests/fuzz/data/ and the MJPEG seeds of tests/fuzz/corpus/fuzz_mjpeg/.
// One-off: g++ -std=c++20 make_seeds.cpp $(pkg-config --cflags --libs opencv4) -o make_seeds
//          ./make_seeds tests/fuzz
#include <fstream>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

static cv::Mat pattern(int w, int h, int seed) {
  cv::Mat m(h, w, CV_8UC3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      m.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uchar>((x * 8 + seed) & 255), static_cast<uchar>((y * 8) & 255),
                                        static_cast<uchar>(((x ^ y) * 16 + seed * 3) & 255));
  cv::circle(m, {w / 2, h / 2}, std::min(w, h) / 3, {20, 200, 240}, -1);
  return m;
}

static void put(const std::string& path, uchar head, const std::vector<uchar>& jpeg) {
  std::ofstream out(path, std::ios::binary);
  out.put(static_cast<char>(head));
  out.write(reinterpret_cast<const char*>(jpeg.data()), static_cast<std::streamsize>(jpeg.size()));
}

int main(int argc, char** argv) {
  const std::string dir = argc > 1 ? argv[1] : ".";
  cv::imwrite(dir + "/data/plate.png", pattern(16, 12, 1));
  cv::imwrite(dir + "/data/sample.png", pattern(12, 12, 2));
  cv::imwrite(dir + "/data/pano.png", pattern(64, 32, 3));
  cv::imwrite(dir + "/data/wall.jpg", pattern(32, 24, 4));
  const std::string c = dir + "/corpus/fuzz_mjpeg/";
  std::vector<uchar> j;
  // The first byte of a seed picks the expected size (bits 0-1: 64x48, 16x16, 48x64, 320x240)
  // and strictness (bit 2 set: lenient).
  cv::imencode(".jpg", pattern(64, 48, 5), j, {cv::IMWRITE_JPEG_QUALITY, 80});
  put(c + "q80_64x48", 0, j);
  put(c + "q80_64x48_lenient_truncated", 4, std::vector<uchar>(j.begin(), j.begin() + static_cast<long>(j.size() / 2)));
  cv::imencode(".jpg", pattern(16, 16, 6), j, {cv::IMWRITE_JPEG_QUALITY, 30});
  put(c + "q30_16x16", 1, j);
  cv::imencode(".jpg", pattern(48, 64, 7), j, {cv::IMWRITE_JPEG_PROGRESSIVE, 1});
  put(c + "progressive_48x64", 2, j);
  cv::Mat grey;
  cv::cvtColor(pattern(64, 48, 8), grey, cv::COLOR_BGR2GRAY);
  cv::imencode(".jpg", grey, j);
  put(c + "grey_64x48", 0, j);
  cv::imencode(".jpg", pattern(64, 48, 9), j, {cv::IMWRITE_JPEG_RST_INTERVAL, 1});
  put(c + "restart_64x48", 0, j);
  cv::imencode(".jpg", pattern(32, 24, 10), j);
  put(c + "wrong_size_32x24", 0, j);
  // UVC MJPEG: no Huffman tables (DHT segments removed; the decoder must use the standard ones).
  cv::imencode(".jpg", pattern(64, 48, 11), j, {cv::IMWRITE_JPEG_OPTIMIZE, 0});
  std::vector<uchar> nodht;
  for (size_t i = 0; i < j.size();) {
    if (i + 3 < j.size() && j[i] == 0xFF && j[i + 1] == 0xC4) {
      i += 2 + (static_cast<size_t>(j[i + 2]) << 8 | j[i + 3]);
      continue;
    }
    if (i + 1 < j.size() && j[i] == 0xFF && j[i + 1] == 0xDA) {
      nodht.insert(nodht.end(), j.begin() + static_cast<long>(i), j.end());
      break;
    }
    nodht.push_back(j[i++]);
  }
  put(c + "uvc_no_dht_64x48", 0, nodht);
  return 0;
}
