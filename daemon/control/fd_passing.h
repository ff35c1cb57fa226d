// Sending a request line with a descriptor beside it (SCM_RIGHTS), as saccadectl does for the
// sample it opened and the folder a snapshot goes to (docs/protocol.md, "Descriptors"). The
// descriptor rides on the first byte of the line. Header-only so that clients need no library.
#pragma once

#include <cerrno>
#include <cstddef>
#include <cstring>

#include <sys/socket.h>

namespace saccade::daemon {

// Sends all of data on the stream socket sock, with fd attached to its first byte (fd < 0: none).
// Returns false with errno set when the socket fails.
inline bool sendWithFd(int sock, const char* data, std::size_t size, int fd) {
  std::size_t off = 0;
  while (off < size) {
    iovec iov{const_cast<char*>(data + off), size - off};
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(int))] = {};
    if (off == 0 && fd >= 0) {
      msg.msg_control = control;
      msg.msg_controllen = sizeof(control);
      cmsghdr* h = CMSG_FIRSTHDR(&msg);
      h->cmsg_level = SOL_SOCKET;
      h->cmsg_type = SCM_RIGHTS;
      h->cmsg_len = CMSG_LEN(sizeof(int));
      std::memcpy(CMSG_DATA(h), &fd, sizeof(int));
    }
    const ssize_t n = ::sendmsg(sock, &msg, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    off += static_cast<std::size_t>(n);
  }
  return true;
}

}  // namespace saccade::daemon
