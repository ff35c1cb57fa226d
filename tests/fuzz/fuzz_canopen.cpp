// libFuzzer target: CANopen frames from the bus (drivers/pantilt/canopen_master.h, cia402_drive.h):
// SDO replies, aborts, EMCY, heartbeats and TPDO1, raw or well-formed around the request in
// flight, decoded by the master alone or by the whole CiA 402 PTU (configure, enable, moves,
// supervision, fault reset). The bus is in memory: the fuzz input is everything the nodes say,
// and what they say arrives in the order the master asks for frames. Virtual time advances with
// every frame so heartbeat supervision runs.
#include <fuzzer/FuzzedDataProvider.h>
#include <linux/can.h>

#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <memory>

#include "can/frame_transport.h"
#include "pantilt/canopen402_objects.h"
#include "pantilt/canopen_master.h"
#include "pantilt/canopen_ptu.h"
#include "pantilt/clock.h"

namespace {

using namespace saccade::pantilt;
namespace co = saccade::pantilt::canopen;

struct BusState {
  FuzzedDataProvider* in = nullptr;
  ManualClock* clock = nullptr;
  can_frame last_sent{};
  bool have_sent = false;
};

// What the nodes send. Each receive() takes one "what next" byte and its payload from the input.
class FuzzBus final : public saccade::can::FrameTransport {
 public:
  explicit FuzzBus(BusState& s) : s_(s) {}

  int send(const can_frame& frame, int /*timeout_ms*/) override {
    if (s_.in->remaining_bytes() > 0 && s_.in->ConsumeIntegralInRange<int>(0, 31) == 0) {
      return s_.in->ConsumeBool() ? -ETIMEDOUT : -ENOBUFS;  // bus off, queue full
    }
    s_.last_sent = frame;
    s_.have_sent = true;
    return 0;
  }

  int receive(can_frame& f, int /*timeout_ms*/) override {
    FuzzedDataProvider& in = *s_.in;
    if (in.remaining_bytes() == 0) return -ETIMEDOUT;
    s_.clock->advance(in.ConsumeIntegralInRange<int>(0, 400) * 1e-3);
    f = can_frame{};
    const int kind = in.ConsumeIntegralInRange<int>(0, 9);
    const uint8_t node = in.ConsumeBool() ? static_cast<uint8_t>(1 + in.ConsumeIntegralInRange<int>(0, 1))
                                          : in.ConsumeIntegral<uint8_t>();
    switch (kind) {
      case 0: {  // anything at all
        f.can_id = in.ConsumeIntegral<uint32_t>();
        f.can_dlc = in.ConsumeIntegralInRange<uint8_t>(0, 15);
        break;
      }
      case 1: {  // an SDO reply to the request in flight: same node, index and sub
        const uint8_t req_node = s_.have_sent ? static_cast<uint8_t>(s_.last_sent.can_id & co::kNodeMask) : node;
        f.can_id = co::kCobSdoTxBase + req_node;
        f.can_dlc = in.ConsumeBool() ? 8 : in.ConsumeIntegralInRange<uint8_t>(0, 8);
        for (int i = 1; i < 4; ++i) f.data[i] = s_.last_sent.data[i];
        f.data[0] = in.ConsumeIntegral<uint8_t>();
        for (int i = 4; i < 8; ++i) f.data[i] = in.ConsumeIntegral<uint8_t>();
        return 0;
      }
      case 2: f.can_id = co::kCobSdoTxBase + (node & co::kNodeMask); f.can_dlc = 8; break;
      case 3: f.can_id = co::kCobHeartbeatBase + (node & co::kNodeMask); f.can_dlc = in.ConsumeIntegralInRange<uint8_t>(0, 8); break;
      case 4: f.can_id = co::kCobEmcyBase + (node & co::kNodeMask); f.can_dlc = in.ConsumeIntegralInRange<uint8_t>(0, 8); break;
      case 5: f.can_id = co::kCobTpdo1Base + (node & co::kNodeMask); f.can_dlc = in.ConsumeIntegralInRange<uint8_t>(0, 8); break;
      case 6: return -ETIMEDOUT;
      case 7: return -EBADMSG;
      case 8: return in.ConsumeBool() ? -EPIPE : -ENETDOWN;
      default: f.can_id = in.ConsumeIntegralInRange<uint32_t>(0, 0x7FF); f.can_dlc = 8; break;
    }
    for (int i = 0; i < 8; ++i) f.data[i] = in.ConsumeIntegral<uint8_t>();
    return 0;
  }

 private:
  BusState& s_;
};

// The master alone: the SDO client and the monitors.
void fuzzMaster(FuzzedDataProvider& in, BusState& s, ManualClock& clock) {
  FuzzBus bus(s);
  co::CanOpenMaster master(bus, clock);
  for (int op = 0; op < 64 && in.remaining_bytes() > 0; ++op) {
    const auto node = static_cast<uint8_t>(in.ConsumeIntegralInRange<int>(0, 130));
    const auto index = in.ConsumeIntegral<uint16_t>();
    const auto sub = in.ConsumeIntegral<uint8_t>();
    switch (in.ConsumeIntegralInRange<int>(0, 3)) {
      case 0: (void)master.poll(0); break;
      case 1: {
        auto r = master.sdoUpload(node, index, sub, 0);
        if (r) {
          const auto& d = r.value();
          if (d.size < 1 || d.size > 4) __builtin_trap();
          if (d.size < 4 && (d.value >> (8 * d.size)) != 0) __builtin_trap();
        } else {
          (void)co::describe(r.error(), true, node, index, sub);
        }
        break;
      }
      case 2: {
        const auto size = in.ConsumeIntegralInRange<unsigned>(0, 5);
        auto r = master.sdoDownload(node, index, sub, in.ConsumeIntegral<uint32_t>(), size, 0);
        if (!r) (void)co::describe(r.error(), false, node, index, sub);
        break;
      }
      default: (void)master.sendNmt(static_cast<co::NmtCommand>(in.ConsumeIntegral<uint8_t>()), node); break;
    }
    (void)master.monitor(node);
  }
}

// The CiA 402 PTU on top: every lifecycle call, in the order the input asks.
void fuzzPtu(FuzzedDataProvider& in, BusState& s, ManualClock& clock) {
  CanOpenPtuConfig cfg;
  cfg.timing.sdo_timeout_ms = 0;
  cfg.timing.sdo_retries = 1;
  cfg.timing.state_timeout_ms = 1;
  cfg.timing.heartbeat_consumer_ms = 350;
  cfg.timing.use_tpdo = in.ConsumeBool();
  if (in.ConsumeBool()) cfg.pan.counts_per_degree = -1000.0;
  PtuLimits limits;
  limits.policy = in.ConsumeBool() ? LimitPolicy::Clamp : LimitPolicy::Reject;
  BusOpener opener = [&s]() -> saccade::Result<std::unique_ptr<saccade::can::FrameTransport>, int> {
    if (s.in->remaining_bytes() > 0 && s.in->ConsumeIntegralInRange<int>(0, 63) == 0) {
      return saccade::Result<std::unique_ptr<saccade::can::FrameTransport>, int>::failure(-ENODEV);
    }
    return std::unique_ptr<saccade::can::FrameTransport>(std::make_unique<FuzzBus>(s));
  };
  CanOpenPtu ptu(cfg, limits, opener, clock);
  for (int op = 0; op < 48 && in.remaining_bytes() > 0; ++op) {
    switch (in.ConsumeIntegralInRange<int>(0, 9)) {
      case 0: (void)ptu.configure(); break;
      case 1: (void)ptu.activate(); break;
      case 2: {
        const double pan = in.ConsumeFloatingPointInRange<double>(-400.0, 400.0);
        const double tilt = in.ConsumeFloatingPointInRange<double>(-400.0, 400.0);
        auto r = ptu.moveTo(pan, tilt);
        if (r) {
          const PtuPose p = r.value();
          if (p.pan_deg < limits.pan.min_deg || p.pan_deg > limits.pan.max_deg ||
              p.tilt_deg < limits.tilt.min_deg || p.tilt_deg > limits.tilt.max_deg) {
            __builtin_trap();  // never commands outside the limits
          }
        }
        break;
      }
      case 3: (void)ptu.targetReached(); break;
      case 4: (void)ptu.position(); break;
      case 5: (void)ptu.update(); break;
      case 6: (void)ptu.stop(); break;
      case 7: (void)ptu.recover(); break;
      case 8: (void)ptu.deactivate(); break;
      default: (void)ptu.cleanup(); break;
    }
    if (ptu.state() == PtuState::Fault && !ptu.lastFault()) __builtin_trap();  // a Fault says why
  }
  (void)ptu.cleanup();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  ManualClock clock(100.0);
  BusState s;
  s.in = &in;
  s.clock = &clock;
  if (in.ConsumeBool()) {
    fuzzMaster(in, s, clock);
  } else {
    fuzzPtu(in, s, clock);
  }
  return 0;
}
