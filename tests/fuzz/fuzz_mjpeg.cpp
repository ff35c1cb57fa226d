// libFuzzer target: MJPEG frames as a UVC camera sends them (drivers/camera/mjpeg_decoder.h),
// decoded into a preallocated BGR image of the negotiated size. The first byte picks the size and
// strictness; the rest is the frame. One decoder lives across inputs, as in a grabbing thread, so
// state left behind by a bad frame shows up on the next.
#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <string>

#include <opencv2/core/mat.hpp>

#include "camera/mjpeg_decoder.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static saccade::camera::MjpegDecoder decoder;
  if (size < 1) return 0;
  static const int kSizes[4][2] = {{64, 48}, {16, 16}, {48, 64}, {320, 240}};
  const int* wh = kSizes[data[0] & 3];
  const bool strict = (data[0] & 4) == 0;
  cv::Mat bgr(wh[1], wh[0], CV_8UC3);
  const std::uint8_t* before = bgr.data;
  std::string error;
  const int rc = decoder.decode(data + 1, size - 1, bgr, strict, error);
  if (rc != 0 && (rc != -EBADMSG || error.empty())) __builtin_trap();  // -EBADMSG and a reason
  if (bgr.data != before || bgr.cols != wh[0] || bgr.rows != wh[1]) __builtin_trap();  // no realloc
  return 0;
}
