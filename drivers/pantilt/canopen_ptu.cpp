#include "pantilt/canopen_ptu.h"

#include <cerrno>
#include <chrono>

#include "can/socketcan_transport.h"

namespace saccade::pantilt {

using namespace canopen;  // NOLINT(google-build-using-namespace)

namespace {
PtuStatus ok() { return Done{}; }
}  // namespace

BusOpener socketCanOpener(const CanOpenPtuConfig& config) {
  return [ifname = config.interface, pan = config.pan.node_id,
          tilt = config.tilt.node_id]() -> Result<std::unique_ptr<can::FrameTransport>, int> {
    std::vector<can::CanFilter> filters;
    for (const uint8_t node : {pan, tilt}) {
      for (const uint32_t base : {kCobEmcyBase, kCobTpdo1Base, kCobSdoTxBase, kCobHeartbeatBase}) {
        filters.push_back({base + node, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG});
      }
    }
    auto t = can::SocketCanTransport::open(ifname, filters);
    if (!t) return Result<std::unique_ptr<can::FrameTransport>, int>::failure(t.error());
    return std::unique_ptr<can::FrameTransport>(std::move(t.value()));
  };
}

CanOpenPtu::CanOpenPtu(CanOpenPtuConfig config, PtuLimits limits, BusOpener open_bus, const Clock& clock)
    : PtuBase(limits), config_(std::move(config)), open_bus_(std::move(open_bus)), clock_(clock) {}

CanOpenPtu::~CanOpenPtu() { cleanup(); }

PtuStatus CanOpenPtu::waitForHeartbeats() {
  // Nodes answer SDOs in pre-operational too, but a PTU whose heartbeat we cannot hear cannot be
  // supervised: wait for one heartbeat per node (consumer time) before calling it Inactive.
  if (config_.timing.heartbeat_consumer_ms <= 0) return ok();
  const double since = clock_.now();
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::milliseconds(config_.timing.heartbeat_consumer_ms);
  for (;;) {
    bool all = true;
    for (Cia402Drive* d : {&*pan_, &*tilt_}) {
      const NodeMonitor& m = master_->monitor(d->node());
      all = all && m.heartbeat_seen && m.last_heartbeat_s >= since && m.nmt_state == NmtState::Operational;
    }
    if (all) return ok();
    if (std::chrono::steady_clock::now() >= deadline) break;
    if (const int rc = master_->poll(5); rc < 0) {
      return PtuStatus::failure({PtuErrorCode::Link, "CAN bus: receiving heartbeats", -rc});
    }
  }
  for (Cia402Drive* d : {&*pan_, &*tilt_}) {
    const NodeMonitor& m = master_->monitor(d->node());
    if (!(m.heartbeat_seen && m.last_heartbeat_s >= since && m.nmt_state == NmtState::Operational)) {
      return PtuStatus::failure({PtuErrorCode::HeartbeatLost,
                                 d->name() + ": no operational heartbeat within " +
                                     std::to_string(config_.timing.heartbeat_consumer_ms) + " ms",
                                 0});
    }
  }
  return ok();
}

PtuStatus CanOpenPtu::configureNodes() {
  for (Cia402Drive* d : {&*pan_, &*tilt_}) {
    if (const int rc = master_->sendNmt(NmtCommand::Start, d->node()); rc < 0) {
      return PtuStatus::failure({PtuErrorCode::Link, d->name() + ": sending NMT start", -rc});
    }
  }
  for (Cia402Drive* d : {&*pan_, &*tilt_}) {
    if (auto r = d->configure(); !r) return r;
  }
  if (auto r = waitForHeartbeats(); !r) return r;
  pan_->startSupervision();
  tilt_->startSupervision();
  return ok();
}

PtuStatus CanOpenPtu::doConfigure() {
  if (config_.pan.node_id == 0 || config_.pan.node_id > 127 || config_.tilt.node_id == 0 ||
      config_.tilt.node_id > 127 || config_.pan.node_id == config_.tilt.node_id) {
    return PtuStatus::failure({PtuErrorCode::Config, "CANopen node ids must be distinct and in 1..127", 0});
  }
  if (config_.pan.counts_per_degree == 0 || config_.tilt.counts_per_degree == 0) {
    return PtuStatus::failure({PtuErrorCode::Config, "counts_per_degree must not be 0", 0});
  }
  auto bus = open_bus_();
  if (!bus) {
    return PtuStatus::failure({PtuErrorCode::Link, "opening CAN interface " + config_.interface, -bus.error()});
  }
  bus_ = std::move(bus.value());
  emcy_counted_ = 0;
  master_ = std::make_unique<CanOpenMaster>(*bus_, clock_);
  pan_.emplace(*master_, "pan", config_.pan, limits().pan, config_.timing);
  tilt_.emplace(*master_, "tilt", config_.tilt, limits().tilt, config_.timing);
  return configureNodes();
}

PtuStatus CanOpenPtu::doActivate() {
  if (auto r = pan_->enable(); !r) return r;
  return tilt_->enable();
}

PtuStatus CanOpenPtu::doDeactivate() {
  // Both axes are powered down even if the first one fails; the first error is returned.
  auto a = pan_->disable();
  auto b = tilt_->disable();
  return !a ? a : b;
}

void CanOpenPtu::doCleanup() {
  if (master_) {
    (void)pan_->disable();
    (void)tilt_->disable();
  }
  pan_.reset();
  tilt_.reset();
  master_.reset();
  bus_.reset();
}

PtuStatus CanOpenPtu::doRecover() {
  // A node that was reset (boot-up seen) lost NMT operational, its heartbeat producer, mode and
  // profile: the NMT start and configureNodes() below give it all back, as configure() did.
  for (Cia402Drive* d : {&*pan_, &*tilt_}) d->beginRecovery();
  for (Cia402Drive* d : {&*pan_, &*tilt_}) {
    if (const int rc = master_->sendNmt(NmtCommand::Start, d->node()); rc < 0) {
      return PtuStatus::failure({PtuErrorCode::Link, d->name() + ": sending NMT start", -rc});
    }
  }
  // Fault reset first (it needs SDO only); configureNodes() then sets the heartbeat producers
  // again (a node that faulted during configure may never have had one) and waits for them.
  for (Cia402Drive* d : {&*pan_, &*tilt_}) {
    if (auto r = d->faultReset(); !r) return r;
  }
  return configureNodes();
}

PtuStatus CanOpenPtu::doMoveTo(PtuPose target) {
  if (auto r = pan_->moveTo(target.pan_deg); !r) return r;
  return tilt_->moveTo(target.tilt_deg);
}

PtuStatus CanOpenPtu::doStop() {
  auto a = pan_->halt();
  auto b = tilt_->halt();
  return !a ? a : b;
}

Result<PtuPose, PtuError> CanOpenPtu::doPosition() {
  using R = Result<PtuPose, PtuError>;
  auto p = pan_->positionDeg();
  if (!p) return R::failure(p.error());
  auto t = tilt_->positionDeg();
  if (!t) return R::failure(t.error());
  return PtuPose{p.value(), t.value()};
}

Result<bool, PtuError> CanOpenPtu::doTargetReached() {
  auto p = pan_->targetReached();
  if (!p || !p.value()) return p;
  return tilt_->targetReached();
}

PtuStatus CanOpenPtu::doUpdate() {
  if (const int rc = master_->poll(0); rc < 0) {
    return PtuStatus::failure({PtuErrorCode::Link, "CAN bus: receiving", -rc});
  }
  const uint64_t emcy =
      master_->monitor(config_.pan.node_id).emergencies + master_->monitor(config_.tilt.node_id).emergencies;
  counters_.emergencies += emcy - emcy_counted_;
  emcy_counted_ = emcy;
  if (state() == PtuState::Fault) return ok();  // already reported; recover() re-checks
  const bool powered = state() == PtuState::Active || state() == PtuState::Moving;
  if (auto r = pan_->supervise(powered); !r) return r;
  return tilt_->supervise(powered);
}

}  // namespace saccade::pantilt
