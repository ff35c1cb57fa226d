// Where the daemon writes files for a client (snapshot, saccaded --output): a folder descriptor
// and the rights of whoever asked. Files are created only through the descriptor (openat with
// O_CREAT | O_EXCL | O_NOFOLLOW, then renameat over the name), so a symlink planted under a
// file name is replaced, never followed, and only where the client itself could write (issue 18).
// Pure functions over descriptors; thread-safe.
#pragma once

#include <string>
#include <vector>

#include <sys/types.h>

#include "common/error.h"
#include "control/unique_fd.h"

namespace saccade::daemon {

// Whose rights a write uses: a client's (SO_PEERCRED and SO_PEERGROUPS) or the daemon's own.
struct Peer {
  uid_t uid = 0;
  gid_t gid = 0;
  std::vector<gid_t> groups;  // supplementary groups
  static Peer self();         // the daemon's effective uid, gid and groups
};

struct OutputDir {
  int fd = -1;        // an open folder (O_DIRECTORY); not owned
  std::string shown;  // its name as the client gave it, for messages
  Peer peer;
  std::vector<std::string> only;  // not empty: a snapshot writes only these names (`view`)
  // A client's folder (snapshot, view): a write that fails there is the client's error, answered
  // io_error, and no fault of the search (issue 27).
  bool client = false;
};

// Ok when peer may create and replace files in the open folder dirfd by its mode bits (root
// always may); else permission_denied, why not, naming the folder as shown.
Status peerMayWrite(int dirfd, const Peer& peer, const std::string& shown);

// Opens path as a folder for the daemon's own use (saccaded --output, a path from a client whose
// rights are the daemon's): creates it where missing, refuses a path that is not a folder
// (not_found).
Status openOwnDir(const std::string& path, UniqueFd& out);

// Writes bytes as `name` (one path component) inside dir, with the peer's right to replace an
// existing entry checked as the kernel would for the peer (the sticky bit included). The file is
// written beside the name first and renamed over it once complete; a partial file is removed.
// When the daemon is root, the file is given to the peer. inject_enospc fails the write half way
// with ENOSPC (fault injection). "" or the error.
std::string writeFileAt(const OutputDir& dir, const std::string& name, const std::vector<unsigned char>& bytes,
                        bool inject_enospc = false);

}  // namespace saccade::daemon
