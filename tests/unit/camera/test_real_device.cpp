// The real kernel: streams a few frames from the first V4L2 capture device, where one exists.
// Skips (exit 77) with the reason on machines without a camera, as CI and build hosts are.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <glob.h>
#include <linux/videodev2.h>

#include "camera/v4l2_camera.h"

namespace saccade::camera {
namespace {

using namespace std::chrono_literals;

std::vector<std::string> videoNodes() {
  std::vector<std::string> out;
  glob_t g{};
  if (glob("/dev/video*", 0, nullptr, &g) == 0) {
    for (std::size_t i = 0; i < g.gl_pathc; ++i) out.emplace_back(g.gl_pathv[i]);
  }
  globfree(&g);
  return out;
}

TEST(RealDevice, StreamsFromTheFirstCaptureDevice) {
  const auto nodes = videoNodes();
  if (nodes.empty()) GTEST_SKIP() << "no /dev/video* on this machine: no V4L2 camera to test";
  Syscalls& sys = linuxSyscalls();
  for (const auto& node : nodes) {
    const int fd = sys.open(node, O_RDWR | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) continue;
    v4l2_capability cap{};
    bool capture = false;
    bool mjpeg = false;
    if (sys.ioctl(fd, VIDIOC_QUERYCAP, &cap) == 0) {
      const std::uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
      capture = (caps & V4L2_CAP_VIDEO_CAPTURE) && (caps & V4L2_CAP_STREAMING);
      for (std::uint32_t i = 0; capture; ++i) {
        v4l2_fmtdesc d{};
        d.index = i;
        d.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        if (sys.ioctl(fd, VIDIOC_ENUM_FMT, &d) < 0) break;
        mjpeg = mjpeg || d.pixelformat == V4L2_PIX_FMT_MJPEG;
      }
    }
    sys.close(fd);
    if (!capture) continue;

    CameraConfig cfg;
    cfg.name = "real";
    cfg.device = node;
    cfg.format = mjpeg ? PixelFormat::Mjpeg : PixelFormat::Yuyv;
    V4L2Camera cam(cfg);
    const int rc = cam.open();
    if (rc == -EBUSY || rc == -EACCES) GTEST_SKIP() << node << " is not usable here: " << cam.lastError();
    ASSERT_EQ(rc, 0) << cam.lastError();
    ASSERT_EQ(cam.start(), 0) << cam.lastError();
    Frame f;
    for (int i = 0; i < 5; ++i) {
      ASSERT_EQ(cam.grab(f, 3s), GrabResult::Ok) << cam.lastError();
      EXPECT_EQ(f.image.cols, static_cast<int>(cam.negotiated().width));
    }
    cam.close();
    return;
  }
  GTEST_SKIP() << "no V4L2 capture device among " << nodes.size() << " /dev/video* nodes";
}

}  // namespace
}  // namespace saccade::camera
