// Hot-path fault counters (counted, not logged each time), readable in `saccadectl status`.
// Every field is a relaxed atomic: thread-safe.
#pragma once

#include <atomic>
#include <cstdint>

#include <nlohmann/json.hpp>

namespace saccade::daemon {

struct Counters {
  using C = std::atomic<std::uint64_t>;
  C frames_grabbed{0};
  C frames_dropped{0};  // no free frame or a full queue at the grabber
  C maps_computed{0};
  C ptu_moves{0};
  C verifications{0};
  C controller_queue_full{0};
  C outbox_full{0};  // controller -> server messages dropped
  C clients_accepted{0};
  C clients_rejected{0};  // over control.max_clients
  C clients_dropped{0};   // idle, oversized line or unread output
  C bad_requests{0};
  C permission_denied{0};
  C events_sent{0};
  C faults_injected{0};      // fired by the faults: section
  C faults_reported{0};      // fault events (injected or real)
  C faults_fatal{0};         // of those, the ones that ended a search in Fault
  C live_frames_sent{0};     // live stream frames sent to subscribers
  C live_frames_dropped{0};  // not sent: the subscriber had not taken the previous one yet

  C accept_fd_exhausted{0};  // accept() found no free descriptor (EMFILE, ENFILE)

  nlohmann::json toJson() const {
    auto v = [](const C& c) { return c.load(std::memory_order_relaxed); };
    nlohmann::json j = {{"frames_grabbed", v(frames_grabbed)},     {"frames_dropped", v(frames_dropped)},
                        {"maps_computed", v(maps_computed)},       {"ptu_moves", v(ptu_moves)},
                        {"verifications", v(verifications)},       {"controller_queue_full", v(controller_queue_full)},
                        {"outbox_full", v(outbox_full)},           {"clients_accepted", v(clients_accepted)},
                        {"clients_rejected", v(clients_rejected)}, {"clients_dropped", v(clients_dropped)},
                        {"bad_requests", v(bad_requests)},         {"permission_denied", v(permission_denied)},
                        {"events_sent", v(events_sent)},           {"faults_injected", v(faults_injected)},
                        {"faults_reported", v(faults_reported)},   {"faults_fatal", v(faults_fatal)}};
    j["accept_fd_exhausted"] = v(accept_fd_exhausted);
    j["live_frames_sent"] = v(live_frames_sent);
    j["live_frames_dropped"] = v(live_frames_dropped);
    return j;
  }
};

inline void bump(std::atomic<std::uint64_t>& c) { c.fetch_add(1, std::memory_order_relaxed); }

}  // namespace saccade::daemon
