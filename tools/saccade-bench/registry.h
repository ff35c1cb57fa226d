// saccade-bench's subcommand registry: each cmd_*.cpp registers its subcommands at static
// initialisation, so modules add experiments without touching main.cpp.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace saccade::bench {

struct Command {
  std::string parent;       // "" for top level, "perf" for `saccade-bench perf NAME`
  std::string name;
  std::string description;
  // Adds options to sub and sets its callback. The callback returns the process exit code
  // through setExitCode().
  std::function<void(CLI::App& sub)> setup;
};

std::vector<Command>& registry();
void setExitCode(int code);
int exitCode();

struct Registrar {
  explicit Registrar(Command c) { registry().push_back(std::move(c)); }
};

}  // namespace saccade::bench
