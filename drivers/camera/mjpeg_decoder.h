// Decodes one MJPEG frame (a baseline JPEG, possibly without Huffman tables, as UVC cameras send
// it) into a preallocated BGR image with libturbojpeg. Thread-bound: one decoder per thread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include <opencv2/core/mat.hpp>

namespace saccade::camera {

class MjpegDecoder {
 public:
  MjpegDecoder();
  ~MjpegDecoder();
  MjpegDecoder(const MjpegDecoder&) = delete;
  MjpegDecoder& operator=(const MjpegDecoder&) = delete;

  // Decodes bytes into bgr, which must already be CV_8UC3 of the expected size (the camera's
  // negotiated one): a JPEG of another size is an error, not a reallocation. strict rejects
  // frames libjpeg only warns about (truncated data). 0, or -EBADMSG with error saying why.
  int decode(const std::uint8_t* bytes, std::size_t size, cv::Mat& bgr, bool strict, std::string& error);

 private:
  int decodeOnce(const std::uint8_t* bytes, std::size_t size, cv::Mat& bgr, bool strict, std::string& error);
  void* handle_ = nullptr;  // tjhandle
};

}  // namespace saccade::camera
