// saccade-ptu-sim: a simulated pan-tilt drive speaking Modbus TCP on 127.0.0.1:PORT and Modbus
// RTU on a pseudo-terminal, with the register map of pantilt/modbus_registers.h and fault
// injection; a conforming Modbus server (exception codes 1-4, MBAP and unit id checks, every client
// framed on its own; see ptu_sim_server.h). Prints "tcp HOST:PORT" and "rtu /dev/pts/N" on stdout, then serves until
// SIGINT or SIGTERM.
#include <csignal>
#include <cstdio>
#include <iostream>

#include <CLI/CLI.hpp>

#include "ptu_sim_server.h"

namespace {
std::atomic<bool> g_stop{false};
void onSignal(int) { g_stop = true; }
}  // namespace

int main(int argc, char** argv) {
  using namespace saccade;  // NOLINT(google-build-using-namespace)
  CLI::App app{"saccade-ptu-sim: a simulated pan-tilt unit on Modbus TCP and RTU"};
  std::string host = "127.0.0.1";
  int port = 1502;
  bool no_tcp = false, rtu = false;
  ptusim::SimOptions o;
  double counts_per_degree = 100.0;
  app.add_option("--host", host, "TCP address to listen on")->capture_default_str();
  app.add_option("--port", port, "TCP port (0: pick a free one)")->capture_default_str()->check(CLI::Range(0, 65535));
  app.add_flag("--no-tcp", no_tcp, "do not serve Modbus TCP");
  app.add_flag("--rtu", rtu, "serve Modbus RTU on a pseudo-terminal (its path is printed)");
  app.add_option("--slave-id", o.slave_id, "Modbus slave / unit id")->capture_default_str()->check(CLI::Range(1, 247));
  app.add_option("--counts-per-degree", counts_per_degree, "position scale of both axes")->capture_default_str();
  app.add_option("--pan-min", o.limits.pan_min_deg, "pan limit, degrees")->capture_default_str();
  app.add_option("--pan-max", o.limits.pan_max_deg, "pan limit, degrees")->capture_default_str();
  app.add_option("--tilt-min", o.limits.tilt_min_deg, "tilt limit, degrees")->capture_default_str();
  app.add_option("--tilt-max", o.limits.tilt_max_deg, "tilt limit, degrees")->capture_default_str();
  app.add_option("--max-velocity", o.limits.max_velocity_dps, "deg/s per axis")->capture_default_str();
  app.add_option("--max-accel", o.limits.max_accel_dps2, "deg/s^2 per axis")->capture_default_str();
  app.add_option("--ringing", o.ringing.amplitude_deg_per_dps,
                 "ringing amplitude after a stop, deg per deg/s of approach speed (0: none)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_option("--drop-percent", o.faults.drop_percent, "answer this % of requests with nothing")
      ->check(CLI::Range(0.0, 100.0));
  app.add_option("--delay-ms", o.faults.delay_ms, "delay before every reply")->check(CLI::Range(0, 60000));
  app.add_option("--exception", o.faults.exception_code, "answer with this Modbus exception code (1-11)")
      ->check(CLI::Range(1, 11));
  app.add_option("--exception-every", o.faults.exception_every, "...every Nth request")->check(CLI::Range(1, 1000000));
  app.add_option("--corrupt-percent", o.faults.corrupt_percent,
                 "corrupt this % of replies (RTU: CRC, TCP: transaction id)")
      ->check(CLI::Range(0.0, 100.0));
  app.add_option("--max-clients", o.max_clients, "TCP connections served at once (one more is closed)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1024));
  app.add_option("--frame-timeout-ms", o.frame_timeout_ms,
                 "a TCP client whose request is not complete this long after its first byte is dropped")
      ->capture_default_str()
      ->check(CLI::Range(1, 3600000));
  app.add_option("--idle-timeout-ms", o.idle_timeout_ms,
                 "a TCP client that sends nothing this long is closed, so idle connections cannot lock the master out")
      ->capture_default_str()
      ->check(CLI::Range(100, 86400000));
  app.add_option("--seed", o.seed, "random seed for the fault injection")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  o.map.pan.counts_per_degree = o.map.tilt.counts_per_degree = counts_per_degree;
  if (counts_per_degree == 0) {
    std::cerr << "saccade-ptu-sim: --counts-per-degree must not be 0\n";
    return 64;
  }
  if (no_tcp && !rtu) {
    std::cerr << "saccade-ptu-sim: nothing to serve (--no-tcp without --rtu)\n";
    return 64;
  }

  pantilt::SteadyClock clock;
  ptusim::PtuSimServer server(o, clock);
  if (!no_tcp) {
    auto p = server.listenTcp(host, port);
    if (!p) {
      std::cerr << "saccade-ptu-sim: " << p.error() << "\n";
      return 69;  // EX_UNAVAILABLE
    }
    std::printf("tcp %s:%d\n", host.c_str(), p.value());
  }
  if (rtu) {
    auto path = server.openRtu();
    if (!path) {
      std::cerr << "saccade-ptu-sim: " << path.error() << "\n";
      return 71;  // EX_OSERR
    }
    std::printf("rtu %s\n", path.value().c_str());
  }
  std::fflush(stdout);
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  std::signal(SIGPIPE, SIG_IGN);
  server.run(g_stop);
  const auto s = server.stats();
  auto u = [](uint64_t v) { return static_cast<unsigned long long>(v); };
  std::fprintf(stderr,
               "saccade-ptu-sim: %llu requests, %llu replies, %llu dropped, %llu exceptions, %llu corrupted, "
               "%llu refused, %llu bad frames, %llu not Modbus, %llu for other units, %llu clients dropped\n",
               u(s.requests), u(s.replies), u(s.dropped), u(s.exceptions), u(s.corrupted), u(s.refused),
               u(s.bad_frames), u(s.not_modbus), u(s.other_unit), u(s.clients_dropped));
  return 0;
}
