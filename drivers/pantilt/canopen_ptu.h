// A pan-tilt unit made of two CiA 402 drives (pan node, tilt node) on one CAN bus, in profile
// position mode. Thread-bound.
//
// Lifecycle, physically:
//  Unconfigured  bus not opened.
//  Inactive      bus open, both nodes NMT operational and sending heartbeats, drives in
//                "ready to switch on": power stage off, motor unpowered, holding brake engaged.
//  Active        both drives "operation enabled": powered, brake released, holding position.
//  Moving        a set-point acknowledged and target reached (statusword bit 10) not yet seen.
//                stop() sets halt (controlword bit 8): the drives decelerate at the profile
//                deceleration and report target reached at standstill.
//  Fault         EMCY with an error code, statusword fault bit, heartbeat lost, node left NMT
//                operational, node reset (boot-up seen after configure), a powered drive that
//                left operation enabled, or bus/timeout errors while powered. recover() sends
//                NMT start and fault reset (controlword bit 7), re-configures the nodes as
//                configure() did and returns to Inactive.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "can/frame_transport.h"
#include "pantilt/canopen_master.h"
#include "pantilt/cia402_drive.h"
#include "pantilt/ptu_base.h"

namespace saccade::pantilt {

struct CanOpenPtuConfig {
  std::string interface = "can0";  // SocketCAN interface (used by the default bus opener)
  CanOpenAxisConfig pan{1, 1000.0, 0};
  CanOpenAxisConfig tilt{2, 1000.0, 0};
  CanOpenTiming timing;
};

// Opens the bus at configure(); -errno on failure.
using BusOpener = std::function<Result<std::unique_ptr<can::FrameTransport>, int>()>;

// A BusOpener for SocketCAN on config.interface, filtered to the two nodes' EMCY, TPDO1, SDO
// replies and heartbeats.
BusOpener socketCanOpener(const CanOpenPtuConfig& config);

class CanOpenPtu : public PtuBase {
 public:
  CanOpenPtu(CanOpenPtuConfig config, PtuLimits limits, BusOpener open_bus, const Clock& clock);
  ~CanOpenPtu() override;

  const canopen::CanOpenMaster* master() const { return master_.get(); }

 protected:
  PtuStatus doConfigure() override;
  PtuStatus doActivate() override;
  PtuStatus doDeactivate() override;
  void doCleanup() override;
  PtuStatus doRecover() override;
  PtuStatus doMoveTo(PtuPose target) override;
  PtuStatus doStop() override;
  Result<PtuPose, PtuError> doPosition() override;
  Result<bool, PtuError> doTargetReached() override;
  PtuStatus doUpdate() override;

 private:
  PtuStatus configureNodes();
  PtuStatus waitForHeartbeats();

  CanOpenPtuConfig config_;
  BusOpener open_bus_;
  const Clock& clock_;
  std::unique_ptr<can::FrameTransport> bus_;
  std::unique_ptr<canopen::CanOpenMaster> master_;
  std::optional<Cia402Drive> pan_;
  std::optional<Cia402Drive> tilt_;
  uint64_t emcy_counted_ = 0;
};

}  // namespace saccade::pantilt
