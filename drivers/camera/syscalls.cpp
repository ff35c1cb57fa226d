// LinuxSyscalls: libc, -errno, nothing else.
#include "camera/syscalls.h"

#include <fcntl.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdlib>
#include <memory>

namespace saccade::camera {

int LinuxSyscalls::open(const std::string& path, int flags) {
  const int fd = ::open(path.c_str(), flags);
  return fd < 0 ? -errno : fd;
}

int LinuxSyscalls::close(int fd) { return ::close(fd) < 0 ? -errno : 0; }

int LinuxSyscalls::ioctl(int fd, unsigned long request, void* arg) {
  const int rc = ::ioctl(fd, request, arg);
  return rc < 0 ? -errno : rc;
}

int LinuxSyscalls::mmap(int fd, std::size_t length, std::int64_t offset, void** addr) {
  void* p = ::mmap(nullptr, length, PROT_READ | PROT_WRITE, MAP_SHARED, fd, static_cast<off_t>(offset));
  if (p == MAP_FAILED) return -errno;
  *addr = p;
  return 0;
}

int LinuxSyscalls::munmap(void* addr, std::size_t length) { return ::munmap(addr, length) < 0 ? -errno : 0; }

int LinuxSyscalls::poll(struct pollfd* fds, std::size_t nfds, int timeout_ms) {
  const int rc = ::poll(fds, static_cast<nfds_t>(nfds), timeout_ms);
  return rc < 0 ? -errno : rc;
}

int LinuxSyscalls::realPath(const std::string& path, std::string& resolved) {
  std::unique_ptr<char, decltype(&std::free)> p(::realpath(path.c_str(), nullptr), &std::free);
  if (!p) return -errno;
  resolved = p.get();
  return 0;
}

std::int64_t LinuxSyscalls::monotonicNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

Syscalls& linuxSyscalls() {
  static LinuxSyscalls instance;
  return instance;
}

}  // namespace saccade::camera
