#include "pantilt/canopen_master.h"

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>

namespace saccade::pantilt::canopen {

namespace {

using SteadyTime = std::chrono::steady_clock;

can_frame sdoFrame(uint8_t node, uint8_t cmd, uint16_t index, uint8_t sub, uint32_t data) {
  can_frame f{};
  f.can_id = kCobSdoRxBase + node;
  f.can_dlc = 8;
  f.data[0] = cmd;
  f.data[1] = static_cast<uint8_t>(index & 0xFF);
  f.data[2] = static_cast<uint8_t>(index >> 8);
  f.data[3] = sub;
  for (int i = 0; i < 4; ++i) f.data[4 + i] = static_cast<uint8_t>(data >> (8 * i));
  return f;
}

uint32_t le32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | static_cast<uint32_t>(p[1]) << 8 |
         static_cast<uint32_t>(p[2]) << 16 | static_cast<uint32_t>(p[3]) << 24;
}

int remainingMs(SteadyTime::time_point deadline) {
  const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - SteadyTime::now());
  return left.count() > 0 ? static_cast<int>(left.count()) : 0;
}

}  // namespace

std::string describe(const SdoError& e, bool upload, uint8_t node, uint16_t index, uint8_t sub) {
  char head[64];
  std::snprintf(head, sizeof head, "SDO %s 0x%04X:%02X %s node %u: ", upload ? "upload" : "download",
                index, sub, upload ? "from" : "to", node);
  std::string s = head;
  switch (e.kind) {
    case SdoError::Kind::Timeout: s += "no reply (timeout)"; break;
    case SdoError::Kind::Abort: {
      char code[48];
      std::snprintf(code, sizeof code, "abort 0x%08X (", e.abort_code);
      s += code;
      s += sdoAbortText(e.abort_code);
      s += ")";
      break;
    }
    case SdoError::Kind::Link: s += std::string("bus error: ") + std::strerror(-e.err); break;
    case SdoError::Kind::Protocol: s += "protocol error"; break;
  }
  if (!e.detail.empty()) s += ": " + e.detail;
  return s;
}

int CanOpenMaster::send(const can_frame& f) {
  const int rc = bus_.send(f, 50);
  if (rc == 0) {
    ++counters_.frames_sent;
  } else {
    ++counters_.link_errors;
  }
  return rc;
}

int CanOpenMaster::sendNmt(NmtCommand cmd, uint8_t node) {
  can_frame f{};
  f.can_id = kCobNmt;
  f.can_dlc = 2;
  f.data[0] = static_cast<uint8_t>(cmd);
  f.data[1] = node;
  return send(f);
}

void CanOpenMaster::dispatch(const can_frame& f) {
  ++counters_.frames_received;
  if (f.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) {
    ++counters_.unexpected;
    return;
  }
  const uint32_t function = f.can_id & kFunctionMask;
  const uint8_t node = static_cast<uint8_t>(f.can_id & kNodeMask);
  if (node == 0) {
    ++counters_.unexpected;
    return;
  }
  NodeMonitor& m = monitors_[node];
  const double now = clock_.now();
  if (function == kCobHeartbeatBase) {
    if (f.can_dlc < 1) {
      ++counters_.malformed;
      return;
    }
    m.heartbeat_seen = true;
    m.last_heartbeat_s = now;
    m.nmt_state = static_cast<NmtState>(f.data[0] & 0x7F);
    ++m.heartbeats;
    if (m.nmt_state == NmtState::BootUp) ++m.boot_ups;
  } else if (function == kCobEmcyBase) {
    if (f.can_dlc < 3) {
      ++counters_.malformed;
      return;
    }
    ++m.emergencies;
    m.last_emcy_code = static_cast<uint16_t>(f.data[0] | f.data[1] << 8);
    m.last_emcy_register = f.data[2];
    m.last_emcy_s = now;
  } else if (function == kCobTpdo1Base) {
    if (f.can_dlc < 6) {
      ++counters_.malformed;
      return;
    }
    m.tpdo_seen = true;
    m.statusword = static_cast<uint16_t>(f.data[0] | f.data[1] << 8);
    m.position = static_cast<int32_t>(le32(&f.data[2]));
    m.last_tpdo_s = now;
  } else {
    // Includes late SDO replies to a request that already timed out.
    ++counters_.unexpected;
  }
}

int CanOpenMaster::poll(int timeout_ms) {
  int handled = 0;
  int wait = timeout_ms;
  for (;;) {
    can_frame f{};
    const int rc = bus_.receive(f, wait);
    if (rc == -ETIMEDOUT) return handled;
    if (rc == -EBADMSG) {
      ++counters_.malformed;
      continue;
    }
    if (rc < 0) {
      ++counters_.link_errors;
      return rc;
    }
    dispatch(f);
    ++handled;
    wait = 0;  // drain what is queued, then return
  }
}

Result<can_frame, SdoError> CanOpenMaster::sdoTransfer(uint8_t node, const can_frame& req,
                                                       uint16_t index, uint8_t sub, int timeout_ms) {
  using R = Result<can_frame, SdoError>;
  ++counters_.sdo_requests;
  // Stale replies (to an earlier request that timed out) must not be taken for this one.
  if (const int rc = poll(0); rc < 0) return R::failure({SdoError::Kind::Link, 0, rc, "receive"});
  if (const int rc = send(req); rc < 0) return R::failure({SdoError::Kind::Link, 0, rc, "send"});
  const auto deadline = SteadyTime::now() + std::chrono::milliseconds(timeout_ms);
  for (;;) {
    can_frame f{};
    const int rc = bus_.receive(f, remainingMs(deadline));
    if (rc == -ETIMEDOUT) {
      ++counters_.sdo_timeouts;
      const can_frame abort = sdoFrame(node, kSdoAbort, index, sub, kAbortTimeout);
      send(abort);
      return R::failure({SdoError::Kind::Timeout, 0, -ETIMEDOUT, ""});
    }
    if (rc == -EBADMSG) {
      ++counters_.malformed;
      continue;
    }
    if (rc < 0) {
      ++counters_.link_errors;
      return R::failure({SdoError::Kind::Link, 0, rc, "receive"});
    }
    if (f.can_id != kCobSdoTxBase + node) {
      dispatch(f);
      continue;
    }
    ++counters_.frames_received;
    if (f.can_dlc < 8) {
      ++counters_.malformed;
      return R::failure({SdoError::Kind::Protocol, 0, 0, "SDO reply shorter than 8 bytes"});
    }
    const uint16_t r_index = static_cast<uint16_t>(f.data[1] | f.data[2] << 8);
    if (r_index != index || f.data[3] != sub) {
      ++counters_.unexpected;  // a reply to someone else's request (another client)
      continue;
    }
    if (f.data[0] == kSdoAbort) {
      ++counters_.sdo_aborts;
      return R::failure({SdoError::Kind::Abort, le32(&f.data[4]), 0, ""});
    }
    return f;
  }
}

Result<SdoData, SdoError> CanOpenMaster::sdoUpload(uint8_t node, uint16_t index, uint8_t sub,
                                                   int timeout_ms) {
  using R = Result<SdoData, SdoError>;
  auto reply = sdoTransfer(node, sdoFrame(node, kSdoCcsUploadInitiate, index, sub, 0), index, sub,
                           timeout_ms);
  if (!reply) return R::failure(reply.error());
  const can_frame& f = reply.value();
  const uint8_t cmd = f.data[0];
  if ((cmd & kSdoCommandMask) != kSdoScsUploadResponse) {
    ++counters_.malformed;
    char d[48];
    std::snprintf(d, sizeof d, "unexpected command specifier 0x%02X", cmd);
    return R::failure({SdoError::Kind::Protocol, 0, 0, d});
  }
  if (!(cmd & kSdoExpedited)) {
    // A segmented upload: saccade reads only objects of up to 4 bytes. Tell the node we stop.
    send(sdoFrame(node, kSdoAbort, index, sub, kAbortCommandSpecifier));
    return R::failure({SdoError::Kind::Protocol, 0, 0, "segmented transfer not supported"});
  }
  SdoData d;
  d.size = (cmd & kSdoSizeIndicated) ? 4 - ((cmd >> 2) & 0x3) : 4;
  d.value = le32(&f.data[4]);
  if (d.size < 4) d.value &= (1u << (8 * d.size)) - 1;
  return d;
}

Result<Done, SdoError> CanOpenMaster::sdoDownload(uint8_t node, uint16_t index, uint8_t sub,
                                                  uint32_t value, unsigned size, int timeout_ms) {
  using R = Result<Done, SdoError>;
  if (size < 1 || size > 4) return R::failure({SdoError::Kind::Protocol, 0, 0, "size must be 1..4"});
  if (size < 4) value &= (1u << (8 * size)) - 1;
  auto reply = sdoTransfer(node, sdoFrame(node, sdoExpeditedDownload(size), index, sub, value),
                           index, sub, timeout_ms);
  if (!reply) return R::failure(reply.error());
  if (reply.value().data[0] != kSdoScsDownloadResponse) {
    ++counters_.malformed;
    char d[48];
    std::snprintf(d, sizeof d, "unexpected command specifier 0x%02X", reply.value().data[0]);
    return R::failure({SdoError::Kind::Protocol, 0, 0, d});
  }
  return Done{};
}

}  // namespace saccade::pantilt::canopen
