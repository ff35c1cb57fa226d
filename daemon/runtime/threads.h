// The one table of saccaded's threads: name, SCHED_FIFO priority (when realtime is on), the
// depth of the queue that feeds it, and whether it is CPU-bound. Constants only; thread-safe.
#pragma once

#include <array>
#include <string_view>

namespace saccade::daemon {

struct ThreadSpec {
  std::string_view name;  // pthread name (<= 15 characters); pool workers get "-<n>" appended
  int priority;           // SCHED_FIFO priority 1..99 when threads.realtime is on
  int queue_depth;        // capacity of the thread's input queue
  bool compute;           // CPU-bound (SIFT, saliency): runs at threads.compute_nice unless realtime
  std::string_view role;
  // How long the thread may go without a heartbeat inside one call it cannot interrupt, beyond
  // threads.heartbeat_timeout_s (0: no longer). The supervisor reports it stale only after that.
  double max_silence_s = 0;
};

inline constexpr int kMaxSaliencyWorkers = 16;

// Ordered by start-up: consumers before producers, the control server last (as chrony opens its
// command socket last). Shutdown runs the table backwards. The last three are started on demand
// (a recording, the first picture of a search, a search request) through the same ThreadGroup,
// watched like the others while they run, and finished when their task ends.
inline constexpr std::array<ThreadSpec, 11> kThreads{{
    {"controller", 50, 128, false, "runs the search state machine; owns all search state"},
    {"verifier", 30, 4, true, "SIFT verification of telephoto frames against the sample"},
    {"ptu", 70, 4, false, "PTU moves and the stabilisation wait; reports settled"},
    {"saliency", 40, 8, true, "saliency worker pool (saliency-0 .. saliency-N-1), shares one job queue"},
    {"tele-grab", 55, 1, false, "telephoto grabber into a latest-frame slot"},
    {"grab", 60, 4, false, "wide-angle stereo pair grabber"},
    {"live", 10, 1, true, "live stream: false colour and JPEG encoding of the frames viewers subscribe to"},
    {"control", 20, 256, false, "control server: UNIX socket, JSON lines, one epoll loop"},
    {"recorder", 5, 512, false, "ROS bag writer of a recording (nice 10), started per recording"},
    {"pictures", 5, 8, false, "PNG encoding and writing into search.output_dir, started with the first picture"},
    // One SIFT call over the sample: 9 s for 3072 x 2304 (7 Mpx) on the 2-core development
    // machine; verify.max_sample_pixels bounds the sample (docs/config.md).
    {"sample-prep", 5, 1, true, "the SIFT features of a search request's sample, one thread per request", 60.0},
}};

constexpr const ThreadSpec& threadSpec(std::string_view name) {
  for (const auto& t : kThreads) {
    if (t.name == name) return t;
  }
  return kThreads[0];
}

// True for a table name or a pool worker name ("saliency-3").
constexpr bool isThreadName(std::string_view name) {
  for (const auto& t : kThreads) {
    if (name == t.name) return true;
  }
  if (name.substr(0, 9) == "saliency-" && name.size() > 9) {
    for (char c : name.substr(9)) {
      if (c < '0' || c > '9') return false;
    }
    return true;
  }
  return false;
}

}  // namespace saccade::daemon
