// libFuzzer target: Modbus TCP replies to the Modbus PTU driver (drivers/pantilt/modbus_ptu.h),
// through libmodbus and a real socket. A server thread on 127.0.0.1 answers each request the
// driver sends with the next scripted reply: a well-formed answer with fuzzed values, a frame
// with a fuzzed body (MBAP length right), an exception, raw bytes, silence or a closed
// connection. The script comes from the input; the driver's calls (configure, activate, moves,
// status polls, stop, recover) are chosen by the input too.
#include <fuzzer/FuzzedDataProvider.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <mutex>
#include <thread>
#include <vector>

#include "pantilt/clock.h"
#include "pantilt/modbus_ptu.h"

namespace {

using namespace saccade::pantilt;

struct Reply {
  enum Kind { Valid, Body, Exception, Raw, Silent, Close } kind = Valid;
  std::vector<std::uint8_t> bytes;  // Valid: register values; Body: fc + data; Raw: the bytes
  bool wrong_tid = false;
  bool wrong_unit = false;
};

class ScriptServer {
 public:
  ScriptServer() {
    listen_fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = 0;
    socklen_t len = sizeof a;
    if (listen_fd_ < 0 || ::bind(listen_fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
        ::listen(listen_fd_, 8) != 0 || ::getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&a), &len) != 0) {
      std::abort();
    }
    port_ = ntohs(a.sin_port);
    std::thread([this] { run(); }).detach();
  }
  int port() const { return port_; }

  void setScript(std::vector<Reply> script) {
    std::lock_guard<std::mutex> lock(mu_);
    script_ = std::move(script);
    next_ = 0;
    ++generation_;
  }

 private:
  static bool readFull(int fd, std::uint8_t* p, std::size_t n) {
    while (n > 0) {
      const ssize_t r = ::read(fd, p, n);
      if (r <= 0) return false;
      p += r;
      n -= static_cast<std::size_t>(r);
    }
    return true;
  }

  void run() {
    for (;;) {
      const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
      if (fd < 0) continue;
      const int one = 1;
      ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
      std::uint64_t gen;
      {
        std::lock_guard<std::mutex> lock(mu_);
        gen = generation_;
      }
      serve(fd, gen);
      ::close(fd);
    }
  }

  void serve(int fd, std::uint64_t gen) {
    for (;;) {
      std::uint8_t req[260];
      if (!readFull(fd, req, 7)) return;
      const std::size_t len = static_cast<std::size_t>(req[4] << 8 | req[5]);
      if (len < 2 || len > 253 || !readFull(fd, req + 7, len - 1)) return;
      Reply r;
      {
        std::lock_guard<std::mutex> lock(mu_);
        if (gen != generation_ || next_ >= script_.size()) return;  // an old connection, or the end
        r = script_[next_++];
      }
      std::vector<std::uint8_t> out;
      const std::uint8_t fc = req[7];
      auto frame = [&](const std::vector<std::uint8_t>& pdu) {
        out = {req[0], req[1], 0, 0, static_cast<std::uint8_t>((pdu.size() + 1) >> 8),
               static_cast<std::uint8_t>(pdu.size() + 1), req[6]};
        if (r.wrong_tid) out[1] ^= 0x5A;
        if (r.wrong_unit) out[6] ^= 0x01;
        out.insert(out.end(), pdu.begin(), pdu.end());
      };
      switch (r.kind) {
        case Reply::Valid: {
          std::vector<std::uint8_t> pdu{fc};
          if (fc == 1 || fc == 2 || fc == 3 || fc == 4) {
            const unsigned count = static_cast<unsigned>(req[10] << 8 | req[11]);
            const unsigned bytes = (fc <= 2) ? (count + 7) / 8 : 2 * count;
            pdu.push_back(static_cast<std::uint8_t>(bytes));
            for (unsigned i = 0; i < bytes; ++i) pdu.push_back(i < r.bytes.size() ? r.bytes[i] : 0);
          } else {
            pdu.insert(pdu.end(), req + 8, req + 12);  // writes echo address and value / count
          }
          frame(pdu);
          break;
        }
        case Reply::Body: frame(r.bytes); break;
        case Reply::Exception: frame({static_cast<std::uint8_t>(fc | 0x80), r.bytes.empty() ? std::uint8_t{4} : r.bytes[0]}); break;
        case Reply::Raw: out = r.bytes; break;
        case Reply::Silent: continue;
        case Reply::Close: return;
      }
      if (!out.empty() && ::send(fd, out.data(), out.size(), MSG_NOSIGNAL) < 0) return;
    }
  }

  int listen_fd_ = -1;
  int port_ = 0;
  std::mutex mu_;
  std::vector<Reply> script_;
  std::size_t next_ = 0;
  std::uint64_t generation_ = 0;
};

ScriptServer& server() {
  static ScriptServer* s = new ScriptServer();  // lives as long as the process (detached thread)
  return *s;
}

std::vector<Reply> makeScript(FuzzedDataProvider& in) {
  std::vector<Reply> script;
  const int n = in.ConsumeIntegralInRange<int>(0, 64);
  int slow = 0;  // silence, raw bytes and odd bodies cost a response or byte timeout: keep them few
  for (int i = 0; i < n && in.remaining_bytes() > 0; ++i) {
    Reply r;
    const int k = in.ConsumeIntegralInRange<int>(0, 15);
    if (k < 9) {
      r.kind = Reply::Valid;
      r.bytes = in.ConsumeBytes<std::uint8_t>(4);
    } else if (k < 11 && slow < 4) {  // a body shorter than its byte count waits a byte timeout
      r.kind = Reply::Body;
      ++slow;
      r.bytes = in.ConsumeBytes<std::uint8_t>(in.ConsumeIntegralInRange<std::size_t>(0, 12));
    } else if (k < 13) {
      r.kind = Reply::Exception;
      r.bytes = in.ConsumeBytes<std::uint8_t>(1);
    } else if (k == 13 && slow < 4) {
      r.kind = Reply::Raw;
      r.bytes = in.ConsumeBytes<std::uint8_t>(in.ConsumeIntegralInRange<std::size_t>(0, 16));
      ++slow;
    } else if (k == 14 && slow < 4) {
      r.kind = Reply::Silent;
      ++slow;
    } else {
      r.kind = Reply::Close;
    }
    if (r.kind == Reply::Valid || r.kind == Reply::Body) {
      const int w = in.ConsumeIntegralInRange<int>(0, 15);
      r.wrong_tid = w == 0;
      r.wrong_unit = w == 1;
    }
    script.push_back(std::move(r));
  }
  return script;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  ScriptServer& srv = server();
  ModbusPtuConfig cfg;
  cfg.link.kind = ModbusLinkConfig::Kind::Tcp;
  cfg.link.host = "127.0.0.1";
  cfg.link.port = srv.port();
  cfg.link.response_timeout_ms = 20;
  cfg.link.retries = in.ConsumeIntegralInRange<int>(0, 1);
  cfg.state_timeout_ms = 5;
  cfg.status_poll_interval_ms = 0;
  if (in.ConsumeBool()) cfg.registers.word_order = modbus::WordOrder::LowFirst;
  if (in.ConsumeBool()) cfg.registers.pan.halt.reset();
  if (in.ConsumeBool()) cfg.registers.tilt.status.address = 9;  // status words not adjacent
  PtuLimits limits;
  limits.policy = in.ConsumeBool() ? LimitPolicy::Clamp : LimitPolicy::Reject;
  const int ops = in.ConsumeIntegralInRange<int>(1, 24);
  std::vector<int> calls;
  std::vector<double> angles;
  for (int i = 0; i < ops; ++i) {
    calls.push_back(in.ConsumeIntegralInRange<int>(0, 9));
    angles.push_back(in.ConsumeFloatingPointInRange<double>(-400.0, 400.0));
  }
  srv.setScript(makeScript(in));

  SteadyClock clock;
  {
    ModbusPtu ptu(cfg, limits, clock);
    (void)ptu.configure();
    for (int i = 0; i < ops; ++i) {
      switch (calls[i]) {
        case 0: (void)ptu.configure(); break;
        case 1: (void)ptu.activate(); break;
        case 2: {
          auto r = ptu.moveTo(angles[i], angles[i] / 4);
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
        default: (void)ptu.activate(); break;
      }
      if (ptu.state() == PtuState::Fault && !ptu.lastFault()) __builtin_trap();  // a Fault says why
    }
    (void)ptu.cleanup();
  }
  srv.setScript({});  // whatever the server still reads belongs to no one
  return 0;
}
