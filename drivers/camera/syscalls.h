// The one seam between the V4L2 camera and the kernel: every syscall it makes goes through here,
// so tests swap in a fake kernel (fake_kernel.h). Each call returns -errno and logs nothing.
// Thread-safety: LinuxSyscalls is stateless and reentrant; implementations must be thread-safe.
#pragma once

#include <poll.h>

#include <cstddef>
#include <cstdint>
#include <string>

namespace saccade::camera {

class Syscalls {
 public:
  virtual ~Syscalls() = default;
  // open(2): fd >= 0 or -errno.
  virtual int open(const std::string& path, int flags) = 0;
  virtual int close(int fd) = 0;
  // ioctl(2): 0 (or the ioctl's non-negative result) or -errno.
  virtual int ioctl(int fd, unsigned long request, void* arg) = 0;
  // mmap(2) of a device buffer, PROT_READ|PROT_WRITE, MAP_SHARED: 0 and *addr, or -errno.
  virtual int mmap(int fd, std::size_t length, std::int64_t offset, void** addr) = 0;
  virtual int munmap(void* addr, std::size_t length) = 0;
  // poll(2): number of ready fds, 0 on timeout, or -errno.
  virtual int poll(struct pollfd* fds, std::size_t nfds, int timeout_ms) = 0;
  // realpath(3) of a stable name (/dev/v4l/by-id/...): 0 and resolved, or -errno.
  virtual int realPath(const std::string& path, std::string& resolved) = 0;
  // clock_gettime(CLOCK_MONOTONIC), the clock V4L2 buffer timestamps are checked against.
  virtual std::int64_t monotonicNs() = 0;
};

// The real kernel, over libc.
class LinuxSyscalls final : public Syscalls {
 public:
  int open(const std::string& path, int flags) override;
  int close(int fd) override;
  int ioctl(int fd, unsigned long request, void* arg) override;
  int mmap(int fd, std::size_t length, std::int64_t offset, void** addr) override;
  int munmap(void* addr, std::size_t length) override;
  int poll(struct pollfd* fds, std::size_t nfds, int timeout_ms) override;
  int realPath(const std::string& path, std::string& resolved) override;
  std::int64_t monotonicNs() override;
};

// A process-wide LinuxSyscalls (stateless, so one is enough).
Syscalls& linuxSyscalls();

}  // namespace saccade::camera
