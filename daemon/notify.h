// sd_notify wrappers: READY, STATUS, WATCHDOG, STOPPING, RELOADING. Silent no-ops where
// NOTIFY_SOCKET is unset. Thread-safe (each call is one datagram).
#pragma once

#include <chrono>
#include <string>

namespace saccade::daemon::notify {

void ready(const std::string& status);
void status(const std::string& status);
void watchdog();
void stopping();
void reloading();
void reloaded(const std::string& status);
// The interval systemd expects WATCHDOG=1 at (WatchdogSec, from WATCHDOG_USEC); zero when off.
std::chrono::microseconds watchdogInterval();

}  // namespace saccade::daemon::notify
