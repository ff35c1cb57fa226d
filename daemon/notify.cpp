// sd_notify through libsystemd.
#include "notify.h"

#include <cstdint>

#include <systemd/sd-daemon.h>

namespace saccade::daemon::notify {

void ready(const std::string& s) { sd_notifyf(0, "READY=1\nSTATUS=%s", s.c_str()); }
void status(const std::string& s) { sd_notifyf(0, "STATUS=%s", s.c_str()); }
void watchdog() { sd_notify(0, "WATCHDOG=1"); }
void stopping() { sd_notify(0, "STOPPING=1\nSTATUS=stopping"); }
void reloading() { sd_notify(0, "RELOADING=1"); }
void reloaded(const std::string& s) { sd_notifyf(0, "READY=1\nSTATUS=%s", s.c_str()); }

std::chrono::microseconds watchdogInterval() {
  std::uint64_t usec = 0;
  if (sd_watchdog_enabled(0, &usec) <= 0) return std::chrono::microseconds(0);
  return std::chrono::microseconds(static_cast<std::int64_t>(usec));
}

}  // namespace saccade::daemon::notify
