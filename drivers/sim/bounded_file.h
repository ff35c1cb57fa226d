// Reading a file that a configuration names (issue 27): "an existing file" must also be a regular
// file of a bounded size, or `--check-config` on `sim.scene: /dev/zero` grew to 8.4 GB and one on a
// FIFO never ended. The open does not wait (O_NONBLOCK: a FIFO without a writer, a device), only a
// regular file is read, and never more than max_bytes. Symbolic links are followed: the operator
// names these files. Thread-safe.
#pragma once

#include <cerrno>
#include <cstddef>
#include <cstring>
#include <string>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace saccade::sim {

inline constexpr std::size_t kMaxSceneBytes = std::size_t{4} << 20;    // a scene's YAML
inline constexpr unsigned long long kMaxSceneImageBytes = 1ULL << 30;  // one image a scene names

// The kind of a file that is not a regular one, in words.
inline const char* fileKind(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

// Reads path into out; "" when read, else why not ("no such file", "a FIFO, not a regular file",
// "larger than 4194304 bytes").
inline std::string readBoundedFile(const std::string& path, std::size_t max_bytes, std::string& out) {
  out.clear();
  if (path.find('\0') != std::string::npos) return "the path contains a NUL character";
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) return errno == ENOENT ? "no such file" : std::string("cannot open: ") + std::strerror(errno);
  struct stat st {};
  std::string err;
  if (::fstat(fd, &st) != 0) {
    err = std::string("cannot stat: ") + std::strerror(errno);
  } else if (!S_ISREG(st.st_mode)) {
    err = std::string(fileKind(st.st_mode)) + ", not a regular file";
  } else if (static_cast<unsigned long long>(st.st_size) > max_bytes) {
    err = "larger than " + std::to_string(max_bytes) + " bytes";
  } else {
    char buf[65536];
    for (;;) {
      const ssize_t n = ::read(fd, buf, sizeof(buf));
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) {
        err = std::string("cannot read: ") + std::strerror(errno);
        break;
      }
      if (n == 0) break;
      if (out.size() + static_cast<std::size_t>(n) > max_bytes) {  // it grew while read
        err = "larger than " + std::to_string(max_bytes) + " bytes";
        break;
      }
      out.append(buf, static_cast<std::size_t>(n));
    }
  }
  ::close(fd);
  if (!err.empty()) out.clear();
  return err;
}

// Whether path is a regular file of at most max_bytes (no read); "" when it is, else why not.
inline std::string checkRegularFile(const std::string& path, unsigned long long max_bytes) {
  struct stat st {};
  if (path.find('\0') != std::string::npos) return "the path contains a NUL character";
  if (::stat(path.c_str(), &st) != 0)
    return errno == ENOENT ? "no such file" : std::string("cannot stat: ") + std::strerror(errno);
  if (!S_ISREG(st.st_mode)) return std::string(fileKind(st.st_mode)) + ", not a regular file";
  if (static_cast<unsigned long long>(st.st_size) > max_bytes)
    return "larger than " + std::to_string(max_bytes) + " bytes";
  return "";
}

}  // namespace saccade::sim
