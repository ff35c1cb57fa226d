// V4L2Camera: one UVC/V4L2 capture device, mmap streaming, decoded to BGR, with its own recovery
// (reopen with back-off, dequeue watchdog, USB reset). Every syscall goes through Syscalls.
// Thread-bound: one thread calls open/start/grab/stop/close; requestStop(), state() and
// counters() are thread-safe.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "camera/camera_config.h"
#include "camera/frame_source.h"
#include "camera/mjpeg_decoder.h"
#include "camera/syscalls.h"

namespace saccade::usb {
class UsbDeviceResetter;
}

namespace saccade::camera {

// The lifecycle, and what each state means for the physical camera.
enum class CameraState {
  // No file descriptor. The device is not held; another process may open it. Nothing streams.
  Closed,
  // The node is open, format, frame rate and controls are set, buffers are mapped and queued.
  // The sensor is configured but idle: no USB video bandwidth is reserved, no frames arrive.
  Opened,
  // STREAMON done: the sensor exposes continuously and the device sends frames over USB (the
  // bandwidth is reserved); buffers cycle between driver and grab().
  Streaming,
  // The device vanished (ENODEV/EIO: unplugged, brown-out, hub reset) or stopped delivering
  // (watchdog). Our fd is closed and buffers unmapped; grab() reopens with back-off and, after
  // usb_reset_after failed reopens, port-resets the USB device (it re-enumerates, ~1-2 s).
  Recovering,
  // Given up after max_recovery_attempts, or a fault recovery cannot fix. No fd is held; grab()
  // returns Failed. close() and open() start over.
  Failed,
};

const char* toString(CameraState s);

// Fault counters (PX4-style: counted, not logged per event). A snapshot.
struct CameraCounters {
  std::uint64_t frames = 0;               // good frames returned by grab()
  std::uint64_t dropped = 0;              // frames lost, from gaps in the V4L2 sequence
  std::uint64_t error_buffers = 0;        // V4L2_BUF_FLAG_ERROR buffers, re-queued unused
  std::uint64_t decode_errors = 0;        // bad bytes: truncated/invalid MJPEG, bytesused > length, short YUYV
  std::uint64_t timestamp_fallbacks = 0;  // buffer timestamp not usable CLOCK_MONOTONIC
  std::uint64_t disconnects = 0;          // ENODEV/EIO seen
  std::uint64_t frozen = 0;               // watchdog expiries
  std::uint64_t reopens = 0;              // recoveries: reopened and a good frame followed
  std::uint64_t failed_reopens = 0;       // reopens that failed, or were followed by no frame
  std::uint64_t usb_resets = 0;           // USB resets attempted
  std::uint64_t interrupted = 0;          // EINTR retried
  std::uint64_t spurious_wakeups = 0;     // EAGAIN after poll said readable
};

// What the driver actually granted (it may differ from CameraConfig).
struct Negotiated {
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::uint32_t fourcc = 0;
  std::uint32_t bytes_per_line = 0;
  std::uint32_t size_image = 0;
  double fps = 0;
  std::uint32_t buffers = 0;
  std::string card;      // VIDIOC_QUERYCAP card name
  std::string bus_info;  // e.g. usb-0000:00:14.0-1
};

class V4L2Camera final : public FrameSource {
 public:
  // sys must outlive the camera. usb may be null: no USB reset, reopen only.
  V4L2Camera(CameraConfig config, Syscalls& sys = linuxSyscalls(), usb::UsbDeviceResetter* usb = nullptr);
  ~V4L2Camera() override;
  V4L2Camera(const V4L2Camera&) = delete;
  V4L2Camera& operator=(const V4L2Camera&) = delete;

  // Closed/Failed -> Opened. Resolves the stable name, negotiates format, rate and controls, maps
  // buffers. 0 or -errno; lastError() names the device (stable and resolved) and the step.
  int open();
  // Opened -> Streaming (VIDIOC_STREAMON). Clears an earlier requestStop().
  int start();
  // Streaming -> Opened (VIDIOC_STREAMOFF); buffers are re-queued for the next start().
  int stop();
  // Any -> Closed: streams off, unmaps, frees buffers, closes the fd.
  void close();

  // Streaming: the next good frame. Recovering: tries to recover within the timeout.
  GrabResult grab(Frame& frame, std::chrono::milliseconds timeout) override;
  void requestStop() override;
  const std::string& lastError() const override { return last_error_; }
  std::int64_t framePeriodNs() const override;

  CameraState state() const { return state_.load(std::memory_order_acquire); }
  CameraCounters counters() const;
  const Negotiated& negotiated() const { return negotiated_; }
  const std::string& resolvedPath() const { return resolved_path_; }
  const CameraConfig& config() const { return config_; }
  const calib::StereoCalibration* rectification() const override { return config_.rectification.get(); }

 private:
  struct Buffer {
    void* addr = nullptr;
    std::size_t length = 0;
  };
  struct AtomicCounters;

  int xioctl(unsigned long request, void* arg);
  int fail(int rc, const std::string& what);
  int openDevice();
  int negotiateFormat();
  int setFrameRate();
  int setControls();
  int setControl(std::uint32_t id, const char* field, std::int32_t value, bool required);
  int mapBuffers();
  int queueAll();
  void teardown();
  void enterRecovering(const std::string& why, bool reopen_at_once);
  bool recoverStep();
  void noteFailedReopen();
  // One dequeued buffer: 1 delivered a frame, 0 consumed (error/bad bytes), <0 -errno of DQBUF/QBUF.
  int dequeueOne(Frame& frame);
  int decode(const Buffer& buf, std::uint32_t bytesused, Frame& frame);
  std::int64_t checkedTimestamp(std::uint32_t flags, std::int64_t ts_ns);
  int waitStopOnly(std::int64_t until_ns);

  CameraConfig config_;
  Syscalls& sys_;
  usb::UsbDeviceResetter* usb_;
  std::atomic<CameraState> state_{CameraState::Closed};
  int fd_ = -1;
  int stop_fd_ = -1;  // eventfd: requestStop() wakes a grab blocked in poll
  std::atomic<bool> stop_requested_{false};
  std::string resolved_path_;
  std::string last_error_;
  Negotiated negotiated_;
  std::vector<Buffer> buffers_;
  MjpegDecoder mjpeg_;
  bool streaming_ = false;

  // Sequence and time bookkeeping of the current stream.
  bool have_sequence_ = false;
  std::uint32_t last_driver_sequence_ = 0;
  std::uint64_t next_sequence_ = 0;  // Frame::sequence, continuous across reopens
  std::int64_t last_timestamp_ns_ = 0;
  std::int64_t last_good_ns_ = 0;  // watchdog reference

  // Recovery bookkeeping. An episode runs from a fault to the next good frame.
  bool in_episode_ = false;
  std::uint32_t failed_in_row_ = 0;  // failed reopens since the last USB reset or success
  std::uint32_t attempts_ = 0;       // reopen attempts in this episode
  std::uint32_t backoff_ms_ = 0;
  std::int64_t next_attempt_ns_ = 0;

  std::unique_ptr<AtomicCounters> counters_;
};

}  // namespace saccade::camera
