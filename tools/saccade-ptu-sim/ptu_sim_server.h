// saccade-ptu-sim's server: a simulated pan-tilt drive (dynamics from saccade::sim::PtuModel)
// behind a Modbus register map, served over Modbus TCP and Modbus RTU on a pseudo-terminal with
// libmodbus, with fault injection (dropped replies, delays, exception codes, corrupted bytes).
// run() is thread-bound (one serving thread); setFaults(), injectDriveFault() and stats() are
// thread-safe.
#pragma once

#include <atomic>
#include <cstdint>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "common/result.h"
#include "pantilt/clock.h"
#include "pantilt/modbus_registers.h"
#include "sim/ptu_model.h"

typedef struct _modbus modbus_t;                  // NOLINT(modernize-use-using)
typedef struct _modbus_mapping_t modbus_mapping_t;  // NOLINT(modernize-use-using)

namespace saccade::ptusim {

struct SimFaults {
  double drop_percent = 0;     // requests answered with nothing
  int delay_ms = 0;            // added before every reply
  int exception_code = 0;      // 1..11: answer with this Modbus exception...
  int exception_every = 1;     // ...every Nth request (1 = all)
  double corrupt_percent = 0;  // replies with a flipped bit: RTU in the CRC, TCP in the MBAP transaction id
};

struct SimOptions {
  pantilt::modbus::RegisterMap map = pantilt::modbus::defaultRegisterMap();
  sim::PtuLimits limits;
  sim::PtuRinging ringing;
  int slave_id = 1;
  SimFaults faults;
  uint32_t seed = 1;
  double start_pan_deg = 0, start_tilt_deg = 0;
};

struct SimStats {
  uint64_t requests = 0;   // well-formed requests for this slave
  uint64_t replies = 0;
  uint64_t dropped = 0;
  uint64_t exceptions = 0;
  uint64_t corrupted = 0;
  uint64_t bad_frames = 0;  // CRC errors and broken requests received
  uint64_t set_points = 0;  // target writes that commanded a move
  int32_t max_abs_target = 0;  // largest |target| ever written, counts
  uint64_t tcp_clients = 0;
};

class PtuSimServer {
 public:
  PtuSimServer(SimOptions options, const pantilt::Clock& clock);
  ~PtuSimServer();
  PtuSimServer(const PtuSimServer&) = delete;
  PtuSimServer& operator=(const PtuSimServer&) = delete;

  // Listens on host:port (port 0 picks a free one); returns the port, or the error in words.
  Result<int, std::string> listenTcp(const std::string& host, int port);
  // Creates a pseudo-terminal; returns the slave's path (/dev/pts/N) for the Modbus master.
  Result<std::string, std::string> openRtu();

  // Serves until `stop` becomes true (checked every 20 ms).
  void run(const std::atomic<bool>& stop);
  // run() on an own thread, for tests.
  void start();
  void stop();

  void setFaults(const SimFaults& f);
  void injectDriveFault(bool pan, bool tilt);  // sets the status fault bits; the axes stop dead
  SimStats stats() const;
  sim::PtuSample sample() const;  // the simulated pose now

 private:
  void serveOne(modbus_t* ctx, int fd, bool* closed);
  void refreshLocked(double now);
  void applyWritesLocked(const uint8_t* query, int header, double now);
  bool replyLocked(modbus_t* ctx, const uint8_t* query, int length, int fd);
  double degrees(const pantilt::modbus::AxisRegisters& a, bool pan) const;

  SimOptions options_;
  const pantilt::Clock& clock_;
  mutable std::mutex mutex_;
  sim::PtuModel model_;
  modbus_mapping_t* mapping_ = nullptr;
  modbus_t* tcp_ = nullptr;
  modbus_t* rtu_ = nullptr;
  int listen_fd_ = -1;
  int pty_master_ = -1, pty_slave_ = -1;
  std::vector<int> clients_;
  bool enabled_[2] = {false, false};
  bool halted_[2] = {false, false};
  bool fault_[2] = {false, false};
  SimStats stats_;
  std::mt19937 rng_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
};

}  // namespace saccade::ptusim
