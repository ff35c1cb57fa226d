// encodeLive (live_stream.h): a raw live frame as the stream's JSON, images as JPEG. Built with
// the search engine (it draws with pictures.h).
#include <cmath>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "output/live_stream.h"
#include "output/pictures.h"

namespace saccade::daemon {

using nlohmann::json;

namespace {

// A JPEG of img as the stream's image object; null when img is empty or cannot be encoded.
json jpegImage(const cv::Mat& img, int quality) {
  if (img.empty()) return nullptr;
  std::vector<unsigned char> jpeg;
  try {
    if (!cv::imencode(".jpg", img, jpeg, {cv::IMWRITE_JPEG_QUALITY, quality})) return nullptr;
  } catch (const cv::Exception&) {
    return nullptr;
  }
  return {{"width", img.cols}, {"height", img.rows}, {"format", "jpeg"}, {"data", base64(jpeg.data(), jpeg.size())}};
}

constexpr int kMaxTeleWidth = 640;

}  // namespace

json encodeLive(const LiveFrame& f, int jpeg_quality) {
  json j = f.meta;
  j["stamp_ns"] = f.stamp_ns;
  const cv::Size size = f.wide.empty() ? cv::Size(640, 480) : f.wide.size();
  json images = json::object();
  images["wide_left"] = jpegImage(f.wide, jpeg_quality);
  images["saliency"] = jpegImage(pictures::mapPicture(f.saliency, size, "saliency"), jpeg_quality);
  images["object_map"] = jpegImage(pictures::mapPicture(f.object_map, size, "object map (0..255)"), jpeg_quality);
  cv::Mat tele = f.tele;
  double scale = 1;
  if (!tele.empty() && tele.cols > kMaxTeleWidth) {
    scale = static_cast<double>(kMaxTeleWidth) / tele.cols;
    cv::resize(f.tele, tele, cv::Size(), scale, scale, cv::INTER_AREA);
  }
  images["telephoto"] = jpegImage(tele, jpeg_quality);
  // The verified outline in the pixels of the image sent.
  if (j.contains("telephoto") && j["telephoto"].contains("quad") && scale != 1) {
    for (auto& p : j["telephoto"]["quad"]) {
      p[0] = p[0].get<double>() * scale;
      p[1] = p[1].get<double>() * scale;
    }
  }
  j["images"] = std::move(images);
  return j;
}

}  // namespace saccade::daemon
