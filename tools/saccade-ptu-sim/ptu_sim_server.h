// saccade-ptu-sim's server: a simulated pan-tilt drive (dynamics from saccade::sim::PtuModel)
// behind a Modbus register map, served over Modbus TCP and Modbus RTU on a pseudo-terminal, with
// fault injection (dropped replies, delays, exception codes, corrupted bytes).
//
// A conforming Modbus server: every connection (each TCP client, the RTU line) has its own bounded
// receive buffer and is framed by the server itself from one poll loop, so a client that sends a
// request a byte at a time, or half a request, delays nobody else. TCP frames are checked (MBAP
// protocol identifier 0, length 2..254, unit identifier); requests get exception 1 (illegal
// function: any function code but 1-6, 15, 16, 23, exception codes 0x80.. included), 2 (illegal data
// address), 3 (illegal data value: a quantity out of range, a byte count or MBAP length that does
// not match the data, a coil value other than 0x0000 / 0xFF00, a target outside the limits, which
// also raises the axis' drive fault) or 4 (server device failure: a target written to an axis in
// fault). docs/results.md, "saccade-ptu-sim conformance", has the table.
//
// run() / serveOnce() are thread-bound (one serving thread); listenTcp(), openRtu() and adopt()
// belong to that thread too (call them before start()). setFaults(), injectDriveFault(), stats()
// and sample() are thread-safe.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "common/mutex.h"
#include "common/result.h"
#include "pantilt/clock.h"
#include "pantilt/modbus_registers.h"
#include "sim/ptu_model.h"

typedef struct _modbus modbus_t;  // NOLINT(modernize-use-using)

namespace saccade::ptusim {

struct SimFaults {
  double drop_percent = 0;     // requests answered with nothing
  int delay_ms = 0;            // added before every reply (per connection: others are not delayed)
  int exception_code = 0;      // 1..11: answer with this Modbus exception...
  int exception_every = 1;     // ...every Nth request (1 = all)
  double corrupt_percent = 0;  // replies with a flipped bit: RTU in the CRC, TCP in the MBAP transaction id
};

struct SimOptions {
  pantilt::modbus::RegisterMap map = pantilt::modbus::defaultRegisterMap();
  sim::PtuLimits limits;
  sim::PtuRinging ringing;
  int slave_id = 1;  // RTU address; on TCP the unit identifier (0 and 0xFF are answered too)
  SimFaults faults;
  uint32_t seed = 1;
  double start_pan_deg = 0, start_tilt_deg = 0;
  int max_clients = 16;         // TCP connections served at once; one more is accepted and closed
  int frame_timeout_ms = 5000;  // a TCP request must be complete this long after its first byte
  // A TCP connection that sends nothing this long is closed: 16 idle ones locked the master out for
  // as long as they stayed open (issue 27).
  int idle_timeout_ms = 60000;
  int rtu_gap_ms = 20;  // RTU: the silence that ends a frame (t3.5, generous for a pty)
};

struct SimStats {
  uint64_t requests = 0;  // well-formed requests for this slave / unit
  uint64_t replies = 0;
  uint64_t dropped = 0;     // fault injection: answered with nothing
  uint64_t exceptions = 0;  // fault injection: answered with the injected exception
  uint64_t refused = 0;     // answered with an exception of the drive's own (codes 1-4)
  uint64_t corrupted = 0;
  uint64_t bad_frames = 0;       // RTU CRC errors and garbage; TCP frames with an MBAP length out of range
  uint64_t not_modbus = 0;       // TCP frames whose protocol identifier is not 0: dropped unanswered
  uint64_t other_unit = 0;       // requests for another unit id / slave address: not answered
  uint64_t set_points = 0;       // target writes that commanded a move
  int32_t max_abs_target = 0;    // largest |target| ever accepted, counts
  uint64_t tcp_clients = 0;      // TCP connections accepted
  uint64_t clients_dropped = 0;  // closed by the server: bad MBAP length, frame timeout, max_clients
};

class PtuSimServer {
 public:
  enum class Link { Tcp, Rtu };

  PtuSimServer(SimOptions options, const pantilt::Clock& clock);
  ~PtuSimServer();
  PtuSimServer(const PtuSimServer&) = delete;
  PtuSimServer& operator=(const PtuSimServer&) = delete;

  // Listens on host:port (port 0 picks a free one); returns the port, or the error in words.
  Result<int, std::string> listenTcp(const std::string& host, int port);
  // Creates a pseudo-terminal; returns the slave's path (/dev/pts/N) for the Modbus master.
  Result<std::string, std::string> openRtu();
  // Serves a connected stream socket as one more Modbus TCP client, or as an RTU line; the server
  // closes it when the peer does or when it must drop the client (tests and the fuzzer).
  void adopt(int fd, Link link);

  // Serves until `stop` becomes true (checked every 20 ms).
  void run(const std::atomic<bool>& stop);
  // One round of run(): waits at most timeout_ms for I/O or a timer of its own, then serves what
  // is ready. Returns whether anything was read, written, framed or closed.
  bool serveOnce(int timeout_ms);
  // run() on an own thread, for tests.
  void start();
  void stop();

  void setFaults(const SimFaults& f);
  void injectDriveFault(bool pan, bool tilt);  // sets the status fault bits; the axes stop dead
  SimStats stats() const;
  sim::PtuSample sample() const;  // the simulated pose now
  size_t connections() const;     // served connections (the RTU line included); serving thread only

 private:
  struct Connection;
  using IoClock = std::chrono::steady_clock;

  void accept();
  void receive(Connection& c, IoClock::time_point now);
  void send(Connection& c);
  bool serveBuffered(Connection& c, IoClock::time_point now);
  void serveFrame(Connection& c, size_t length);
  // A request PDU for this drive: the reply PDU, or nothing (no reply: fault injection).
  std::optional<std::vector<uint8_t>> handleLocked(const uint8_t* pdu, size_t n, bool broadcast, bool* corrupt)
      SACCADE_REQUIRES(mutex_);
  std::vector<uint8_t> executeLocked(const uint8_t* pdu, size_t n, bool broadcast, double now) SACCADE_REQUIRES(mutex_);
  // Writes regs (the holding registers with a request's values) if the drive takes them: 0, or the
  // Modbus exception code.
  uint8_t writeHoldingLocked(std::vector<uint16_t>& regs, unsigned addr, unsigned qty, double now)
      SACCADE_REQUIRES(mutex_);
  uint8_t checkTargetsLocked(const std::vector<uint16_t>& regs, int addr, int count, double now)
      SACCADE_REQUIRES(mutex_);
  void applyWritesLocked(pantilt::modbus::Table table, int addr, int count, double now) SACCADE_REQUIRES(mutex_);
  void faultLocked(bool pan, bool tilt, double now) SACCADE_REQUIRES(mutex_);
  void refreshLocked(double now) SACCADE_REQUIRES(mutex_);
  double degrees(const pantilt::modbus::AxisRegisters& a) const SACCADE_REQUIRES(mutex_);

  SimOptions options_;
  const pantilt::Clock& clock_;
  mutable saccade::Mutex mutex_;
  sim::PtuModel model_ SACCADE_GUARDED_BY(mutex_);
  // The four data tables.
  std::vector<uint8_t> coils_ SACCADE_GUARDED_BY(mutex_), discrete_ SACCADE_GUARDED_BY(mutex_);
  std::vector<uint16_t> holding_ SACCADE_GUARDED_BY(mutex_), input_ SACCADE_GUARDED_BY(mutex_);
  modbus_t* tcp_ = nullptr;  // for modbus_tcp_listen() only: the server frames and answers itself
  int listen_fd_ = -1;
  int pty_master_ = -1, pty_slave_ = -1;
  std::vector<std::unique_ptr<Connection>> conns_;  // serving thread only
  bool enabled_[2] SACCADE_GUARDED_BY(mutex_) = {false, false};
  bool halted_[2] SACCADE_GUARDED_BY(mutex_) = {false, false};
  bool fault_[2] SACCADE_GUARDED_BY(mutex_) = {false, false};
  SimStats stats_ SACCADE_GUARDED_BY(mutex_);
  std::mt19937 rng_ SACCADE_GUARDED_BY(mutex_);
  std::thread thread_;
  std::atomic<bool> stop_{false};
};

}  // namespace saccade::ptusim
