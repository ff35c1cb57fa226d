// Writing a client's files through a folder descriptor.
#include "output/output_dir.h"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <system_error>

#include <fcntl.h>
#include <grp.h>
#include <stdio.h>
#include <sys/stat.h>
#include <unistd.h>

namespace saccade::daemon {

namespace {

bool inGroup(const Peer& p, gid_t g) {
  return p.gid == g || std::find(p.groups.begin(), p.groups.end(), g) != p.groups.end();
}

// The permission bits that apply to peer for a file of this owner and group.
mode_t classBits(const struct stat& st, const Peer& p) {
  if (st.st_uid == p.uid) return (st.st_mode >> 6) & 7;
  if (inGroup(p, st.st_gid)) return (st.st_mode >> 3) & 7;
  return st.st_mode & 7;
}

std::atomic<unsigned> g_serial{0};

}  // namespace

Peer Peer::self() {
  Peer p;
  p.uid = ::geteuid();
  p.gid = ::getegid();
  const int n = ::getgroups(0, nullptr);
  if (n > 0) {
    p.groups.resize(static_cast<std::size_t>(n));
    const int got = ::getgroups(n, p.groups.data());
    p.groups.resize(got > 0 ? static_cast<std::size_t>(got) : 0);
  }
  return p;
}

Status peerMayWrite(int dirfd, const Peer& peer, const std::string& shown) {
  struct stat st {};
  if (::fstat(dirfd, &st) != 0) return fail(ErrorCode::PermissionDenied, shown + ": " + std::strerror(errno));
  if (!S_ISDIR(st.st_mode)) return fail(ErrorCode::PermissionDenied, shown + " is not a folder");
  if (peer.uid == 0) return Ok{};
  if ((classBits(st, peer) & 3) != 3) return fail(ErrorCode::PermissionDenied, "you may not write into " + shown);
  return Ok{};
}

Status openOwnDir(const std::string& path, UniqueFd& out) {
  std::error_code ec;
  std::filesystem::create_directories(path, ec);
  if (ec) return fail(ErrorCode::NotFound, "cannot create " + path + ": " + ec.message());
  const int fd = ::open(path.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return fail(ErrorCode::NotFound, "cannot open " + path + ": " + std::strerror(errno));
  out.reset(fd);
  return Ok{};
}

std::string writeFileAt(const OutputDir& dir, const std::string& name, const std::vector<unsigned char>& bytes,
                        bool inject_enospc) {
  if (name.empty() || name.find('/') != std::string::npos || name == "." || name == "..")
    return "not a file name: " + name;
  struct stat dst {};
  if (::fstat(dir.fd, &dst) != 0 || !S_ISDIR(dst.st_mode)) return dir.shown + " is not a folder";
  // Replacing an entry is deleting it: in a sticky folder (/tmp) only the entry's owner, the
  // folder's owner or root may, and a folder is never replaced.
  struct stat old {};
  if (::fstatat(dir.fd, name.c_str(), &old, AT_SYMLINK_NOFOLLOW) == 0) {
    if (S_ISDIR(old.st_mode)) return name + " is a folder";
    if ((dst.st_mode & S_ISVTX) && dir.peer.uid != 0 && old.st_uid != dir.peer.uid && dst.st_uid != dir.peer.uid)
      return name + " exists and belongs to another user";
  }
  const std::string tmp =
      ".saccade-" + std::to_string(::getpid()) + "-" + std::to_string(g_serial.fetch_add(1)) + ".tmp";
  const int fd = ::openat(dir.fd, tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (fd < 0) return std::strerror(errno);
  // An injected full disk takes the first half, as a real one fills up part way through a file.
  const std::size_t limit = inject_enospc ? bytes.size() / 2 : bytes.size();
  std::size_t done = 0;
  int err = 0;
  while (done < limit) {
    const ssize_t n = ::write(fd, bytes.data() + done, limit - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      err = errno;
      break;
    }
    done += static_cast<std::size_t>(n);
  }
  if (err == 0 && inject_enospc) err = ENOSPC;
  if (err == 0 && ::geteuid() == 0 && dir.peer.uid != 0 && ::fchown(fd, dir.peer.uid, dir.peer.gid) != 0) err = errno;
  if (::close(fd) != 0 && err == 0) err = errno;
  if (err == 0 && ::renameat(dir.fd, tmp.c_str(), dir.fd, name.c_str()) != 0) err = errno;
  if (err != 0) {
    ::unlinkat(dir.fd, tmp.c_str(), 0);
    return std::strerror(err) + std::string(inject_enospc ? " (injected)" : "");
  }
  return "";
}

}  // namespace saccade::daemon
