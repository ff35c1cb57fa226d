// spdlog asynchronous logger with a journal or stderr sink; structured events via sd_journal_sendv.
#include "output/logging.h"

#define SD_JOURNAL_SUPPRESS_LOCATION
#include <cctype>
#include <cstdlib>
#include <vector>

#include <sys/uio.h>

#include <spdlog/async.h>
#include <spdlog/sinks/sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/sinks/systemd_sink.h>
#include <spdlog/spdlog.h>
#include <systemd/sd-journal.h>

#include "common/printable.h"

namespace saccade::daemon::logging {
namespace {
Sink g_sink = Sink::Stderr;

// Every log line passes through printable() before its sink: a message may quote a file name or
// a request field, and a newline or an escape sequence there must not forge a journal line or
// reach an operator's terminal (issue 18).
class PrintableSink final : public spdlog::sinks::sink {
 public:
  explicit PrintableSink(std::shared_ptr<spdlog::sinks::sink> inner) : inner_(std::move(inner)) {}
  void log(const spdlog::details::log_msg& msg) override {
    const std::string text = printable(std::string_view(msg.payload.data(), msg.payload.size()));
    spdlog::details::log_msg copy(msg.time, msg.source, msg.logger_name, msg.level, text);
    copy.thread_id = msg.thread_id;
    inner_->log(copy);
  }
  void flush() override { inner_->flush(); }
  void set_pattern(const std::string& pattern) override { inner_->set_pattern(pattern); }
  void set_formatter(std::unique_ptr<spdlog::formatter> f) override { inner_->set_formatter(std::move(f)); }

 private:
  std::shared_ptr<spdlog::sinks::sink> inner_;
};
}  // namespace

Sink setup(const LoggingConfig& config) {
  const bool journal = config.sink == "journal" || (config.sink == "auto" && std::getenv("JOURNAL_STREAM") != nullptr);
  g_sink = journal ? Sink::Journal : Sink::Stderr;
  spdlog::init_thread_pool(8192, 1);
  std::shared_ptr<spdlog::sinks::sink> inner;
  if (journal) {
    inner = std::make_shared<spdlog::sinks::systemd_sink_mt>("saccaded");
  } else {
    inner = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
    inner->set_pattern("%Y-%m-%d %H:%M:%S.%e %^%-5l%$ [%t] %v");
  }
  auto logger =
      std::make_shared<spdlog::async_logger>("saccaded", std::make_shared<PrintableSink>(inner), spdlog::thread_pool(),
                                             spdlog::async_overflow_policy::overrun_oldest);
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

void event(std::string_view kind, const std::string& message, const std::vector<Field>& fields, Level level) {
  if (g_sink == Sink::Stderr) {
    if (level == Level::Error)
      spdlog::error("{}", message);
    else if (level == Level::Warning)
      spdlog::warn("{}", message);
    else
      spdlog::info("{}", message);
    return;
  }
  // The spdlog journal sink sends MESSAGE and PRIORITY only; structured fields go directly,
  // printable like every other line.
  std::vector<std::string> parts;
  parts.reserve(fields.size() + 4);
  parts.push_back("MESSAGE=" + printable(message));
  parts.push_back(level == Level::Error ? "PRIORITY=3" : level == Level::Warning ? "PRIORITY=4" : "PRIORITY=6");
  parts.push_back("SYSLOG_IDENTIFIER=saccaded");
  parts.push_back("SACCADE_EVENT=" + std::string(kind));
  for (const auto& [key, value] : fields) {
    std::string k = "SACCADE_";
    for (char ch : key)
      k += static_cast<char>(std::isalnum(static_cast<unsigned char>(ch)) ? std::toupper(static_cast<unsigned char>(ch))
                                                                          : '_');
    parts.push_back(k + "=" + printable(value));
  }
  std::vector<iovec> iov(parts.size());
  for (std::size_t i = 0; i < parts.size(); ++i) iov[i] = {parts[i].data(), parts[i].size()};
  sd_journal_sendv(iov.data(), static_cast<int>(iov.size()));
}

}  // namespace saccade::daemon::logging
