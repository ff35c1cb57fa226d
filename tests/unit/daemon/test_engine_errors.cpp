// The command methods' errors (issue 28: one error convention): each returns a Status whose code
// is the one the client is answered with (docs/protocol.md), chosen by the engine, and whose
// message reaches the reply unchanged.
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>

#include <fcntl.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/error.h"
#include "config/config.h"
#include "control/protocol.h"
#include "engine/engine.h"
#include "engine/engine_params.h"

namespace saccade::daemon {
namespace {

using nlohmann::json;

// The code as the client reads it from the reply line the controller sends for status.
std::string clientCode(const Status& status) {
  EXPECT_FALSE(status.ok());
  if (status.ok()) return "ok";
  const json reply = json::parse(protocol::errorReply(json(7), status.error()));
  EXPECT_EQ(reply["error"]["message"], status.error().message);
  return reply["error"]["code"].get<std::string>();
}

class EngineErrors : public ::testing::Test {
 protected:
  void SetUp() override {
    const Config config =
        parseConfig("sim:\n  scene: " + std::string(SACCADE_SOURCE_DIR) + "/config/scenes/default.yaml\n",
                    "saccaded.yaml", SACCADE_SOURCE_DIR "/config");
    auto made = makeSearchEngine(config, counters_);
    ASSERT_TRUE(made.ok()) << made.error().message;
    engine_ = std::move(made).value();
    EngineSink sink;
    sink.event = [](const std::string&, const json&, const std::string&) {};
    sink.state = [](const std::string&, const std::string&) {};
    sink.wake = [] {};
    engine_->attach(std::move(sink));
  }
  Counters counters_;
  std::unique_ptr<SearchEngine> engine_;
};

TEST_F(EngineErrors, CommandsTheIdleEngineRefusesAreInvalidState) {
  EXPECT_EQ(clientCode(engine_->resume()), "invalid_state");
  EXPECT_EQ(engine_->resume().error().message, "the search is not paused");
  EXPECT_EQ(clientCode(engine_->pause()), "invalid_state");
  EXPECT_EQ(engine_->pause().error().message, "no search is running");
  EXPECT_EQ(clientCode(engine_->stop()), "invalid_state");
  EXPECT_EQ(engine_->stop().error().message, "no search is running");
  RecordStats stats;
  EXPECT_EQ(clientCode(engine_->recordStop(stats)), "invalid_state");
  EXPECT_EQ(engine_->recordStop(stats).error().message, "no recording is running (record start starts one)");
  // drivers.base is not external in the simulated world.
  const Status confirmed = engine_->baseConfirm(1, true, std::nullopt, "");
  EXPECT_EQ(clientCode(confirmed), "invalid_state");
  EXPECT_EQ(confirmed.error().message, "this daemon's robot base is not external (drivers.base: sim)");
}

TEST_F(EngineErrors, ARequestCheckAndStartRefuseWithInvalidState) {
  SearchRequest r;
  r.strategy = "no-such-strategy";
  std::string sample;
  const Status checked = engine_->check(r, sample);
  EXPECT_EQ(clientCode(checked), "invalid_state");
  EXPECT_EQ(checked.error().message, "unknown strategy no-such-strategy");
  // The scene's own sample where the request names none.
  r.strategy.clear();
  ASSERT_TRUE(engine_->check(r, sample).ok());
  EXPECT_FALSE(sample.empty());
  // A sample that could not be prepared: its words, invalid_state.
  PreparedSample prepared;
  prepared.path = sample;
  prepared.error = "sample " + sample + ": cannot be read";
  const Status started = engine_->start(r, prepared);
  EXPECT_EQ(clientCode(started), "invalid_state");
  EXPECT_EQ(started.error().message, prepared.error);
}

TEST_F(EngineErrors, ASnapshotBeforeAnyMapsIsInvalidStateNotAnIoError) {
  std::string dir = (std::filesystem::temp_directory_path() / "saccade-engine-errors-XXXXXX").string();
  ASSERT_NE(::mkdtemp(dir.data()), nullptr);
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  ASSERT_GE(fd, 0);
  OutputDir out{fd, dir, Peer::self(), {}};
  out.client = true;
  json files = json::object();
  const Status written = engine_->snapshot(out, files);
  EXPECT_EQ(clientCode(written), "invalid_state");
  EXPECT_EQ(written.error().message, "nothing to write yet: no search has produced maps or frames");
  EXPECT_TRUE(files.empty());
  ::close(fd);
  std::filesystem::remove_all(dir);
}

// An engine that overrides none of the optional commands refuses them as before.
class Bare final : public SearchEngine {
 public:
  void attach(EngineSink) override {}
  void startThreads(ThreadGroup&) override {}
  Status check(const SearchRequest&, std::string&) const override { return Ok{}; }
  Status start(const SearchRequest&, const PreparedSample&) override { return Ok{}; }
  Status stop() override { return Ok{}; }
  Status pause() override { return Ok{}; }
  Status resume() override { return Ok{}; }
  void poll() override {}
  void halt() override {}
  json status() const override { return json::object(); }
  Status snapshot(const OutputDir&, json&) override { return Ok{}; }
  void reconfigure(const Config&) override {}
};

TEST(EngineErrorsDefaults, TheOptionalCommandsOfAnEngineWithoutThemAreInvalidState) {
  Bare e;
  EXPECT_EQ(clientCode(e.baseConfirm(1, true, std::nullopt, "")), "invalid_state");
  EXPECT_EQ(clientCode(e.recordStart(RecordTarget{})), "invalid_state");
  RecordStats s;
  EXPECT_EQ(clientCode(e.recordStop(s)), "invalid_state");
  EXPECT_EQ(e.recordStop(s).error().message, "this build has no search engine to record");
}

// The codes' wire names did not move with the enum into core/common.
TEST(EngineErrorsDefaults, TheWireNamesOfTheCodesAreThoseOfTheProtocol) {
  EXPECT_EQ(protocol::toString(ErrorCode::InvalidState), "invalid_state");
  EXPECT_EQ(protocol::toString(ErrorCode::IoError), "io_error");
  EXPECT_EQ(protocol::toString(ErrorCode::NotFound), "not_found");
  EXPECT_EQ(protocol::toString(ErrorCode::NoEngine), "no_engine");
  EXPECT_EQ(protocol::toString(ErrorCode::BadRequest), "bad_request");
  EXPECT_EQ(protocol::toString(ErrorCode::PermissionDenied), "permission_denied");
  EXPECT_EQ(protocol::toString(ErrorCode::Busy), "busy");
  EXPECT_EQ(protocol::toString(ErrorCode::Internal), "internal");
  // An Error's reply is byte for byte the (code, message) reply.
  const Error e{ErrorCode::IoError, "cannot write x.png: No space left on device"};
  EXPECT_EQ(protocol::errorReply(json("a"), e), protocol::errorReply(json("a"), e.code, e.message));
  // fail() converts into a Result of any value type.
  const Result<int, Error> r = fail(ErrorCode::NotFound, "gone");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::NotFound);
  EXPECT_EQ(r.error().message, "gone");
}

}  // namespace
}  // namespace saccade::daemon
