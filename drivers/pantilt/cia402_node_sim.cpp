#include "pantilt/cia402_node_sim.h"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>

namespace saccade::pantilt::canopen {

struct Cia402NodeSimulator::Node {
  SimNodeConfig cfg;
  NmtState nmt = NmtState::PreOperational;
  DriveState state = DriveState::SwitchOnDisabled;
  uint16_t cw = 0;
  int8_t mode = 0;
  double pos = 0, vel = 0;
  int32_t target_obj = 0;  // 0x607A as written
  int32_t target = 0;      // the set-point in force
  uint32_t pv = 1000, pa = 10000, pd = 10000;
  uint16_t hb_ms = 0;
  bool hb_enabled = true;
  bool sdo_silent = false;
  std::map<uint16_t, uint32_t> aborts;
  bool ack = false, halted = false, limit_hit = false;
  uint16_t error_code = 0;
  uint8_t error_register = 0;
  double last_hb = 0, last_tpdo = 0, last_step = 0;
  uint16_t last_tpdo_sw = 0xFFFF;
  int64_t last_tpdo_pos = INT64_MIN;
  uint64_t set_points = 0, sdo_requests = 0, resets = 0;
  int32_t max_abs_target = 0;

  bool powered() const { return state == DriveState::OperationEnabled || state == DriveState::QuickStopActive; }
  bool reached() const {
    if (halted || state == DriveState::QuickStopActive) return vel == 0;
    return pos == static_cast<double>(target) && vel == 0;
  }
};

namespace {

double steadyNow() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

uint32_t le32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | static_cast<uint32_t>(p[1]) << 8 | static_cast<uint32_t>(p[2]) << 16 |
         static_cast<uint32_t>(p[3]) << 24;
}

can_frame sdoReply(uint8_t node, uint8_t cmd, uint16_t index, uint8_t sub, uint32_t data) {
  can_frame f{};
  f.can_id = kCobSdoTxBase + node;
  f.can_dlc = 8;
  f.data[0] = cmd;
  f.data[1] = static_cast<uint8_t>(index & 0xFF);
  f.data[2] = static_cast<uint8_t>(index >> 8);
  f.data[3] = sub;
  for (int i = 0; i < 4; ++i) f.data[4 + i] = static_cast<uint8_t>(data >> (8 * i));
  return f;
}

}  // namespace

Cia402NodeSimulator::Cia402NodeSimulator(std::unique_ptr<can::FrameTransport> bus, std::vector<SimNodeConfig> nodes)
    : bus_(std::move(bus)) {
  for (const auto& c : nodes) {
    auto n = std::make_unique<Node>();
    n->cfg = c;
    n->pos = c.start_position;
    n->target = n->target_obj = c.start_position;
    n->hb_ms = c.heartbeat_ms;
    nodes_.push_back(std::move(n));
  }
}

Cia402NodeSimulator::~Cia402NodeSimulator() { stop(); }

void Cia402NodeSimulator::start() {
  if (running_.exchange(true)) return;
  {
    MutexLock lock(mutex_);
    const double now = steadyNow();
    for (auto& n : nodes_) {
      n->last_step = n->last_hb = now;
      can_frame boot{};
      boot.can_id = kCobHeartbeatBase + n->cfg.node_id;
      boot.can_dlc = 1;
      boot.data[0] = static_cast<uint8_t>(NmtState::BootUp);
      sendLocked(boot);
    }
  }
  thread_ = std::thread([this] { run(); });
}

void Cia402NodeSimulator::stop() {
  running_ = false;
  if (thread_.joinable()) thread_.join();
}

Cia402NodeSimulator::Node* Cia402NodeSimulator::find(uint8_t node) {
  for (auto& n : nodes_) {
    if (n->cfg.node_id == node) return n.get();
  }
  return nullptr;
}

const Cia402NodeSimulator::Node* Cia402NodeSimulator::find(uint8_t node) const {
  for (const auto& n : nodes_) {
    if (n->cfg.node_id == node) return n.get();
  }
  return nullptr;
}

void Cia402NodeSimulator::sendLocked(const can_frame& f) {
  // Never blocks: a master that does not read loses frames, like a receiver overrun.
  if (bus_->send(f, 0) < 0) ++overruns_;
}

void Cia402NodeSimulator::sendEmcy(Node& n, uint16_t code) {
  can_frame f{};
  f.can_id = kCobEmcyBase + n.cfg.node_id;
  f.can_dlc = 8;
  f.data[0] = static_cast<uint8_t>(code & 0xFF);
  f.data[1] = static_cast<uint8_t>(code >> 8);
  f.data[2] = n.error_register;
  sendLocked(f);
}

void Cia402NodeSimulator::run() {
  while (running_) {
    can_frame f{};
    const int rc = bus_->receive(f, 1);
    if (rc == -EPIPE) break;  // the master end is closed
    MutexLock lock(mutex_);
    const double now = steadyNow();
    if (rc == 0) handle(f, now);
    for (auto& n : nodes_) {
      step(*n, now);
      emit(*n, now);
    }
  }
}

void Cia402NodeSimulator::handle(const can_frame& f, double now) {
  if (f.can_id == kCobNmt) {
    if (f.can_dlc < 2) return;
    for (auto& n : nodes_) {
      if (f.data[1] != 0 && f.data[1] != n->cfg.node_id) continue;
      switch (static_cast<NmtCommand>(f.data[0])) {
        case NmtCommand::Start:
          n->nmt = NmtState::Operational;
          break;
        case NmtCommand::Stop:
          n->nmt = NmtState::Stopped;
          break;
        case NmtCommand::EnterPreOperational:
          n->nmt = NmtState::PreOperational;
          break;
        case NmtCommand::ResetNode:
          rebootLocked(*n, now);
          break;
        case NmtCommand::ResetCommunication: {
          n->nmt = NmtState::PreOperational;
          n->state = DriveState::SwitchOnDisabled;
          n->vel = 0;
          n->hb_ms = n->cfg.heartbeat_ms;
          n->last_tpdo_sw = 0xFFFF;
          can_frame boot{};
          boot.can_id = kCobHeartbeatBase + n->cfg.node_id;
          boot.can_dlc = 1;
          sendLocked(boot);
          break;
        }
      }
    }
    return;
  }
  if ((f.can_id & kFunctionMask) == kCobSdoRxBase) {
    if (Node* n = find(static_cast<uint8_t>(f.can_id & kNodeMask))) {
      step(*n, now);  // the answer reflects the state at the time of the request
      handleSdo(*n, f);
    }
  }
}

// The object dictionary entry at index/sub: its size, whether it is writable, its current value;
// 0, or the SDO abort code when there is no such object or sub-index.
uint32_t Cia402NodeSimulator::describeObject(const Node& n, uint16_t index, uint8_t sub, SdoObject& o) const {
  o = SdoObject{};
  switch (index) {
    case kDeviceType:
      o.size = 4;
      o.value = kDeviceTypeServoDrive;
      break;
    case kErrorRegister:
      o.size = 1;
      o.value = n.error_register;
      break;
    case kProducerHeartbeatTime:
      o.size = 2;
      o.writable = true;
      o.value = n.hb_ms;
      break;
    case kErrorCode:
      o.size = 2;
      o.value = n.error_code;
      break;
    case kControlword:
      o.size = 2;
      o.writable = true;
      o.value = n.cw;
      break;
    case kStatusword:
      o.size = 2;
      o.value = statusword(n);
      break;
    case kModesOfOperation:
      o.size = 1;
      o.writable = true;
      o.value = static_cast<uint8_t>(n.mode);
      break;
    case kModesOfOperationDisplay:
      o.size = 1;
      o.value = static_cast<uint8_t>(n.mode);
      break;
    case kPositionActual:
      o.size = 4;
      o.value = static_cast<uint32_t>(static_cast<int32_t>(std::lround(n.pos)));
      break;
    case kTargetPosition:
      o.size = 4;
      o.writable = true;
      o.value = static_cast<uint32_t>(n.target_obj);
      break;
    case kSoftwarePositionLimit:
      if (sub > 2) return kAbortNoSubIndex;
      o.size = sub == 0 ? 1 : 4;
      o.value = sub == 0   ? 2u
                : sub == 1 ? static_cast<uint32_t>(n.cfg.min_position)
                           : static_cast<uint32_t>(n.cfg.max_position);
      break;
    case kProfileVelocity:
      o.size = 4;
      o.writable = true;
      o.value = n.pv;
      break;
    case kProfileAcceleration:
      o.size = 4;
      o.writable = true;
      o.value = n.pa;
      break;
    case kProfileDeceleration:
      o.size = 4;
      o.writable = true;
      o.value = n.pd;
      break;
    default:
      return kAbortNoObject;
  }
  return 0;
}

// An expedited download of v (already masked to the object's size) into a writable object; 0, or the
// SDO abort code when the value is refused.
uint32_t Cia402NodeSimulator::writeObject(Node& n, uint16_t index, uint32_t v) {
  switch (index) {
    case kProducerHeartbeatTime:
      n.hb_ms = static_cast<uint16_t>(v);
      break;
    case kControlword:
      writeControlword(n, static_cast<uint16_t>(v), steadyNow());
      break;
    case kModesOfOperation: {
      const auto m = static_cast<int8_t>(v);
      if (m != 0 && m != kModeProfilePosition) return kAbortInvalidValue;
      n.mode = m;
      break;
    }
    case kTargetPosition: {
      n.target_obj = static_cast<int32_t>(v);
      const int64_t mag = std::llabs(static_cast<int64_t>(n.target_obj));
      if (mag > n.max_abs_target) n.max_abs_target = static_cast<int32_t>(std::min<int64_t>(mag, INT32_MAX));
      break;
    }
    case kProfileVelocity:
      n.pv = v;
      break;
    case kProfileAcceleration:
      n.pa = v;
      break;
    case kProfileDeceleration:
      n.pd = v;
      break;
    default:
      break;
  }
  return 0;
}

void Cia402NodeSimulator::handleSdo(Node& n, const can_frame& f) {
  if (n.nmt == NmtState::Stopped) return;  // a stopped node only listens to NMT
  ++n.sdo_requests;
  if (n.sdo_silent) return;
  const uint8_t id = n.cfg.node_id;
  const uint8_t cmd = f.data[0];
  const uint16_t index = static_cast<uint16_t>(f.data[1] | f.data[2] << 8);
  const uint8_t sub = f.data[3];
  auto abort = [&](uint32_t code) { sendLocked(sdoReply(id, kSdoAbort, index, sub, code)); };
  if (f.can_dlc < 8) return abort(kAbortCommandSpecifier);
  if (cmd == kSdoAbort) return;  // the client gave up on a transfer; nothing is in progress
  if (auto it = n.aborts.find(index); it != n.aborts.end()) return abort(it->second);

  // Object description: size, writable, and the current value.
  SdoObject o;
  if (const uint32_t code = describeObject(n, index, sub, o)) return abort(code);
  if (index != kSoftwarePositionLimit && sub != 0) return abort(kAbortNoSubIndex);

  const uint8_t ccs = cmd & kSdoCommandMask;
  if (ccs == kSdoCcsUploadInitiate) {
    sendLocked(sdoReply(id, sdoExpeditedUploadResponse(o.size), index, sub, o.value));
    return;
  }
  if (ccs != kSdoCcsDownloadInitiate || !(cmd & kSdoExpedited)) {
    return abort(kAbortCommandSpecifier);  // only expedited transfers are served
  }
  if (!o.writable) return abort(kAbortReadOnly);
  const unsigned got = (cmd & kSdoSizeIndicated) ? 4 - ((cmd >> 2) & 0x3) : o.size;
  if (got > o.size) return abort(kAbortLengthTooHigh);
  if (got < o.size) return abort(kAbortLengthTooLow);
  uint32_t v = le32(&f.data[4]);
  if (o.size < 4) v &= (1u << (8 * o.size)) - 1;
  if (const uint32_t code = writeObject(n, index, v)) return abort(code);
  sendLocked(sdoReply(id, kSdoScsDownloadResponse, index, sub, 0));
}

void Cia402NodeSimulator::writeControlword(Node& n, uint16_t cw, double now) {
  (void)now;
  const uint16_t prev = n.cw;
  n.cw = cw;
  if (n.state == DriveState::Fault) {
    if ((cw & kCwFaultReset) && !(prev & kCwFaultReset)) {
      n.state = DriveState::SwitchOnDisabled;
      n.error_code = 0;
      n.error_register = 0;
      sendEmcy(n, kEmcyNoError);
    }
    return;
  }
  const bool shutdown = (cw & 0x87) == 0x06;
  const bool switch_on = (cw & 0x8F) == 0x07;
  const bool enable_op = (cw & 0x8F) == 0x0F;
  const bool disable_voltage = (cw & 0x82) == 0x00;
  const bool quick_stop = (cw & 0x86) == 0x02;
  const DriveState before = n.state;
  switch (n.state) {
    case DriveState::NotReadyToSwitchOn:
    case DriveState::FaultReactionActive:
    case DriveState::Fault:
      break;
    case DriveState::SwitchOnDisabled:
      if (shutdown) n.state = DriveState::ReadyToSwitchOn;
      break;
    case DriveState::ReadyToSwitchOn:
      if (switch_on)
        n.state = DriveState::SwitchedOn;
      else if (disable_voltage || quick_stop)
        n.state = DriveState::SwitchOnDisabled;
      break;
    case DriveState::SwitchedOn:
      if (enable_op)
        n.state = DriveState::OperationEnabled;
      else if (shutdown)
        n.state = DriveState::ReadyToSwitchOn;
      else if (disable_voltage || quick_stop)
        n.state = DriveState::SwitchOnDisabled;
      break;
    case DriveState::OperationEnabled:
      if (switch_on)
        n.state = DriveState::SwitchedOn;
      else if (shutdown)
        n.state = DriveState::ReadyToSwitchOn;
      else if (disable_voltage)
        n.state = DriveState::SwitchOnDisabled;
      else if (quick_stop)
        n.state = DriveState::QuickStopActive;
      break;
    case DriveState::QuickStopActive:
      if (enable_op)
        n.state = DriveState::OperationEnabled;
      else if (disable_voltage)
        n.state = DriveState::SwitchOnDisabled;
      break;
  }
  if (n.state == DriveState::OperationEnabled && before != DriveState::OperationEnabled &&
      before != DriveState::QuickStopActive) {
    // Enabling holds the present position.
    n.target = static_cast<int32_t>(std::lround(n.pos));
    n.pos = n.target;
    n.vel = 0;
    n.halted = false;
    n.ack = false;
  }
  if (!n.powered()) {
    n.vel = 0;  // brake engaged
    n.ack = false;
    return;
  }
  if (n.state != DriveState::OperationEnabled || n.mode != kModeProfilePosition) return;
  n.halted = (cw & kCwHalt) != 0;
  if ((cw & kCwNewSetPoint) && !(prev & kCwNewSetPoint) && !n.ack) {
    // One set-point, always applied at once (no set-point buffer in this simulator).
    int64_t t = n.target_obj;
    if (cw & kCwRelative) t += n.target;
    const int64_t clamped = std::clamp<int64_t>(t, n.cfg.min_position, n.cfg.max_position);
    n.limit_hit = clamped != t;
    n.target = static_cast<int32_t>(clamped);
    n.ack = true;
    ++n.set_points;
  }
  if (!(cw & kCwNewSetPoint)) n.ack = false;
}

void Cia402NodeSimulator::step(Node& n, double now) {
  const double dt = now - n.last_step;
  n.last_step = now;
  if (dt <= 0) return;
  if (!n.powered()) {
    n.vel = 0;
    return;
  }
  const double pd = std::max<double>(n.pd, 1.0);
  if (n.halted || n.state == DriveState::QuickStopActive) {
    const double dv = std::min(std::fabs(n.vel), pd * dt);
    n.vel -= std::copysign(dv, n.vel);
    n.pos += n.vel * dt;
    if (n.vel == 0 && n.state == DriveState::QuickStopActive) n.state = DriveState::SwitchOnDisabled;
    return;
  }
  const double d = n.target - n.pos;
  if (d == 0 && n.vel == 0) return;
  // Trapezoidal profile: the fastest speed from which the drive can still stop at the target.
  const double desired = std::copysign(std::min<double>(n.pv, std::sqrt(2.0 * pd * std::fabs(d))), d);
  const bool slowing = n.vel * desired > 0 && std::fabs(desired) < std::fabs(n.vel);
  const double lim = (slowing ? pd : std::max<double>(n.pa, 1.0)) * dt;
  n.vel += std::clamp(desired - n.vel, -lim, lim);
  const double s = n.vel * dt;
  if ((d > 0 && s >= d) || (d < 0 && s <= d) || (std::fabs(d) < 1e-9)) {
    n.pos = n.target;
    n.vel = 0;
  } else {
    n.pos += s;
  }
}

uint16_t Cia402NodeSimulator::statusword(const Node& n) const {
  uint16_t sw = driveStateBits(n.state) | kSwRemote;
  if (n.state == DriveState::SwitchedOn || n.powered()) sw |= kSwVoltageEnabled;
  if (n.reached()) sw |= kSwTargetReached;
  if (n.ack) sw |= kSwSetPointAcknowledge;
  if (n.limit_hit) sw |= kSwInternalLimit;
  return sw;
}

void Cia402NodeSimulator::emit(Node& n, double now) {
  if (n.hb_enabled && n.hb_ms > 0 && now - n.last_hb >= n.hb_ms / 1000.0) {
    can_frame hb{};
    hb.can_id = kCobHeartbeatBase + n.cfg.node_id;
    hb.can_dlc = 1;
    hb.data[0] = static_cast<uint8_t>(n.nmt);
    sendLocked(hb);
    n.last_hb = now;
  }
  if (n.nmt != NmtState::Operational) return;
  const uint16_t sw = statusword(n);
  const int64_t p = std::lround(n.pos);
  const bool changed_sw = sw != n.last_tpdo_sw;
  const bool moved = p != n.last_tpdo_pos && now - n.last_tpdo >= n.cfg.tpdo_inhibit_ms / 1000.0;
  if (!changed_sw && !moved) return;
  can_frame f{};
  f.can_id = kCobTpdo1Base + n.cfg.node_id;
  f.can_dlc = 6;
  f.data[0] = static_cast<uint8_t>(sw & 0xFF);
  f.data[1] = static_cast<uint8_t>(sw >> 8);
  const auto pos = static_cast<uint32_t>(static_cast<int32_t>(p));
  for (int i = 0; i < 4; ++i) f.data[2 + i] = static_cast<uint8_t>(pos >> (8 * i));
  sendLocked(f);
  n.last_tpdo_sw = sw;
  n.last_tpdo_pos = p;
  n.last_tpdo = now;
}

void Cia402NodeSimulator::rebootLocked(Node& n, double now) {
  // Everything but what survives a reboot: the configuration, the position (absolute encoder),
  // the fault-injection settings and the counters the tests read.
  Node fresh;
  fresh.cfg = n.cfg;
  fresh.pos = std::round(n.pos);
  fresh.target = fresh.target_obj = static_cast<int32_t>(fresh.pos);
  fresh.hb_ms = n.cfg.heartbeat_ms;
  fresh.hb_enabled = n.hb_enabled;
  fresh.sdo_silent = n.sdo_silent;
  fresh.aborts = n.aborts;
  fresh.set_points = n.set_points;
  fresh.sdo_requests = n.sdo_requests;
  fresh.max_abs_target = n.max_abs_target;
  fresh.resets = n.resets + 1;
  fresh.last_step = fresh.last_hb = now;
  n = std::move(fresh);
  can_frame boot{};
  boot.can_id = kCobHeartbeatBase + n.cfg.node_id;
  boot.can_dlc = 1;
  boot.data[0] = static_cast<uint8_t>(NmtState::BootUp);
  sendLocked(boot);
}

void Cia402NodeSimulator::reset(uint8_t node) {
  MutexLock lock(mutex_);
  if (Node* n = find(node)) rebootLocked(*n, steadyNow());
}

void Cia402NodeSimulator::injectFault(uint8_t node, uint16_t emcy_code) {
  MutexLock lock(mutex_);
  Node* n = find(node);
  if (!n) return;
  n->state = DriveState::Fault;
  n->vel = 0;
  n->ack = false;
  n->error_code = emcy_code;
  n->error_register |= 0x01;  // generic error
  sendEmcy(*n, emcy_code);
}

void Cia402NodeSimulator::setSdoAbort(uint8_t node, uint16_t index, uint32_t abort_code) {
  MutexLock lock(mutex_);
  if (Node* n = find(node)) {
    if (abort_code == 0) {
      n->aborts.erase(index);
    } else {
      n->aborts[index] = abort_code;
    }
  }
}

void Cia402NodeSimulator::setHeartbeat(uint8_t node, bool enabled) {
  MutexLock lock(mutex_);
  if (Node* n = find(node)) n->hb_enabled = enabled;
}

void Cia402NodeSimulator::setSdoSilent(uint8_t node, bool silent) {
  MutexLock lock(mutex_);
  if (Node* n = find(node)) n->sdo_silent = silent;
}

void Cia402NodeSimulator::sendRaw(const can_frame& f) {
  MutexLock lock(mutex_);
  sendLocked(f);
}

SimNodeSnapshot Cia402NodeSimulator::snapshot(uint8_t node) const {
  MutexLock lock(mutex_);
  SimNodeSnapshot s;
  const Node* n = find(node);
  if (!n) return s;
  s.state = n->state;
  s.nmt = n->nmt;
  s.statusword = statusword(*n);
  s.controlword = n->cw;
  s.mode = n->mode;
  s.position = n->pos;
  s.velocity = n->vel;
  s.target = n->target;
  s.profile_velocity = n->pv;
  s.profile_acceleration = n->pa;
  s.set_points = n->set_points;
  s.max_abs_target = n->max_abs_target;
  s.sdo_requests = n->sdo_requests;
  s.resets = n->resets;
  return s;
}

}  // namespace saccade::pantilt::canopen
