// A CiA 402 drive simulator for tests and demos: serves one or more CANopen nodes on the "nodes"
// end of a frame transport, on its own thread, in real time. Each node has an object dictionary
// (0x1000, 0x1001, 0x1017, 0x603F, 0x6040, 0x6041, 0x6060, 0x6061, 0x6064, 0x607A, 0x607D,
// 0x6081, 0x6083, 0x6084), the power state machine, profile position motion with trapezoidal
// velocity, TPDO1 (statusword + position, on change), heartbeat and EMCY, and fault injection.
// Public methods are thread-safe.
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "can/frame_transport.h"
#include "common/mutex.h"
#include "pantilt/canopen402_objects.h"

namespace saccade::pantilt::canopen {

struct SimNodeConfig {
  uint8_t node_id = 1;
  int32_t min_position = -1'000'000;  // 0x607D: targets are clamped here (statusword bit 11)
  int32_t max_position = 1'000'000;
  int32_t start_position = 0;
  uint16_t heartbeat_ms = 0;  // initial 0x1017 (the master writes its own)
  int tpdo_inhibit_ms = 5;    // at most one TPDO1 per this while only the position changes
};

struct SimNodeSnapshot {
  DriveState state = DriveState::NotReadyToSwitchOn;
  NmtState nmt = NmtState::PreOperational;
  uint16_t statusword = 0;
  uint16_t controlword = 0;
  int8_t mode = 0;
  double position = 0;  // counts
  double velocity = 0;  // counts/s
  int32_t target = 0;   // the set-point in force
  uint32_t profile_velocity = 0;
  uint32_t profile_acceleration = 0;
  uint64_t set_points = 0;     // set-points accepted (new-set-point rising edges)
  int32_t max_abs_target = 0;  // largest |0x607A| ever written
  uint64_t sdo_requests = 0;
  uint64_t resets = 0;  // reset() and NMT reset node
};

class Cia402NodeSimulator {
 public:
  Cia402NodeSimulator(std::unique_ptr<can::FrameTransport> bus, std::vector<SimNodeConfig> nodes);
  ~Cia402NodeSimulator();  // stops the thread
  Cia402NodeSimulator(const Cia402NodeSimulator&) = delete;
  Cia402NodeSimulator& operator=(const Cia402NodeSimulator&) = delete;

  void start();  // sends boot-up for each node, then serves
  void stop();

  // ---- fault injection ----
  // Enters Fault (fault reaction: motion stops) and sends EMCY `code` with error register bit 0.
  void injectFault(uint8_t node, uint16_t emcy_code);
  // Every SDO access to `index` aborts with `abort_code` (0 removes the rule).
  void setSdoAbort(uint8_t node, uint16_t index, uint32_t abort_code);
  void setHeartbeat(uint8_t node, bool enabled);
  void setSdoSilent(uint8_t node, bool silent);  // SDO requests get no reply at all
  // Reboots the node (a power glitch, a watchdog reset, NMT reset node): it sends its boot-up
  // (0x700+id, 0x00) and comes back with its boot defaults: NMT pre-operational, drive switch on
  // disabled, mode 0, default profile, heartbeat 0x1017 = SimNodeConfig::heartbeat_ms, motion
  // stopped where it was (absolute encoder). Fault-injection settings are kept.
  void reset(uint8_t node);
  // Sends an arbitrary frame from the node side (e.g. a malformed one).
  void sendRaw(const struct can_frame& f);

  SimNodeSnapshot snapshot(uint8_t node) const;
  uint64_t overruns() const { return overruns_.load(); }  // frames dropped: master end full

 private:
  struct Node;
  void run();
  // The helpers below run with mutex_ held (checked: core/common/mutex.h).
  void handle(const struct can_frame& f, double now) SACCADE_REQUIRES(mutex_);
  void handleSdo(Node& n, const struct can_frame& f);
  // handleSdo's object dictionary: what an index holds, and an expedited download into it.
  struct SdoObject {
    unsigned size = 0;  // bytes
    bool writable = false;
    uint32_t value = 0;
  };
  uint32_t describeObject(const Node& n, uint16_t index, uint8_t sub, SdoObject& o) const;
  uint32_t writeObject(Node& n, uint16_t index, uint32_t v);
  void writeControlword(Node& n, uint16_t cw, double now);
  void step(Node& n, double now);
  void emit(Node& n, double now);
  void sendLocked(const struct can_frame& f);
  void sendEmcy(Node& n, uint16_t code);
  void rebootLocked(Node& n, double now);
  uint16_t statusword(const Node& n) const;
  Node* find(uint8_t node) SACCADE_REQUIRES(mutex_);
  const Node* find(uint8_t node) const SACCADE_REQUIRES(mutex_);

  std::unique_ptr<can::FrameTransport> bus_;
  mutable saccade::Mutex mutex_;
  std::vector<std::unique_ptr<Node>> nodes_ SACCADE_GUARDED_BY(mutex_);
  std::thread thread_;
  std::atomic<bool> running_{false};
  std::atomic<uint64_t> overruns_{0};
};

}  // namespace saccade::pantilt::canopen
