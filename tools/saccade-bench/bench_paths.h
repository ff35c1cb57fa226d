// Where saccade-bench's default files are: an installed saccade-bench takes the files installed
// beside it, <prefix>/share/saccade with <prefix> the folder above the executable's bin/
// (docs/packaging.md); one in a build tree (which has no share/saccade) takes the source tree's.
// Reentrant.
#pragma once

#include <filesystem>
#include <string>
#include <system_error>

namespace saccade::bench {

// source_rel: the file inside the source tree (config/scenes/default.yaml); installed_rel: the
// same file under <prefix>/share/saccade (scenes/default.yaml). When neither exists, the source
// path, so that the error names a file.
inline std::string defaultFile(const std::string& source_rel, const std::string& installed_rel) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path installed = exe.parent_path().parent_path() / "share" / "saccade" / installed_rel;
    if (fs::exists(installed, ec)) return installed.string();
  }
  return (fs::path(SACCADE_SOURCE_DIR) / source_rel).string();
}

inline std::string defaultScene() { return defaultFile("config/scenes/default.yaml", "scenes/default.yaml"); }
// The image of the perf benchmarks (640 x 480, tests/data/stuff.jpg).
inline std::string benchImage() { return defaultFile("tests/data/stuff.jpg", "images/stuff.jpg"); }

}  // namespace saccade::bench
