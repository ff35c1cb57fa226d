// V4L2Camera: negotiation, mmap streaming, decoding and the recovery state machine.
#include "camera/v4l2_camera.h"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstring>

#include <opencv2/imgproc.hpp>

#include "usb/usb_reset.h"

namespace saccade::camera {

namespace {

constexpr std::int64_t kNsPerMs = 1'000'000;

// A buffer timestamp in ns, or -1 when it does not fit in 64 bits (a driver handing back garbage;
// found by tests/fuzz/fuzz_v4l2): checkedTimestamp() then falls back to the dequeue time.
std::int64_t timevalNs(const timeval& tv) {
  std::int64_t s = 0, us = 0;
  if (__builtin_mul_overflow(static_cast<std::int64_t>(tv.tv_sec), std::int64_t{1'000'000'000}, &s) ||
      __builtin_mul_overflow(static_cast<std::int64_t>(tv.tv_usec), std::int64_t{1000}, &us) ||
      __builtin_add_overflow(s, us, &s)) {
    return -1;
  }
  return s;
}

int ceilMs(std::int64_t ns) {
  if (ns <= 0) return 0;
  return static_cast<int>(std::min<std::int64_t>((ns + kNsPerMs - 1) / kNsPerMs, INT_MAX));
}

std::string fourccName(std::uint32_t f) {
  std::string s(4, ' ');
  for (int i = 0; i < 4; ++i) {
    const char c = static_cast<char>((f >> (8 * i)) & 0xff);
    s[static_cast<std::size_t>(i)] = (c >= 32 && c < 127) ? c : '?';
  }
  return s;
}

std::string size(std::uint32_t w, std::uint32_t h) { return std::to_string(w) + "x" + std::to_string(h); }

}  // namespace

const char* toString(CameraState s) {
  switch (s) {
    case CameraState::Closed: return "closed";
    case CameraState::Opened: return "opened";
    case CameraState::Streaming: return "streaming";
    case CameraState::Recovering: return "recovering";
    case CameraState::Failed: return "failed";
  }
  return "?";
}

struct V4L2Camera::AtomicCounters {
  std::atomic<std::uint64_t> frames{0}, dropped{0}, error_buffers{0}, decode_errors{0},
      timestamp_fallbacks{0}, disconnects{0}, frozen{0}, reopens{0}, failed_reopens{0},
      usb_resets{0}, interrupted{0}, spurious_wakeups{0};
  static void inc(std::atomic<std::uint64_t>& c, std::uint64_t n = 1) { c.fetch_add(n, std::memory_order_relaxed); }
};

V4L2Camera::V4L2Camera(CameraConfig config, Syscalls& sys, usb::UsbDeviceResetter* usb)
    : config_(std::move(config)), sys_(sys), usb_(usb), counters_(std::make_unique<AtomicCounters>()) {
  stop_fd_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
}

V4L2Camera::~V4L2Camera() {
  teardown();
  if (stop_fd_ >= 0) ::close(stop_fd_);
}

CameraCounters V4L2Camera::counters() const {
  const auto& c = *counters_;
  auto ld = [](const std::atomic<std::uint64_t>& a) { return a.load(std::memory_order_relaxed); };
  return CameraCounters{ld(c.frames),      ld(c.dropped),        ld(c.error_buffers), ld(c.decode_errors),
                        ld(c.timestamp_fallbacks), ld(c.disconnects), ld(c.frozen),  ld(c.reopens),
                        ld(c.failed_reopens), ld(c.usb_resets),   ld(c.interrupted), ld(c.spurious_wakeups)};
}

std::int64_t V4L2Camera::framePeriodNs() const {
  const double fps = negotiated_.fps > 0 ? negotiated_.fps : config_.fps;
  return static_cast<std::int64_t>(std::llround(1e9 / fps));
}

int V4L2Camera::xioctl(unsigned long request, void* arg) {
  // EINTR is retried here (bounded, so a kernel that keeps interrupting cannot hang us).
  for (int tries = 0;; ++tries) {
    const int rc = sys_.ioctl(fd_, request, arg);
    if (rc != -EINTR || tries >= 100) return rc;
    AtomicCounters::inc(counters_->interrupted);
  }
}

int V4L2Camera::fail(int rc, const std::string& what) {
  std::string where = config_.device;
  if (!resolved_path_.empty() && resolved_path_ != config_.device) where += " -> " + resolved_path_;
  last_error_ = "camera '" + config_.name + "' (" + where + "): " + what + ": " + std::strerror(-rc);
  return rc;
}

int V4L2Camera::open() {
  const CameraState s = state();
  if (s == CameraState::Opened || s == CameraState::Streaming || s == CameraState::Recovering) {
    return fail(-EBUSY, std::string("open() while ") + toString(s));
  }
  if (const auto problems = config_.validate(); !problems.empty()) {
    last_error_.clear();
    for (const auto& p : problems) last_error_ += (last_error_.empty() ? "" : "; ") + p;
    return -EINVAL;
  }
  if (stop_fd_ < 0) return fail(-EMFILE, "eventfd");
  in_episode_ = false;
  const int rc = openDevice();
  state_.store(rc == 0 ? CameraState::Opened : CameraState::Closed, std::memory_order_release);
  return rc;
}

int V4L2Camera::openDevice() {
  resolved_path_.clear();
  std::string resolved;
  if (int rc = sys_.realPath(config_.device, resolved); rc < 0) {
    return fail(rc, "resolve stable name (is the camera plugged in?)");
  }
  resolved_path_ = resolved;
  const int fd = sys_.open(resolved_path_, O_RDWR | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return fail(fd, "open");
  fd_ = fd;

  int rc = 0;
  v4l2_capability cap{};
  if ((rc = xioctl(VIDIOC_QUERYCAP, &cap)) < 0) {
    fail(rc, "VIDIOC_QUERYCAP (not a V4L2 device?)");
  } else {
    const std::uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
    negotiated_.card = reinterpret_cast<const char*>(cap.card);
    negotiated_.bus_info = reinterpret_cast<const char*>(cap.bus_info);
    if (!(caps & V4L2_CAP_VIDEO_CAPTURE)) {
      // UVC cameras also create a metadata node (often the odd /dev/videoN): name index0.
      rc = fail(-EINVAL, "not a video capture node (a UVC metadata node? use ...-video-index0)");
    } else if (!(caps & V4L2_CAP_STREAMING)) {
      rc = fail(-EINVAL, "device has no streaming (mmap) I/O");
    }
  }
  if (rc == 0) rc = negotiateFormat();
  if (rc == 0) rc = setFrameRate();
  if (rc == 0) rc = setControls();
  if (rc == 0) rc = mapBuffers();
  if (rc == 0) rc = queueAll();
  if (rc < 0) {
    teardown();
    return rc;
  }
  // Remember the USB device now, while its sysfs entry exists: a later reset must not depend on
  // the node still answering. Without one the camera only reopens.
  if (usb_) usb_->locate(resolved_path_);
  return 0;
}

int V4L2Camera::negotiateFormat() {
  const std::uint32_t want = fourcc(config_.format);
  std::string offered;
  bool found = false;
  for (std::uint32_t i = 0; i < 64; ++i) {
    v4l2_fmtdesc d{};
    d.index = i;
    d.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    const int rc = xioctl(VIDIOC_ENUM_FMT, &d);
    if (rc == -EINVAL) break;  // end of the list
    if (rc < 0) return fail(rc, "VIDIOC_ENUM_FMT");
    found = found || d.pixelformat == want;
    offered += (offered.empty() ? "" : ", ") + fourccName(d.pixelformat);
  }
  if (!found) {
    return fail(-EINVAL, std::string("format ") + toString(config_.format) + " not offered (offers: " +
                             (offered.empty() ? "none" : offered) + ")");
  }
  v4l2_format f{};
  f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  f.fmt.pix.width = config_.width;
  f.fmt.pix.height = config_.height;
  f.fmt.pix.pixelformat = want;
  f.fmt.pix.field = V4L2_FIELD_ANY;
  if (int rc = xioctl(VIDIOC_S_FMT, &f); rc < 0) return fail(rc, "VIDIOC_S_FMT");
  const auto& p = f.fmt.pix;
  if (p.pixelformat != want) {
    return fail(-EINVAL, std::string("driver switched ") + toString(config_.format) + " to " + fourccName(p.pixelformat));
  }
  if ((p.width != config_.width || p.height != config_.height) && !config_.accept_other_size) {
    return fail(-EINVAL, "driver offers " + size(p.width, p.height) + " instead of " +
                             size(config_.width, config_.height) + " (accept_other_size is off)");
  }
  if (p.width == 0 || p.height == 0) return fail(-EINVAL, "driver returned an empty size");
  if (config_.format == PixelFormat::Yuyv &&
      (p.width % 2 != 0 || p.bytesperline < p.width * 2 || p.sizeimage < p.bytesperline * p.height)) {
    return fail(-EINVAL, "inconsistent YUYV layout " + size(p.width, p.height) + " bytesperline " +
                             std::to_string(p.bytesperline) + " sizeimage " + std::to_string(p.sizeimage));
  }
  if (p.sizeimage == 0) return fail(-EINVAL, "driver reports sizeimage 0");
  negotiated_.width = p.width;
  negotiated_.height = p.height;
  negotiated_.fourcc = p.pixelformat;
  negotiated_.bytes_per_line = p.bytesperline;
  negotiated_.size_image = p.sizeimage;
  return 0;
}

int V4L2Camera::setFrameRate() {
  negotiated_.fps = config_.fps;  // what we assume when the driver cannot say
  v4l2_streamparm parm{};
  parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (xioctl(VIDIOC_G_PARM, &parm) < 0) return 0;  // no frame-rate control: free-running
  if (!(parm.parm.capture.capability & V4L2_CAP_TIMEPERFRAME)) return 0;
  parm.parm.capture.timeperframe.numerator = 1000;
  parm.parm.capture.timeperframe.denominator = static_cast<std::uint32_t>(std::lround(config_.fps * 1000));
  if (int rc = xioctl(VIDIOC_S_PARM, &parm); rc < 0) return fail(rc, "VIDIOC_S_PARM");
  const auto& t = parm.parm.capture.timeperframe;
  if (t.numerator > 0 && t.denominator > 0) negotiated_.fps = static_cast<double>(t.denominator) / t.numerator;
  return 0;
}

int V4L2Camera::setControl(std::uint32_t id, const char* field, std::int32_t value, bool required) {
  v4l2_queryctrl q{};
  q.id = id;
  const int rc = xioctl(VIDIOC_QUERYCTRL, &q);
  if (rc < 0 || (q.flags & V4L2_CTRL_FLAG_DISABLED)) {
    if (!required) return 0;  // an automatic mode this camera does not have
    return fail(rc < 0 ? rc : -EINVAL, std::string(field) + ": control not supported by this camera");
  }
  if (value < q.minimum || value > q.maximum) {
    return fail(-ERANGE, std::string(field) + ": " + std::to_string(value) + " is outside the camera's [" +
                             std::to_string(q.minimum) + ", " + std::to_string(q.maximum) + "]");
  }
  // Snap to the control's step, downwards, which stays inside the range.
  if (q.step > 1) value = q.minimum + (value - q.minimum) / q.step * q.step;
  v4l2_control c{};
  c.id = id;
  c.value = value;
  if (int src = xioctl(VIDIOC_S_CTRL, &c); src < 0) return fail(src, std::string("set ") + field);
  return 0;
}

int V4L2Camera::setControls() {
  int rc = 0;
  // Automatic modes go off first: UVC refuses a manual value while its automatic mode is on.
  if (config_.exposure) {
    if ((rc = setControl(V4L2_CID_EXPOSURE_AUTO, "exposure (auto off)", V4L2_EXPOSURE_MANUAL, false)) < 0) return rc;
    if ((rc = setControl(V4L2_CID_EXPOSURE_ABSOLUTE, "exposure", *config_.exposure, true)) < 0) return rc;
  }
  if (config_.gain) {
    if ((rc = setControl(V4L2_CID_AUTOGAIN, "gain (auto off)", 0, false)) < 0) return rc;
    if ((rc = setControl(V4L2_CID_GAIN, "gain", *config_.gain, true)) < 0) return rc;
  }
  if (config_.white_balance) {
    if ((rc = setControl(V4L2_CID_AUTO_WHITE_BALANCE, "white_balance (auto off)", 0, false)) < 0) return rc;
    if ((rc = setControl(V4L2_CID_WHITE_BALANCE_TEMPERATURE, "white_balance", *config_.white_balance, true)) < 0) return rc;
  }
  return 0;
}

int V4L2Camera::mapBuffers() {
  v4l2_requestbuffers req{};
  req.count = config_.buffers;
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  if (int rc = xioctl(VIDIOC_REQBUFS, &req); rc < 0) return fail(rc, "VIDIOC_REQBUFS");
  buffers_.assign(req.count, Buffer{});  // before the check, so teardown() frees what was granted
  if (req.count < 2) return fail(-ENOMEM, "driver granted " + std::to_string(req.count) + " buffers, need 2");
  for (std::uint32_t i = 0; i < req.count; ++i) {
    v4l2_buffer b{};
    b.index = i;
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    if (int rc = xioctl(VIDIOC_QUERYBUF, &b); rc < 0) return fail(rc, "VIDIOC_QUERYBUF " + std::to_string(i));
    void* addr = nullptr;
    if (int rc = sys_.mmap(fd_, b.length, b.m.offset, &addr); rc < 0) {
      return fail(rc, "mmap buffer " + std::to_string(i));
    }
    buffers_[i] = Buffer{addr, b.length};
  }
  negotiated_.buffers = req.count;
  return 0;
}

int V4L2Camera::queueAll() {
  for (std::uint32_t i = 0; i < buffers_.size(); ++i) {
    v4l2_buffer b{};
    b.index = i;
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    if (int rc = xioctl(VIDIOC_QBUF, &b); rc < 0) return fail(rc, "VIDIOC_QBUF " + std::to_string(i));
  }
  return 0;
}

void V4L2Camera::teardown() {
  // Order matters: STREAMOFF returns the buffers, munmap releases our references, REQBUFS(0)
  // frees them (refused while mapped), close drops the fd. Errors are ignored: a device that is
  // gone answers ENODEV to all of it, and everything is released anyway.
  if (fd_ >= 0 && streaming_) {
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    xioctl(VIDIOC_STREAMOFF, &type);
  }
  streaming_ = false;
  const bool had_buffers = !buffers_.empty();
  for (auto& b : buffers_) {
    if (b.addr) sys_.munmap(b.addr, b.length);
  }
  buffers_.clear();
  if (fd_ >= 0) {
    if (had_buffers) {
      v4l2_requestbuffers req{};
      req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      req.memory = V4L2_MEMORY_MMAP;
      xioctl(VIDIOC_REQBUFS, &req);
    }
    sys_.close(fd_);
    fd_ = -1;
  }
}

int V4L2Camera::start() {
  if (state() != CameraState::Opened) return fail(-EINVAL, std::string("start() while ") + toString(state()));
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (int rc = xioctl(VIDIOC_STREAMON, &type); rc < 0) return fail(rc, "VIDIOC_STREAMON");
  streaming_ = true;
  have_sequence_ = false;
  last_good_ns_ = sys_.monotonicNs();
  stop_requested_.store(false, std::memory_order_release);
  std::uint64_t drained = 0;
  while (::read(stop_fd_, &drained, sizeof drained) == static_cast<ssize_t>(sizeof drained)) {
  }
  state_.store(CameraState::Streaming, std::memory_order_release);
  return 0;
}

int V4L2Camera::stop() {
  if (state() != CameraState::Streaming) return 0;
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  int rc = xioctl(VIDIOC_STREAMOFF, &type);
  if (rc == 0) {
    streaming_ = false;
    rc = queueAll();  // STREAMOFF hands every buffer back; queue them for the next start()
  } else {
    fail(rc, "VIDIOC_STREAMOFF");
  }
  if (rc < 0) {
    teardown();
    state_.store(CameraState::Closed, std::memory_order_release);
    return rc;
  }
  state_.store(CameraState::Opened, std::memory_order_release);
  return 0;
}

void V4L2Camera::close() {
  teardown();
  in_episode_ = false;
  state_.store(CameraState::Closed, std::memory_order_release);
}

void V4L2Camera::requestStop() {
  stop_requested_.store(true, std::memory_order_release);
  const std::uint64_t one = 1;
  if (stop_fd_ >= 0) [[maybe_unused]] auto n = ::write(stop_fd_, &one, sizeof one);
}

void V4L2Camera::enterRecovering(const std::string& why, bool reopen_at_once) {
  last_error_ = why;
  teardown();
  state_.store(CameraState::Recovering, std::memory_order_release);
  if (in_episode_) {
    // The last reopen opened the device but no good frame followed: it failed too.
    noteFailedReopen();
    return;
  }
  in_episode_ = true;
  attempts_ = 0;
  failed_in_row_ = 0;
  backoff_ms_ = config_.reopen_backoff_ms;
  next_attempt_ns_ = sys_.monotonicNs() + (reopen_at_once ? 0 : backoff_ms_ * kNsPerMs);
}

void V4L2Camera::noteFailedReopen() {
  AtomicCounters::inc(counters_->failed_reopens);
  ++attempts_;
  ++failed_in_row_;
  if (config_.max_recovery_attempts > 0 && attempts_ >= config_.max_recovery_attempts) {
    last_error_ = "gave up after " + std::to_string(attempts_) + " reopens: " + last_error_;
    in_episode_ = false;
    state_.store(CameraState::Failed, std::memory_order_release);
    return;
  }
  next_attempt_ns_ = sys_.monotonicNs() + static_cast<std::int64_t>(backoff_ms_) * kNsPerMs;
  backoff_ms_ = std::min(backoff_ms_ * 2, config_.reopen_backoff_max_ms);
}

bool V4L2Camera::recoverStep() {
  std::string reset_note;
  if (usb_ && config_.usb_reset_after > 0 && failed_in_row_ >= config_.usb_reset_after) {
    AtomicCounters::inc(counters_->usb_resets);
    failed_in_row_ = 0;
    if (usb_->reset() < 0) reset_note = "; USB reset failed: " + usb_->lastError();
  }
  int rc = openDevice();
  if (rc == 0) {
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    rc = xioctl(VIDIOC_STREAMON, &type);
    if (rc < 0) {
      fail(rc, "VIDIOC_STREAMON");
      teardown();
    }
  }
  if (rc == 0) {
    // Streaming again; the episode ends with the first good frame (dequeueOne), so a reopen
    // into a stream that stays frozen still counts towards the USB reset.
    streaming_ = true;
    have_sequence_ = false;
    last_good_ns_ = sys_.monotonicNs();
    state_.store(CameraState::Streaming, std::memory_order_release);
    return true;
  }
  last_error_ += reset_note;
  noteFailedReopen();
  return false;
}

int V4L2Camera::waitStopOnly(std::int64_t until_ns) {
  pollfd p{stop_fd_, POLLIN, 0};
  return sys_.poll(&p, 1, ceilMs(until_ns - sys_.monotonicNs()));
}

GrabResult V4L2Camera::grab(Frame& frame, std::chrono::milliseconds timeout) {
  const std::int64_t deadline =
      sys_.monotonicNs() + std::chrono::duration_cast<std::chrono::nanoseconds>(timeout).count();
  const std::int64_t watchdog_ns = static_cast<std::int64_t>(config_.watchdog_ms) * kNsPerMs;
  for (;;) {
    if (stop_requested_.load(std::memory_order_acquire)) {
      last_error_ = "camera '" + config_.name + "': stop requested";
      return GrabResult::Stopped;
    }
    const CameraState s = state();
    if (s == CameraState::Failed) return GrabResult::Failed;
    if (s == CameraState::Closed || s == CameraState::Opened) {
      fail(-EINVAL, std::string("grab() while ") + toString(s) + " (call open() and start())");
      return GrabResult::Failed;
    }
    std::int64_t now = sys_.monotonicNs();
    if (s == CameraState::Recovering) {
      if (now >= next_attempt_ns_) {
        recoverStep();
        continue;
      }
      if (now >= deadline) return GrabResult::Disconnected;
      waitStopOnly(std::min(next_attempt_ns_, deadline));
      continue;
    }

    // Streaming. Wait for a buffer, but no longer than the watchdog allows.
    const std::int64_t watchdog_at = last_good_ns_ + watchdog_ns;
    pollfd fds[2] = {{fd_, POLLIN, 0}, {stop_fd_, POLLIN, 0}};
    const int rc = sys_.poll(fds, 2, ceilMs(std::min(deadline, watchdog_at) - now));
    if (rc == -EINTR) {
      AtomicCounters::inc(counters_->interrupted);
      continue;
    }
    if (rc < 0) {
      AtomicCounters::inc(counters_->disconnects);
      fail(rc, "poll");
      enterRecovering(last_error_, false);
      continue;
    }
    if (rc == 0) {
      now = sys_.monotonicNs();
      if (now >= watchdog_at) {
        // Nothing arrived, even without a consumer to blame: the camera stopped delivering.
        AtomicCounters::inc(counters_->frozen);
        fail(-ETIMEDOUT, "no frame for " + std::to_string(config_.watchdog_ms) + " ms, reopening");
        enterRecovering(last_error_, true);
        continue;
      }
      if (now >= deadline) {
        last_error_ = "camera '" + config_.name + "': no frame within " + std::to_string(timeout.count()) + " ms";
        return GrabResult::Timeout;
      }
      continue;
    }
    if (fds[0].revents == 0) continue;  // only the stop eventfd: checked at the loop's top
    const int got = dequeueOne(frame);
    if (got == 1) return GrabResult::Ok;
    if (got == 0) continue;
    if (got == -EAGAIN) {
      AtomicCounters::inc(counters_->spurious_wakeups);
      // POLLERR with nothing to dequeue: vb2 says no buffer is queued at all; waiting cannot help.
      if (fds[0].revents & POLLERR) {
        fail(got, "poll error with no buffer to dequeue");
        enterRecovering(last_error_, true);
      }
      continue;
    }
    AtomicCounters::inc(counters_->disconnects);
    fail(got, got == -ENODEV || got == -EIO ? "disconnected, reopening" : "VIDIOC_DQBUF/QBUF failed, reopening");
    enterRecovering(last_error_, false);
  }
}

int V4L2Camera::dequeueOne(Frame& frame) {
  v4l2_buffer b{};
  b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  b.memory = V4L2_MEMORY_MMAP;
  if (int rc = xioctl(VIDIOC_DQBUF, &b); rc < 0) return rc;
  if (b.index >= buffers_.size()) return -EIO;  // cannot happen with a sane driver; start over

  // Sequence gaps are frames the driver saw but could not hand us (no free buffer, USB loss).
  if (have_sequence_) {
    const std::uint32_t gap = b.sequence - last_driver_sequence_ - 1;  // wraps like the counter
    if (gap > 0 && gap < (1u << 31)) {
      AtomicCounters::inc(counters_->dropped, gap);
      next_sequence_ += gap;
    }
  }
  have_sequence_ = true;
  last_driver_sequence_ = b.sequence;
  const std::uint64_t sequence = next_sequence_++;

  int delivered = 0;
  const Buffer& buf = buffers_[b.index];
  if (b.flags & V4L2_BUF_FLAG_ERROR) {
    AtomicCounters::inc(counters_->error_buffers);
  } else if (b.bytesused > buf.length) {
    AtomicCounters::inc(counters_->decode_errors);
    fail(-EBADMSG, "buffer " + std::to_string(b.index) + " claims " + std::to_string(b.bytesused) +
                       " bytes in a " + std::to_string(buf.length) + "-byte buffer");
  } else if (decode(buf, b.bytesused, frame) < 0) {
    AtomicCounters::inc(counters_->decode_errors);
  } else {
    frame.timestamp_ns = checkedTimestamp(b.flags, timevalNs(b.timestamp));
    frame.sequence = sequence;
    last_good_ns_ = sys_.monotonicNs();
    AtomicCounters::inc(counters_->frames);
    if (in_episode_) {
      in_episode_ = false;
      AtomicCounters::inc(counters_->reopens);
    }
    delivered = 1;
  }

  // Back to the driver at once, good or bad: a buffer we keep is a frame the camera cannot fill.
  v4l2_buffer q{};
  q.index = b.index;
  q.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  q.memory = V4L2_MEMORY_MMAP;
  if (int rc = xioctl(VIDIOC_QBUF, &q); rc < 0) return rc;
  return delivered;
}

int V4L2Camera::decode(const Buffer& buf, std::uint32_t bytesused, Frame& frame) {
  const int w = static_cast<int>(negotiated_.width);
  const int h = static_cast<int>(negotiated_.height);
  frame.image.create(h, w, CV_8UC3);  // a no-op for a pooled frame of the right size
  const auto* bytes = static_cast<const std::uint8_t*>(buf.addr);
  if (negotiated_.fourcc == V4L2_PIX_FMT_YUYV) {
    const std::size_t need = static_cast<std::size_t>(negotiated_.bytes_per_line) * negotiated_.height;
    if (bytesused < need) {
      return fail(-EBADMSG, "short YUYV frame: " + std::to_string(bytesused) + " of " + std::to_string(need) + " bytes");
    }
    const cv::Mat yuyv(h, w, CV_8UC2, const_cast<std::uint8_t*>(bytes), negotiated_.bytes_per_line);
    cv::cvtColor(yuyv, frame.image, cv::COLOR_YUV2BGR_YUYV);
    return 0;
  }
  std::string why;
  if (int rc = mjpeg_.decode(bytes, bytesused, frame.image, config_.mjpeg_strict, why); rc < 0) {
    return fail(rc, why);
  }
  return 0;
}

std::int64_t V4L2Camera::checkedTimestamp(std::uint32_t flags, std::int64_t ts_ns) {
  const std::int64_t now = sys_.monotonicNs();
  const bool monotonic = (flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
  const std::int64_t max_age = static_cast<std::int64_t>(config_.max_timestamp_age_ms) * kNsPerMs;
  // Another clock (REALTIME lies far ahead of MONOTONIC, a device clock far behind), a zero, or a
  // step backwards would mis-pair stereo frames; the dequeue time is late but honest.
  if (!monotonic || ts_ns <= 0 || ts_ns > now || now - ts_ns > max_age || ts_ns <= last_timestamp_ns_) {
    AtomicCounters::inc(counters_->timestamp_fallbacks);
    ts_ns = std::max(now, last_timestamp_ns_ + 1);
  }
  last_timestamp_ns_ = ts_ns;
  return ts_ns;
}

}  // namespace saccade::camera
