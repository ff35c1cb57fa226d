// FakeKernel: a Syscalls implementation that behaves like the kernel under a UVC camera (V4L2
// mmap streaming, vb2 buffer rules, stable by-id links) and injects the faults real cameras
// show. For tests and benchmarks; runs on virtual time (poll advances the clock, so tests are
// fast and deterministic) or real time. Thread-safe (one mutex); fault methods may be called
// from any thread.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include <linux/videodev2.h>

#include <opencv2/core/mat.hpp>

#include "camera/syscalls.h"
#include "common/mutex.h"

namespace saccade::camera::fake {

struct FakeControl {
  std::int32_t minimum = 0, maximum = 0, step = 1, default_value = 0, value = 0;
};

struct FakeDeviceSpec {
  std::string node = "/dev/video0";
  std::string card = "Fake UVC Camera";
  std::vector<std::uint32_t> formats{V4L2_PIX_FMT_MJPEG, V4L2_PIX_FMT_YUYV};
  std::vector<std::pair<std::uint32_t, std::uint32_t>> sizes{{640, 480}, {320, 240}};
  std::vector<double> fps{30, 15};
  std::uint32_t max_buffers = 8;
  std::uint32_t yuyv_row_padding = 0;  // bytesperline = 2 * width + this
  std::int64_t phase_ns = 0;           // frames come at STREAMON + phase + k * period, k >= 1
  std::uint32_t capabilities = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING;
  bool timeperframe = true;
  cv::Mat scene;  // BGR picture the sensor sees (resized to the format); empty: a gradient
  // A moving scene instead: called (under the kernel's lock) for every frame delivered into a
  // buffer, with the frame's exposure time (the buffer's timestamp); it fills a BGR picture of
  // any size, which is resized and encoded as `scene` is. Mock hardware behind the real driver.
  std::function<void(std::int64_t exposure_ns, cv::Mat& bgr)> render;
  int jpeg_quality = 90;
  // UVC-like controls: exposure auto (menu, 3 = aperture priority), absolute exposure, gain,
  // auto gain, auto white balance, white balance temperature. Replace to test other ranges.
  std::map<std::uint32_t, FakeControl> controls = defaultControls();
  static std::map<std::uint32_t, FakeControl> defaultControls();
};

enum class ClockFault {
  None,
  RealtimeValues,  // flagged MONOTONIC, but the values are CLOCK_REALTIME (a driver bug)
  UnknownClock,    // V4L2_BUF_FLAG_TIMESTAMP_UNKNOWN
  Zero,            // flagged MONOTONIC, timestamps all zero
};

class FakeKernel final : public Syscalls {
 public:
  enum class Time { Virtual, Real };
  explicit FakeKernel(Time time = Time::Virtual);
  ~FakeKernel() override;

  void addDevice(FakeDeviceSpec spec);
  // A stable name (/dev/v4l/by-id/...) pointing at a node; it follows the device when replug()
  // renumbers it and disappears while the device is unplugged, as udev does.
  void link(const std::string& stable, const std::string& node);

  // Faults, by the node the device currently has.
  void unplug(const std::string& node);  // open fds answer ENODEV
  void replug(const std::string& node, const std::string& new_node = "");
  int usbReset(const std::string& node);                               // re-enumerates; -ENODEV if unplugged
  void failIo(const std::string& node);                                // DQBUF -> EIO until STREAMOFF
  void errorBuffers(const std::string& node, int n);                   // next n frames: V4L2_BUF_FLAG_ERROR
  void dropFrames(const std::string& node, int n);                     // next n frames lost: sequence jumps
  void truncateFrames(const std::string& node, int n);                 // next n frames: half the bytes
  void oversizeFrames(const std::string& node, int n);                 // next n frames: bytesused > length
  void freeze(const std::string& node, bool survives_reopen = false);  // no frames until reopened
  void clockFault(const std::string& node, ClockFault fault);
  void eagainOnDqbuf(int n);  // next n DQBUF: EAGAIN although poll said readable
  void eintrOnPoll(int n);
  void eintrOnIoctl(int n);
  void advance(std::int64_t ns);  // virtual time only

  // Inspection.
  std::size_t openFds() const;
  std::size_t mappings() const;
  std::size_t allocatedBuffers(const std::string& node) const;
  std::size_t queuedBuffers(const std::string& node) const;  // queued + done (owned by the driver)
  std::uint64_t framesProduced(const std::string& node) const;
  bool streaming(const std::string& node) const;
  std::int32_t controlValue(const std::string& node, std::uint32_t id) const;
  std::uint64_t opens() const;

  // Syscalls.
  int open(const std::string& path, int flags) override;
  int close(int fd) override;
  int ioctl(int fd, unsigned long request, void* arg) override;
  int mmap(int fd, std::size_t length, std::int64_t offset, void** addr) override;
  int munmap(void* addr, std::size_t length) override;
  int poll(struct pollfd* fds, std::size_t nfds, int timeout_ms) override;
  int realPath(const std::string& path, std::string& resolved) override;
  std::int64_t monotonicNs() override;

 private:
  struct Device;
  struct Buffer;
  struct OpenFile {
    Device* dev;
    std::uint64_t generation;
  };
  struct Mapping {
    std::shared_ptr<Buffer> buffer;
    std::size_t length;
  };

  // The private helpers run with mu_ held (the analysis checks it: core/common/mutex.h).
  Device* find(const std::string& node) const SACCADE_REQUIRES(mu_);
  Device* live(int fd, int& err) const SACCADE_REQUIRES(mu_);  // the device of a fresh fd, or null and -errno
  std::int64_t nowLocked() const SACCADE_REQUIRES(mu_);
  void pump(Device& d) SACCADE_REQUIRES(mu_);
  static void encode(Device& d, const cv::Mat& scene);
  short revents(const pollfd& p) SACCADE_REQUIRES(mu_);
  std::int64_t nextFrameAt(const pollfd* fds, std::size_t n) const SACCADE_REQUIRES(mu_);
  int ioctlLocked(int fd, unsigned long request, void* arg) SACCADE_REQUIRES(mu_);
  // ioctlLocked's handlers, one per group of related requests (-errno or 0).
  static int ioctlQueryCap(const Device& d, void* arg);
  static int ioctlEnumFormat(const Device& d, void* arg);
  static int ioctlFormat(Device& d, unsigned long request, void* arg);
  static int ioctlStreamParm(Device& d, unsigned long request, void* arg);
  static int ioctlQueryControl(const Device& d, void* arg);
  static int ioctlControl(Device& d, unsigned long request, void* arg);
  int ioctlRequestBuffers(Device& d, int fd, bool owner_ok, void* arg) SACCADE_REQUIRES(mu_);
  int ioctlBuffer(Device& d, unsigned long request, bool owner_ok, void* arg) SACCADE_REQUIRES(mu_);
  int ioctlStream(Device& d, unsigned long request, bool owner_ok, void* arg) SACCADE_REQUIRES(mu_);
  void releaseBuffers(Device& d) SACCADE_REQUIRES(mu_);
  void resetDevice(Device& d) SACCADE_REQUIRES(mu_);

  mutable saccade::Mutex mu_;
  Time time_ SACCADE_GUARDED_BY(mu_);
  std::int64_t now_ns_ SACCADE_GUARDED_BY(mu_) = 1000LL * 1'000'000'000;  // virtual uptime: 1000 s
  std::vector<std::unique_ptr<Device>> devices_ SACCADE_GUARDED_BY(mu_);
  std::map<std::string, std::string> links_ SACCADE_GUARDED_BY(mu_);
  std::map<int, OpenFile> fds_ SACCADE_GUARDED_BY(mu_);
  std::map<void*, Mapping> mappings_ SACCADE_GUARDED_BY(mu_);
  int next_fd_ SACCADE_GUARDED_BY(mu_) = 1000;
  std::uint64_t opens_ SACCADE_GUARDED_BY(mu_) = 0;
  int eagain_dqbuf_ SACCADE_GUARDED_BY(mu_) = 0, eintr_poll_ SACCADE_GUARDED_BY(mu_) = 0,
                    eintr_ioctl_ SACCADE_GUARDED_BY(mu_) = 0;
};

}  // namespace saccade::camera::fake
