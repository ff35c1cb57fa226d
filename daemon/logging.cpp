// spdlog asynchronous logger with a journal or stderr sink; structured events via sd_journal_sendv.
#include "logging.h"

#define SD_JOURNAL_SUPPRESS_LOCATION
#include <sys/uio.h>
#include <systemd/sd-journal.h>

#include <cctype>
#include <cstdlib>
#include <vector>

#include <spdlog/async.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/sinks/systemd_sink.h>
#include <spdlog/spdlog.h>

namespace saccade::daemon::logging {
namespace {
Sink g_sink = Sink::Stderr;
}

Sink setup(const LoggingConfig& config) {
  const bool journal = config.sink == "journal" || (config.sink == "auto" && std::getenv("JOURNAL_STREAM") != nullptr);
  g_sink = journal ? Sink::Journal : Sink::Stderr;
  spdlog::init_thread_pool(8192, 1);
  std::shared_ptr<spdlog::logger> logger;
  if (journal) {
    logger = spdlog::create_async_nb<spdlog::sinks::systemd_sink_mt>("saccaded", "saccaded");
  } else {
    logger = spdlog::create_async_nb<spdlog::sinks::stderr_color_sink_mt>("saccaded");
    logger->set_pattern("%Y-%m-%d %H:%M:%S.%e %^%-5l%$ [%t] %v");
  }
  spdlog::set_default_logger(logger);
  setLevel(config.level);
  spdlog::flush_on(spdlog::level::warn);
  return g_sink;
}

void setLevel(const std::string& level) { spdlog::set_level(spdlog::level::from_str(level)); }

Sink sink() { return g_sink; }

void shutdown() {
  if (auto l = spdlog::default_logger()) l->flush();
  spdlog::shutdown();
}

void event(std::string_view kind, const std::string& message, const std::vector<Field>& fields, bool warning) {
  if (g_sink == Sink::Stderr) {
    if (warning) spdlog::warn("{}", message);
    else spdlog::info("{}", message);
    return;
  }
  // The spdlog journal sink sends MESSAGE and PRIORITY only; structured fields go directly.
  std::vector<std::string> parts;
  parts.reserve(fields.size() + 4);
  parts.push_back("MESSAGE=" + message);
  parts.push_back(warning ? "PRIORITY=4" : "PRIORITY=6");
  parts.push_back("SYSLOG_IDENTIFIER=saccaded");
  parts.push_back("SACCADE_EVENT=" + std::string(kind));
  for (const auto& [key, value] : fields) {
    std::string k = "SACCADE_";
    for (char ch : key) k += static_cast<char>(std::isalnum(static_cast<unsigned char>(ch)) ? std::toupper(static_cast<unsigned char>(ch)) : '_');
    parts.push_back(k + "=" + value);
  }
  std::vector<iovec> iov(parts.size());
  for (std::size_t i = 0; i < parts.size(); ++i) iov[i] = {parts[i].data(), parts[i].size()};
  sd_journal_sendv(iov.data(), static_cast<int>(iov.size()));
}

}  // namespace saccade::daemon::logging
