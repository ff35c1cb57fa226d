// libFuzzer target: V4L2 buffer metadata as the kernel hands it back (drivers/camera/v4l2_camera.h
// over the fake kernel of fake_kernel.h). A Syscalls layer between the camera and the fake kernel
// rewrites what VIDIOC_DQBUF returns (index, bytesused, flags, field, sequence, timestamp) and
// turns calls into errors, as the input says; the input also fires the fake kernel's own faults
// (unplug, error buffers, drops, truncation, frozen streams, EAGAIN, EINTR) between grabs. The
// camera must return a GrabResult for each grab, never crash, hang or leak a mapping or an fd.
#include <fuzzer/FuzzedDataProvider.h>
#include <linux/videodev2.h>

#include <cerrno>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <string>

#include "camera/fake_kernel.h"
#include "camera/v4l2_camera.h"

namespace {

using namespace saccade::camera;

constexpr const char* kNode = "/dev/video0";

class MetadataFuzzer final : public Syscalls {
 public:
  MetadataFuzzer(fake::FakeKernel& k, FuzzedDataProvider& in) : k_(k), in_(in) {}

  int open(const std::string& path, int flags) override { return k_.open(path, flags); }
  int close(int fd) override { return k_.close(fd); }
  int ioctl(int fd, unsigned long request, void* arg) override {
    const int rc = k_.ioctl(fd, request, arg);
    if (request != VIDIOC_DQBUF || rc != 0 || in_.remaining_bytes() == 0) return rc;
    auto* b = static_cast<v4l2_buffer*>(arg);
    const auto what = in_.ConsumeIntegral<std::uint8_t>();
    if (what & 0x01) b->bytesused = in_.ConsumeBool() ? in_.ConsumeIntegral<std::uint32_t>()
                                                      : in_.ConsumeIntegralInRange<std::uint32_t>(0, b->bytesused);
    if (what & 0x02) b->flags ^= in_.ConsumeIntegral<std::uint32_t>();
    if (what & 0x04) b->sequence = in_.ConsumeIntegral<std::uint32_t>();
    if (what & 0x08) {
      b->timestamp.tv_sec = in_.ConsumeIntegral<std::int64_t>();
      b->timestamp.tv_usec = in_.ConsumeIntegral<std::int64_t>();
    }
    if (what & 0x10) b->field = in_.ConsumeIntegral<std::uint32_t>();
    if ((what & 0xE0) == 0xE0) b->index = in_.ConsumeIntegral<std::uint32_t>();  // a lying driver
    return rc;
  }
  int mmap(int fd, std::size_t length, std::int64_t offset, void** addr) override {
    return k_.mmap(fd, length, offset, addr);
  }
  int munmap(void* addr, std::size_t length) override { return k_.munmap(addr, length); }
  int poll(struct pollfd* fds, std::size_t nfds, int timeout_ms) override { return k_.poll(fds, nfds, timeout_ms); }
  int realPath(const std::string& path, std::string& resolved) override { return k_.realPath(path, resolved); }
  std::int64_t monotonicNs() override { return k_.monotonicNs(); }

 private:
  fake::FakeKernel& k_;
  FuzzedDataProvider& in_;
};

void kernelFault(fake::FakeKernel& k, FuzzedDataProvider& in) {
  switch (in.ConsumeIntegralInRange<int>(0, 15)) {
    case 0: k.unplug(kNode); break;
    case 1: k.replug(kNode); break;
    case 2: k.failIo(kNode); break;
    case 3: k.errorBuffers(kNode, in.ConsumeIntegralInRange<int>(1, 3)); break;
    case 4: k.dropFrames(kNode, in.ConsumeIntegralInRange<int>(1, 3)); break;
    case 5: k.truncateFrames(kNode, in.ConsumeIntegralInRange<int>(1, 3)); break;
    case 6: k.oversizeFrames(kNode, in.ConsumeIntegralInRange<int>(1, 3)); break;
    case 7: k.freeze(kNode, in.ConsumeBool()); break;
    case 8: k.clockFault(kNode, static_cast<fake::ClockFault>(in.ConsumeIntegralInRange<int>(0, 3))); break;
    case 9: k.eagainOnDqbuf(in.ConsumeIntegralInRange<int>(1, 3)); break;
    case 10: k.eintrOnPoll(in.ConsumeIntegralInRange<int>(1, 3)); break;
    case 11: k.eintrOnIoctl(in.ConsumeIntegralInRange<int>(1, 3)); break;
    case 12: k.advance(in.ConsumeIntegralInRange<std::int64_t>(0, 5'000'000'000)); break;
    default: break;  // mostly nothing: frames as they come
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  fake::FakeKernel kernel(fake::FakeKernel::Time::Virtual);
  fake::FakeDeviceSpec spec;
  spec.node = kNode;
  spec.sizes = {{64, 48}, {32, 24}};
  spec.yuyv_row_padding = in.ConsumeBool() ? 8 : 0;
  spec.max_buffers = in.ConsumeIntegralInRange<std::uint32_t>(2, 6);
  kernel.addDevice(spec);

  CameraConfig cfg;
  cfg.name = "fuzz";
  cfg.device = kNode;
  cfg.width = 64;
  cfg.height = 48;
  cfg.format = in.ConsumeBool() ? PixelFormat::Mjpeg : PixelFormat::Yuyv;
  cfg.buffers = in.ConsumeIntegralInRange<std::uint32_t>(2, 6);
  cfg.mjpeg_strict = in.ConsumeBool();
  cfg.watchdog_ms = 500;
  cfg.reopen_backoff_ms = 10;
  cfg.reopen_backoff_max_ms = 100;
  cfg.max_recovery_attempts = in.ConsumeIntegralInRange<std::uint32_t>(0, 4);

  MetadataFuzzer sys(kernel, in);
  {
    V4L2Camera cam(cfg, sys, nullptr);
    if (cam.open() == 0 && cam.start() == 0) {
      Frame frame;
      for (int i = 0; i < 24 && in.remaining_bytes() > 0; ++i) {
        if (in.ConsumeIntegralInRange<int>(0, 3) == 0) kernelFault(kernel, in);
        const auto r = cam.grab(frame, std::chrono::milliseconds(200));
        if (r == GrabResult::Ok) {
          if (frame.image.cols != static_cast<int>(cam.negotiated().width) ||
              frame.image.rows != static_cast<int>(cam.negotiated().height) || frame.image.type() != CV_8UC3) {
            __builtin_trap();  // a good frame has the negotiated size
          }
        } else if (cam.lastError().empty()) {
          __builtin_trap();  // every failed grab says why
        }
      }
      (void)cam.counters();
      (void)cam.stop();
    }
    cam.close();
  }
  if (kernel.openFds() != 0 || kernel.mappings() != 0) __builtin_trap();  // nothing left behind
  return 0;
}
