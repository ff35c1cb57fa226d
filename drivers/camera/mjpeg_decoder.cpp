#include "camera/mjpeg_decoder.h"

#include <turbojpeg.h>

#include <cerrno>

namespace saccade::camera {

MjpegDecoder::MjpegDecoder() : handle_(tjInitDecompress()) {}

MjpegDecoder::~MjpegDecoder() {
  if (handle_) tjDestroy(handle_);
}

int MjpegDecoder::decode(const std::uint8_t* bytes, std::size_t size, cv::Mat& bgr, bool strict,
                         std::string& error) {
  const int rc = decodeOnce(bytes, size, bgr, strict, error);
  if (rc < 0 && handle_) {
    // turbojpeg 2.1 can keep state from a failed decode (a later good frame then fails with
    // "Bogus DQT index"); a fresh handle after each error costs microseconds, only on errors.
    tjDestroy(handle_);
    handle_ = tjInitDecompress();
  }
  return rc;
}

int MjpegDecoder::decodeOnce(const std::uint8_t* bytes, std::size_t size, cv::Mat& bgr, bool strict,
                             std::string& error) {
  if (!handle_) {
    error = "MJPEG: tjInitDecompress failed";
    return -ENOMEM;
  }
  // SOI marker; anything else is not a JPEG at all (a stale or garbage buffer).
  if (size < 4 || bytes[0] != 0xFF || bytes[1] != 0xD8) {
    error = "MJPEG: no JPEG start marker in " + std::to_string(size) + " bytes";
    return -EBADMSG;
  }
  if (bgr.type() != CV_8UC3 || bgr.empty()) {
    error = "MJPEG: destination is not a preallocated BGR image";
    return -EINVAL;
  }
  int w = 0, h = 0, subsamp = 0, colorspace = 0;
  // turbojpeg takes a non-const buffer in 2.1 but does not write it.
  auto* src = const_cast<unsigned char*>(bytes);
  const auto len = static_cast<unsigned long>(size);
  if (tjDecompressHeader3(handle_, src, len, &w, &h, &subsamp, &colorspace) != 0) {
    error = std::string("MJPEG header: ") + tjGetErrorStr2(handle_);
    return -EBADMSG;
  }
  if (w != bgr.cols || h != bgr.rows) {
    error = "MJPEG: frame is " + std::to_string(w) + "x" + std::to_string(h) + ", expected " +
            std::to_string(bgr.cols) + "x" + std::to_string(bgr.rows);
    return -EBADMSG;
  }
  const int flags = strict ? TJFLAG_STOPONWARNING : 0;
  if (tjDecompress2(handle_, src, len, bgr.data, w, static_cast<int>(bgr.step[0]), h, TJPF_BGR, flags) != 0) {
    // Without strict, a warning (TJERR_WARNING) still produced a whole image.
    if (!strict && tjGetErrorCode(handle_) == TJERR_WARNING) return 0;
    error = std::string("MJPEG: ") + tjGetErrorStr2(handle_);
    return -EBADMSG;
  }
  return 0;
}

}  // namespace saccade::camera
