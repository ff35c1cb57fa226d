// The fake V4L2 kernel: vb2-like buffer states, UVC-like format and control rules, faults.
#include "camera/fake_kernel.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>

#include <time.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace saccade::camera::fake {

namespace {

constexpr std::int64_t kNs = 1'000'000'000;
constexpr std::uint32_t kPage = 4096;
constexpr std::int64_t kRealtimeOffsetNs = 1'700'000'000LL * kNs;  // "now" on CLOCK_REALTIME, roughly

std::int64_t realMonotonic() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * kNs + ts.tv_nsec;
}

// BT.601 studio range, the inverse of what OpenCV's YUV2BGR_YUYV assumes.
std::vector<std::uint8_t> toYuyv(const cv::Mat& bgr, std::uint32_t bpl) {
  std::vector<std::uint8_t> out(static_cast<std::size_t>(bpl) * bgr.rows, 0);
  auto clamp = [](double v) { return static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L)); };
  for (int y = 0; y < bgr.rows; ++y) {
    const auto* row = bgr.ptr<cv::Vec3b>(y);
    std::uint8_t* o = out.data() + static_cast<std::size_t>(y) * bpl;
    for (int x = 0; x + 1 < bgr.cols; x += 2) {
      double ys[2], u = 0, v = 0;
      for (int k = 0; k < 2; ++k) {
        const double b = row[x + k][0], g = row[x + k][1], r = row[x + k][2];
        ys[k] = 16 + (65.481 * r + 128.553 * g + 24.966 * b) / 255;
        u += 128 + (-37.797 * r - 74.203 * g + 112.0 * b) / 255;
        v += 128 + (112.0 * r - 93.786 * g - 18.214 * b) / 255;
      }
      o[2 * x + 0] = clamp(ys[0]);
      o[2 * x + 1] = clamp(u / 2);
      o[2 * x + 2] = clamp(ys[1]);
      o[2 * x + 3] = clamp(v / 2);
    }
  }
  return out;
}

}  // namespace

std::map<std::uint32_t, FakeControl> FakeDeviceSpec::defaultControls() {
  return {
      {V4L2_CID_EXPOSURE_AUTO, {0, 3, 1, 3, 3}},
      {V4L2_CID_EXPOSURE_ABSOLUTE, {3, 2047, 1, 250, 250}},
      {V4L2_CID_GAIN, {0, 255, 1, 64, 64}},
      {V4L2_CID_AUTOGAIN, {0, 1, 1, 1, 1}},
      {V4L2_CID_AUTO_WHITE_BALANCE, {0, 1, 1, 1, 1}},
      {V4L2_CID_WHITE_BALANCE_TEMPERATURE, {2800, 6500, 10, 4600, 4600}},
  };
}

struct FakeKernel::Buffer {
  enum class State { User, Queued, Done };
  std::vector<std::uint8_t> mem;
  std::uint32_t offset = 0;
  State state = State::User;
  int maps = 0;
  v4l2_buffer meta{};
};

struct FakeKernel::Device {
  FakeDeviceSpec spec;
  std::string node;
  bool present = true;
  std::uint64_t generation = 0;
  // Format state (what S_FMT / S_PARM set).
  std::uint32_t fourcc = 0, width = 0, height = 0, bpl = 0, sizeimage = 0;
  double fps = 0;
  std::map<std::uint32_t, FakeControl> controls;
  // vb2 queue.
  std::vector<std::shared_ptr<Buffer>> bufs;
  int owner_fd = -1;
  std::deque<std::uint32_t> queued, done;
  bool streaming = false;
  std::int64_t next_frame_ns = 0;
  std::uint32_t sequence = 0;
  std::vector<std::uint8_t> payload;  // the encoded picture for the current format
  std::uint64_t produced = 0;
  // Faults.
  bool io_error = false, frozen = false, frozen_sticky = false;
  int error_n = 0, drop_n = 0, truncate_n = 0, oversize_n = 0;
  ClockFault clock = ClockFault::None;
};

FakeKernel::FakeKernel(Time time) : time_(time) {}
FakeKernel::~FakeKernel() = default;

void FakeKernel::resetDevice(Device& d) {
  d.fourcc = d.spec.formats.empty() ? 0 : d.spec.formats.front();
  d.width = d.spec.sizes.front().first;
  d.height = d.spec.sizes.front().second;
  d.bpl = d.fourcc == V4L2_PIX_FMT_YUYV ? 2 * d.width + d.spec.yuyv_row_padding : 0;
  d.sizeimage = d.fourcc == V4L2_PIX_FMT_YUYV ? d.bpl * d.height : d.width * d.height * 2;
  d.fps = d.spec.fps.front();
  d.controls = d.spec.controls;
  d.io_error = d.frozen = d.frozen_sticky = false;
}

void FakeKernel::addDevice(FakeDeviceSpec spec) {
  MutexLock lock(mu_);
  auto d = std::make_unique<Device>();
  d->node = spec.node;
  d->spec = std::move(spec);
  resetDevice(*d);
  devices_.push_back(std::move(d));
}

void FakeKernel::link(const std::string& stable, const std::string& node) {
  MutexLock lock(mu_);
  links_[stable] = node;
}

FakeKernel::Device* FakeKernel::find(const std::string& node) const {
  for (const auto& d : devices_) {
    if (d->node == node) return d.get();
  }
  return nullptr;
}

void FakeKernel::releaseBuffers(Device& d) {
  // The driver lets go; memory stays alive for as long as a mapping holds it, as in the kernel.
  d.bufs.clear();
  d.queued.clear();
  d.done.clear();
  d.owner_fd = -1;
  d.streaming = false;
}

void FakeKernel::unplug(const std::string& node) {
  MutexLock lock(mu_);
  if (Device* d = find(node)) {
    d->present = false;
    ++d->generation;
    releaseBuffers(*d);
  }
}

void FakeKernel::replug(const std::string& node, const std::string& new_node) {
  MutexLock lock(mu_);
  Device* d = find(node);
  if (!d) return;
  if (!new_node.empty() && new_node != node) {
    for (auto& [stable, target] : links_) {
      if (target == node) target = new_node;
    }
    d->node = new_node;
  }
  if (d->present) {
    ++d->generation;
    releaseBuffers(*d);
  }
  d->present = true;
  resetDevice(*d);
}

int FakeKernel::usbReset(const std::string& node) {
  MutexLock lock(mu_);
  Device* d = find(node);
  if (!d || !d->present) return -ENODEV;
  ++d->generation;  // re-enumeration: every open fd is dead, settings are back to defaults
  releaseBuffers(*d);
  resetDevice(*d);
  return 0;
}

#define SACCADE_FAKE_FAULT(method, field)                   \
  void FakeKernel::method(const std::string& node, int n) { \
    MutexLock lock(mu_);                                    \
    if (Device* d = find(node)) d->field += n;              \
  }
SACCADE_FAKE_FAULT(errorBuffers, error_n)
SACCADE_FAKE_FAULT(dropFrames, drop_n)
SACCADE_FAKE_FAULT(truncateFrames, truncate_n)
SACCADE_FAKE_FAULT(oversizeFrames, oversize_n)
#undef SACCADE_FAKE_FAULT

void FakeKernel::failIo(const std::string& node) {
  MutexLock lock(mu_);
  if (Device* d = find(node)) d->io_error = true;
}

void FakeKernel::freeze(const std::string& node, bool survives_reopen) {
  MutexLock lock(mu_);
  if (Device* d = find(node)) {
    d->frozen = true;
    d->frozen_sticky = survives_reopen;
  }
}

void FakeKernel::clockFault(const std::string& node, ClockFault fault) {
  MutexLock lock(mu_);
  if (Device* d = find(node)) d->clock = fault;
}

void FakeKernel::eagainOnDqbuf(int n) {
  MutexLock lock(mu_);
  eagain_dqbuf_ += n;
}
void FakeKernel::eintrOnPoll(int n) {
  MutexLock lock(mu_);
  eintr_poll_ += n;
}
void FakeKernel::eintrOnIoctl(int n) {
  MutexLock lock(mu_);
  eintr_ioctl_ += n;
}

void FakeKernel::advance(std::int64_t ns) {
  MutexLock lock(mu_);
  now_ns_ += ns;
}

std::size_t FakeKernel::openFds() const {
  MutexLock lock(mu_);
  return fds_.size();
}
std::size_t FakeKernel::mappings() const {
  MutexLock lock(mu_);
  return mappings_.size();
}
std::size_t FakeKernel::allocatedBuffers(const std::string& node) const {
  MutexLock lock(mu_);
  const Device* d = find(node);
  return d ? d->bufs.size() : 0;
}
std::size_t FakeKernel::queuedBuffers(const std::string& node) const {
  MutexLock lock(mu_);
  const Device* d = find(node);
  return d ? d->queued.size() + d->done.size() : 0;
}
std::uint64_t FakeKernel::framesProduced(const std::string& node) const {
  MutexLock lock(mu_);
  const Device* d = find(node);
  return d ? d->produced : 0;
}
bool FakeKernel::streaming(const std::string& node) const {
  MutexLock lock(mu_);
  const Device* d = find(node);
  return d && d->streaming;
}
std::int32_t FakeKernel::controlValue(const std::string& node, std::uint32_t id) const {
  MutexLock lock(mu_);
  const Device* d = find(node);
  if (!d) return -1;
  auto it = d->controls.find(id);
  return it == d->controls.end() ? -1 : it->second.value;
}
std::uint64_t FakeKernel::opens() const {
  MutexLock lock(mu_);
  return opens_;
}

std::int64_t FakeKernel::nowLocked() const { return time_ == Time::Virtual ? now_ns_ : realMonotonic(); }

std::int64_t FakeKernel::monotonicNs() {
  MutexLock lock(mu_);
  return nowLocked();
}

int FakeKernel::realPath(const std::string& path, std::string& resolved) {
  MutexLock lock(mu_);
  std::string target = path;
  if (auto it = links_.find(path); it != links_.end()) target = it->second;
  const Device* d = find(target);
  if (!d || !d->present) return -ENOENT;  // udev removed the node and its links
  resolved = target;
  return 0;
}

int FakeKernel::open(const std::string& path, int /*flags*/) {
  MutexLock lock(mu_);
  Device* d = find(path);
  if (!d || !d->present) return -ENOENT;
  const int fd = next_fd_++;
  fds_[fd] = OpenFile{d, d->generation};
  ++opens_;
  return fd;
}

int FakeKernel::close(int fd) {
  MutexLock lock(mu_);
  auto it = fds_.find(fd);
  if (it == fds_.end()) return -EBADF;
  Device& d = *it->second.dev;
  // vb2 frees the queue when its owner closes (mappings keep their memory).
  if (it->second.generation == d.generation && d.owner_fd == fd) releaseBuffers(d);
  fds_.erase(it);
  return 0;
}

FakeKernel::Device* FakeKernel::live(int fd, int& err) const {
  auto it = fds_.find(fd);
  if (it == fds_.end()) {
    err = -EBADF;
    return nullptr;
  }
  Device* d = it->second.dev;
  if (!d->present || it->second.generation != d->generation) {
    err = -ENODEV;
    return nullptr;
  }
  return d;
}

void FakeKernel::encode(Device& d, const cv::Mat& scene) {
  cv::Mat sized;
  if (scene.cols == static_cast<int>(d.width) && scene.rows == static_cast<int>(d.height))
    sized = scene;
  else
    cv::resize(scene, sized, cv::Size(static_cast<int>(d.width), static_cast<int>(d.height)), 0, 0, cv::INTER_AREA);
  if (d.fourcc == V4L2_PIX_FMT_YUYV) {
    d.payload = toYuyv(sized, d.bpl);
  } else {
    cv::imencode(".jpg", sized, d.payload, {cv::IMWRITE_JPEG_QUALITY, d.spec.jpeg_quality});
  }
}

void FakeKernel::pump(Device& d) {
  if (!d.streaming || !d.present) return;
  const std::int64_t now = nowLocked();
  const auto period = static_cast<std::int64_t>(std::llround(kNs / d.fps));
  while (d.next_frame_ns <= now) {
    const std::int64_t t = d.next_frame_ns;
    d.next_frame_ns += period;
    if (d.frozen) continue;  // the sensor delivers nothing; the sequence does not move either
    const std::uint32_t seq = d.sequence++;
    if (d.drop_n > 0) {
      --d.drop_n;
      continue;
    }
    if (d.queued.empty()) continue;  // no buffer: the driver drops the frame (sequence moved)
    const std::uint32_t idx = d.queued.front();
    d.queued.pop_front();
    Buffer& b = *d.bufs[idx];
    if (d.spec.render) {
      cv::Mat bgr;
      d.spec.render(t, bgr);
      if (!bgr.empty()) encode(d, bgr);
    }
    const std::size_t n = std::min(b.mem.size(), d.payload.size());
    std::memcpy(b.mem.data(), d.payload.data(), n);
    std::uint32_t used = static_cast<std::uint32_t>(n);
    std::uint32_t flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_TSTAMP_SRC_EOF;
    if (d.error_n > 0) {
      --d.error_n;
      flags |= V4L2_BUF_FLAG_ERROR;
      used /= 3;
    } else if (d.truncate_n > 0) {
      --d.truncate_n;
      used /= 2;
    } else if (d.oversize_n > 0) {
      --d.oversize_n;
      used = b.meta.length + 4096;
    }
    std::int64_t ts = t;
    switch (d.clock) {
      case ClockFault::None:
        break;
      case ClockFault::RealtimeValues:
        ts = t + kRealtimeOffsetNs;
        break;
      case ClockFault::UnknownClock:
        flags = (flags & ~V4L2_BUF_FLAG_TIMESTAMP_MASK) | V4L2_BUF_FLAG_TIMESTAMP_UNKNOWN;
        break;
      case ClockFault::Zero:
        ts = 0;
        break;
    }
    b.meta.bytesused = used;
    b.meta.flags = flags;
    b.meta.sequence = seq;
    b.meta.field = V4L2_FIELD_NONE;
    b.meta.timestamp.tv_sec = ts / kNs;
    b.meta.timestamp.tv_usec = (ts % kNs) / 1000;
    b.state = Buffer::State::Done;
    d.done.push_back(idx);
    ++d.produced;
  }
}

short FakeKernel::revents(const pollfd& p) {
  if (p.fd < 0) return 0;
  auto it = fds_.find(p.fd);
  if (it == fds_.end()) {
    // Not ours (the camera's stop eventfd): ask the real kernel, without waiting.
    pollfd q = p;
    q.revents = 0;
    return ::poll(&q, 1, 0) > 0 ? q.revents : 0;
  }
  Device& d = *it->second.dev;
  if (!d.present || it->second.generation != d.generation) return POLLERR | POLLHUP | POLLPRI;
  pump(d);
  if (d.io_error) return POLLERR;
  if (!d.streaming) return POLLERR;  // vb2: polling a queue that is off
  if (!d.done.empty()) return (POLLIN | POLLRDNORM) & p.events ? (POLLIN | POLLRDNORM) : 0;
  if (d.queued.empty()) return POLLERR;  // nothing queued: nothing will come
  return 0;
}

std::int64_t FakeKernel::nextFrameAt(const pollfd* fds, std::size_t n) const {
  std::int64_t next = INT64_MAX;
  for (std::size_t i = 0; i < n; ++i) {
    auto it = fds_.find(fds[i].fd);
    if (it == fds_.end()) continue;
    const Device& d = *it->second.dev;
    if (d.present && d.streaming && !d.frozen && it->second.generation == d.generation) {
      next = std::min(next, d.next_frame_ns);
    }
  }
  return next;
}

int FakeKernel::poll(struct pollfd* fds, std::size_t nfds, int timeout_ms) {
  MutexLock lock(mu_);
  if (eintr_poll_ > 0) {
    --eintr_poll_;
    return -EINTR;
  }
  if (timeout_ms < 0) return -EINVAL;  // the camera never waits forever; catch it if it tries
  const std::int64_t end = nowLocked() + static_cast<std::int64_t>(timeout_ms) * 1'000'000;
  for (;;) {
    int ready = 0;
    for (std::size_t i = 0; i < nfds; ++i) {
      fds[i].revents = revents(fds[i]);
      ready += fds[i].revents != 0;
    }
    const std::int64_t now = nowLocked();
    if (ready > 0 || now >= end) return ready;
    const std::int64_t until = std::min(end, nextFrameAt(fds, nfds));
    if (time_ == Time::Virtual) {
      now_ns_ = std::max(now_ns_, until);
      continue;
    }
    // Real time: sleep in the real kernel on the fds that are not ours (wakes on a stop request).
    std::vector<pollfd> foreign;
    for (std::size_t i = 0; i < nfds; ++i) {
      if (fds[i].fd >= 0 && !fds_.count(fds[i].fd)) foreign.push_back(fds[i]);
    }
    const int ms = static_cast<int>(std::max<std::int64_t>(1, (until - now + 999'999) / 1'000'000));
    lock.native().unlock();
    ::poll(foreign.data(), foreign.size(), ms);
    lock.native().lock();
  }
}

int FakeKernel::mmap(int fd, std::size_t length, std::int64_t offset, void** addr) {
  MutexLock lock(mu_);
  int err = 0;
  Device* d = live(fd, err);
  if (!d) return err;
  for (const auto& b : d->bufs) {
    if (b->offset == offset) {
      if (length == 0 || length > b->mem.size()) return -EINVAL;
      ++b->maps;
      void* p = b->mem.data();
      if (mappings_.count(p)) return -EEXIST;  // one mapping per buffer keeps the bookkeeping exact
      mappings_[p] = Mapping{b, length};
      *addr = p;
      return 0;
    }
  }
  return -EINVAL;
}

int FakeKernel::munmap(void* addr, std::size_t length) {
  MutexLock lock(mu_);
  auto it = mappings_.find(addr);
  if (it == mappings_.end() || it->second.length != length) return -EINVAL;
  --it->second.buffer->maps;
  mappings_.erase(it);
  return 0;
}

int FakeKernel::ioctl(int fd, unsigned long request, void* arg) {
  MutexLock lock(mu_);
  if (eintr_ioctl_ > 0) {
    --eintr_ioctl_;
    return -EINTR;
  }
  return ioctlLocked(fd, request, arg);
}

int FakeKernel::ioctlQueryCap(const Device& d, void* arg) {
  auto* c = static_cast<v4l2_capability*>(arg);
  *c = v4l2_capability{};
  std::snprintf(reinterpret_cast<char*>(c->driver), sizeof c->driver, "fakeuvc");
  std::snprintf(reinterpret_cast<char*>(c->card), sizeof c->card, "%s", d.spec.card.c_str());
  std::snprintf(reinterpret_cast<char*>(c->bus_info), sizeof c->bus_info, "usb-fake-%s", d.node.c_str());
  c->capabilities = d.spec.capabilities | V4L2_CAP_DEVICE_CAPS;
  c->device_caps = d.spec.capabilities;
  return 0;
}

int FakeKernel::ioctlEnumFormat(const Device& d, void* arg) {
  auto* f = static_cast<v4l2_fmtdesc*>(arg);
  if (f->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || f->index >= d.spec.formats.size()) return -EINVAL;
  f->pixelformat = d.spec.formats[f->index];
  f->flags = f->pixelformat == V4L2_PIX_FMT_MJPEG ? V4L2_FMT_FLAG_COMPRESSED : 0;
  return 0;
}

int FakeKernel::ioctlFormat(Device& d, unsigned long request, void* arg) {
  auto* f = static_cast<v4l2_format*>(arg);
  if (f->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return -EINVAL;
  if (request != VIDIOC_G_FMT) {
    if (request == VIDIOC_S_FMT && !d.bufs.empty()) return -EBUSY;  // vb2: format fixed by buffers
    auto& p = f->fmt.pix;
    // Like UVC: an unknown format becomes the first one, the size the nearest supported.
    const bool known = std::find(d.spec.formats.begin(), d.spec.formats.end(), p.pixelformat) != d.spec.formats.end();
    const std::uint32_t fmt = known ? p.pixelformat : d.spec.formats.front();
    auto best = d.spec.sizes.front();
    std::int64_t best_dist = INT64_MAX;
    for (const auto& s : d.spec.sizes) {
      const std::int64_t dist = std::llabs(static_cast<std::int64_t>(s.first) - p.width) +
                                std::llabs(static_cast<std::int64_t>(s.second) - p.height);
      if (dist < best_dist) best_dist = dist, best = s;
    }
    if (request == VIDIOC_S_FMT) {
      d.fourcc = fmt;
      d.width = best.first;
      d.height = best.second;
      d.bpl = fmt == V4L2_PIX_FMT_YUYV ? 2 * d.width + d.spec.yuyv_row_padding : 0;
      d.sizeimage = fmt == V4L2_PIX_FMT_YUYV ? d.bpl * d.height : d.width * d.height * 2;
    }
    p.pixelformat = fmt;
    p.width = best.first;
    p.height = best.second;
  }
  auto& p = f->fmt.pix;
  if (request != VIDIOC_TRY_FMT) {
    p.pixelformat = d.fourcc;
    p.width = d.width;
    p.height = d.height;
  }
  p.field = V4L2_FIELD_NONE;
  p.bytesperline = p.pixelformat == V4L2_PIX_FMT_YUYV ? 2 * p.width + d.spec.yuyv_row_padding : 0;
  p.sizeimage = p.pixelformat == V4L2_PIX_FMT_YUYV ? p.bytesperline * p.height : p.width * p.height * 2;
  p.colorspace = V4L2_COLORSPACE_SRGB;
  return 0;
}

int FakeKernel::ioctlStreamParm(Device& d, unsigned long request, void* arg) {
  auto* s = static_cast<v4l2_streamparm*>(arg);
  if (s->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return -EINVAL;
  if (!d.spec.timeperframe) return -ENOTTY;
  if (request == VIDIOC_S_PARM) {
    if (d.streaming) return -EBUSY;
    const auto& t = s->parm.capture.timeperframe;
    if (t.numerator > 0 && t.denominator > 0) {
      const double want = static_cast<double>(t.denominator) / t.numerator;
      double best = d.spec.fps.front();
      for (double f : d.spec.fps) {
        if (std::abs(f - want) < std::abs(best - want)) best = f;
      }
      d.fps = best;
    }
  }
  s->parm.capture = v4l2_captureparm{};
  s->parm.capture.capability = V4L2_CAP_TIMEPERFRAME;
  s->parm.capture.timeperframe.numerator = 1000;
  s->parm.capture.timeperframe.denominator = static_cast<std::uint32_t>(std::lround(d.fps * 1000));
  return 0;
}

int FakeKernel::ioctlQueryControl(const Device& d, void* arg) {
  auto* q = static_cast<v4l2_queryctrl*>(arg);
  auto it = d.controls.find(q->id);
  if (it == d.controls.end()) return -EINVAL;
  const std::uint32_t id = q->id;
  *q = v4l2_queryctrl{};
  q->id = id;
  q->type = id == V4L2_CID_EXPOSURE_AUTO ? V4L2_CTRL_TYPE_MENU : V4L2_CTRL_TYPE_INTEGER;
  q->minimum = it->second.minimum;
  q->maximum = it->second.maximum;
  q->step = it->second.step;
  q->default_value = it->second.default_value;
  return 0;
}

int FakeKernel::ioctlControl(Device& d, unsigned long request, void* arg) {
  auto* c = static_cast<v4l2_control*>(arg);
  auto it = d.controls.find(c->id);
  if (it == d.controls.end()) return -EINVAL;
  if (request == VIDIOC_G_CTRL) {
    c->value = it->second.value;
    return 0;
  }
  if (c->value < it->second.minimum || c->value > it->second.maximum) return -ERANGE;
  // UVC refuses manual values while the matching automatic mode runs.
  auto autoOn = [&](std::uint32_t id, std::int32_t manual) {
    auto a = d.controls.find(id);
    return a != d.controls.end() && a->second.value != manual;
  };
  if (c->id == V4L2_CID_EXPOSURE_ABSOLUTE && autoOn(V4L2_CID_EXPOSURE_AUTO, V4L2_EXPOSURE_MANUAL)) return -EACCES;
  if (c->id == V4L2_CID_WHITE_BALANCE_TEMPERATURE && autoOn(V4L2_CID_AUTO_WHITE_BALANCE, 0)) return -EACCES;
  if (c->id == V4L2_CID_GAIN && autoOn(V4L2_CID_AUTOGAIN, 0)) return -EACCES;
  it->second.value = c->value;
  return 0;
}

int FakeKernel::ioctlRequestBuffers(Device& d, int fd, bool owner_ok, void* arg) {
  auto* r = static_cast<v4l2_requestbuffers*>(arg);
  if (r->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || r->memory != V4L2_MEMORY_MMAP) return -EINVAL;
  if (!owner_ok) return -EBUSY;
  if (d.streaming) return -EBUSY;
  for (const auto& b : d.bufs) {
    if (b->maps > 0) return -EBUSY;  // still mapped: userspace must munmap first
  }
  releaseBuffers(d);
  if (r->count == 0) return 0;
  r->count = std::min(r->count, d.spec.max_buffers);
  const std::uint32_t len = (d.sizeimage + kPage - 1) / kPage * kPage;
  for (std::uint32_t i = 0; i < r->count; ++i) {
    auto b = std::make_shared<Buffer>();
    b->mem.assign(len, 0);
    b->offset = i * len;
    b->meta.index = i;
    b->meta.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b->meta.memory = V4L2_MEMORY_MMAP;
    b->meta.length = len;
    b->meta.m.offset = b->offset;
    d.bufs.push_back(std::move(b));
  }
  d.owner_fd = fd;
  return 0;
}

int FakeKernel::ioctlBuffer(Device& d, unsigned long request, bool owner_ok, void* arg) {
  auto* b = static_cast<v4l2_buffer*>(arg);
  if (b->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || b->memory != V4L2_MEMORY_MMAP) return -EINVAL;
  if (!owner_ok || d.bufs.empty()) return -EINVAL;
  if (request == VIDIOC_DQBUF) {
    if (!d.streaming) return -EINVAL;
    if (d.io_error) return -EIO;
    if (eagain_dqbuf_ > 0) {
      --eagain_dqbuf_;
      return -EAGAIN;
    }
    pump(d);
    if (d.done.empty()) return -EAGAIN;
    Buffer& buf = *d.bufs[d.done.front()];
    d.done.pop_front();
    buf.state = Buffer::State::User;
    *b = buf.meta;
    return 0;
  }
  if (b->index >= d.bufs.size()) return -EINVAL;
  Buffer& buf = *d.bufs[b->index];
  if (request == VIDIOC_QUERYBUF) {
    *b = buf.meta;
    b->flags = buf.state == Buffer::State::Queued ? V4L2_BUF_FLAG_QUEUED
               : buf.state == Buffer::State::Done ? V4L2_BUF_FLAG_DONE
                                                  : 0;
    if (buf.maps > 0) b->flags |= V4L2_BUF_FLAG_MAPPED;
    return 0;
  }
  if (buf.state != Buffer::State::User) return -EINVAL;  // queued twice
  buf.state = Buffer::State::Queued;
  d.queued.push_back(b->index);
  return 0;
}

int FakeKernel::ioctlStream(Device& d, unsigned long request, bool owner_ok, void* arg) {
  if (*static_cast<int*>(arg) != V4L2_BUF_TYPE_VIDEO_CAPTURE) return -EINVAL;
  if (!owner_ok || d.bufs.empty()) return -EINVAL;
  if (request == VIDIOC_STREAMOFF) {
    d.streaming = false;
    d.io_error = false;
    for (const auto& b : d.bufs) b->state = Buffer::State::User;
    d.queued.clear();
    d.done.clear();
    return 0;
  }
  if (d.streaming) return 0;
  d.streaming = true;
  d.sequence = 0;
  if (!d.frozen_sticky) d.frozen = false;  // STREAMOFF/ON unsticks most frozen UVC cameras
  d.next_frame_ns = nowLocked() + d.spec.phase_ns + static_cast<std::int64_t>(std::llround(kNs / d.fps));
  cv::Mat scene = d.spec.scene;
  if (d.spec.render) return 0;  // encoded frame by frame in pump()
  if (scene.empty()) {
    scene.create(static_cast<int>(d.height), static_cast<int>(d.width), CV_8UC3);
    for (int y = 0; y < scene.rows; ++y) {
      for (int x = 0; x < scene.cols; ++x) {
        scene.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<std::uint8_t>(x * 255 / scene.cols),
                                              static_cast<std::uint8_t>(y * 255 / scene.rows), 128);
      }
    }
  }
  encode(d, scene);
  return 0;
}

int FakeKernel::ioctlLocked(int fd, unsigned long request, void* arg) {
  int err = 0;
  Device* dp = live(fd, err);
  if (!dp) return err;
  Device& d = *dp;
  const bool owner_ok = d.owner_fd == -1 || d.owner_fd == fd;
  switch (request) {
    case VIDIOC_QUERYCAP:
      return ioctlQueryCap(d, arg);
    case VIDIOC_ENUM_FMT:
      return ioctlEnumFormat(d, arg);
    case VIDIOC_G_FMT:
    case VIDIOC_S_FMT:
    case VIDIOC_TRY_FMT:
      return ioctlFormat(d, request, arg);
    case VIDIOC_G_PARM:
    case VIDIOC_S_PARM:
      return ioctlStreamParm(d, request, arg);
    case VIDIOC_QUERYCTRL:
      return ioctlQueryControl(d, arg);
    case VIDIOC_G_CTRL:
    case VIDIOC_S_CTRL:
      return ioctlControl(d, request, arg);
    case VIDIOC_REQBUFS:
      return ioctlRequestBuffers(d, fd, owner_ok, arg);
    case VIDIOC_QUERYBUF:
    case VIDIOC_QBUF:
    case VIDIOC_DQBUF:
      return ioctlBuffer(d, request, owner_ok, arg);
    case VIDIOC_STREAMON:
    case VIDIOC_STREAMOFF:
      return ioctlStream(d, request, owner_ok, arg);
    default:
      return -ENOTTY;
  }
}

}  // namespace saccade::camera::fake
