// The CANopen master alone against the node simulator: SDO decoding and abort texts.
#include <gtest/gtest.h>

#include "can/socketpair_transport.h"
#include "pantilt/canopen_master.h"
#include "pantilt/cia402_node_sim.h"

namespace saccade::pantilt::canopen {
namespace {

class MasterTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto bus = can::makeSocketPairBus();
    ASSERT_TRUE(bus);
    master_end_ = std::move(bus.value().master);
    sim_ = std::make_unique<Cia402NodeSimulator>(std::move(bus.value().nodes),
                                                 std::vector<SimNodeConfig>{{5, -100, 100, 42, 0, 5}});
    sim_->start();
    master_ = std::make_unique<CanOpenMaster>(*master_end_, clock_);
  }
  void TearDown() override { sim_->stop(); }
  SteadyClock clock_;
  std::unique_ptr<can::FdTransport> master_end_;
  std::unique_ptr<Cia402NodeSimulator> sim_;
  std::unique_ptr<CanOpenMaster> master_;
};

TEST_F(MasterTest, ExpeditedUploadDecodesSizeAndValue) {
  auto t = master_->sdoUpload(5, kDeviceType, 0, 100);
  ASSERT_TRUE(t);
  EXPECT_EQ(t.value().value, kDeviceTypeServoDrive);
  EXPECT_EQ(t.value().size, 4u);
  auto sw = master_->sdoUpload(5, kStatusword, 0, 100);
  ASSERT_TRUE(sw);
  EXPECT_EQ(sw.value().size, 2u);
  EXPECT_EQ(decodeDriveState(static_cast<uint16_t>(sw.value().value)), DriveState::SwitchOnDisabled);
  auto pos = master_->sdoUpload(5, kPositionActual, 0, 100);
  ASSERT_TRUE(pos);
  EXPECT_EQ(static_cast<int32_t>(pos.value().value), 42);
  auto lim = master_->sdoUpload(5, kSoftwarePositionLimit, 1, 100);
  ASSERT_TRUE(lim);
  EXPECT_EQ(static_cast<int32_t>(lim.value().value), -100);
}

TEST_F(MasterTest, DownloadThenUploadRoundTrips) {
  ASSERT_TRUE(master_->sdoDownload(5, kProfileVelocity, 0, 123456, 4, 100));
  auto v = master_->sdoUpload(5, kProfileVelocity, 0, 100);
  ASSERT_TRUE(v);
  EXPECT_EQ(v.value().value, 123456u);
  ASSERT_TRUE(master_->sdoDownload(5, kTargetPosition, 0, static_cast<uint32_t>(-77), 4, 100));
  EXPECT_EQ(static_cast<int32_t>(master_->sdoUpload(5, kTargetPosition, 0, 100).value().value), -77);
}

TEST_F(MasterTest, AbortsAreDecoded) {
  auto none = master_->sdoUpload(5, 0x2345, 0, 100);
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().kind, SdoError::Kind::Abort);
  EXPECT_EQ(none.error().abort_code, kAbortNoObject);
  EXPECT_EQ(describe(none.error(), true, 5, 0x2345, 0),
            "SDO upload 0x2345:00 from node 5: abort 0x06020000 (object does not exist in the "
            "object dictionary)");
  auto ro = master_->sdoDownload(5, kStatusword, 0, 1, 2, 100);
  ASSERT_FALSE(ro);
  EXPECT_EQ(ro.error().abort_code, kAbortReadOnly);
  auto len = master_->sdoDownload(5, kControlword, 0, 6, 4, 100);
  ASSERT_FALSE(len);
  EXPECT_EQ(len.error().abort_code, kAbortLengthTooHigh);
  auto mode = master_->sdoDownload(5, kModesOfOperation, 0, 3, 1, 100);
  ASSERT_FALSE(mode);
  EXPECT_EQ(mode.error().abort_code, kAbortInvalidValue);
  auto sub = master_->sdoUpload(5, kStatusword, 1, 100);
  ASSERT_FALSE(sub);
  EXPECT_EQ(sub.error().abort_code, kAbortNoSubIndex);
  EXPECT_EQ(master_->counters().sdo_aborts, 5u);
}

TEST_F(MasterTest, TimeoutOnUnknownNodeAndLateRepliesAreIgnored) {
  auto r = master_->sdoUpload(9, kStatusword, 0, 30);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().kind, SdoError::Kind::Timeout);
  EXPECT_EQ(master_->counters().sdo_timeouts, 1u);
  // The next transfer to a live node still gets its own reply.
  auto t = master_->sdoUpload(5, kDeviceType, 0, 100);
  ASSERT_TRUE(t);
}

TEST_F(MasterTest, NmtStartBringsHeartbeatsAndTpdos) {
  ASSERT_TRUE(master_->sdoDownload(5, kProducerHeartbeatTime, 0, 10, 2, 100));
  ASSERT_EQ(master_->sendNmt(NmtCommand::Start, 5), 0);
  for (int i = 0; i < 50 && master_->monitor(5).heartbeats < 3; ++i) master_->poll(10);
  const NodeMonitor& m = master_->monitor(5);
  EXPECT_GE(m.heartbeats, 3u);
  EXPECT_EQ(m.nmt_state, NmtState::Operational);
  EXPECT_TRUE(m.tpdo_seen);
  EXPECT_EQ(m.position, 42);
  EXPECT_EQ(decodeDriveState(m.statusword), DriveState::SwitchOnDisabled);
  EXPECT_EQ(m.boot_ups, 1u);
}

TEST(Cia402Objects, StateDecodingCoversThePowerStates) {
  for (DriveState s : {DriveState::NotReadyToSwitchOn, DriveState::SwitchOnDisabled,
                       DriveState::ReadyToSwitchOn, DriveState::SwitchedOn,
                       DriveState::OperationEnabled, DriveState::QuickStopActive,
                       DriveState::FaultReactionActive, DriveState::Fault}) {
    // Other bits (remote, target reached, voltage) do not change the decoded state.
    EXPECT_EQ(decodeDriveState(driveStateBits(s) | kSwRemote | kSwTargetReached | kSwVoltageEnabled), s);
  }
  EXPECT_EQ(sdoExpeditedDownload(4), 0x23);
  EXPECT_EQ(sdoExpeditedDownload(2), 0x2B);
  EXPECT_EQ(sdoExpeditedDownload(1), 0x2F);
  EXPECT_EQ(sdoExpeditedUploadResponse(2), 0x4B);
  EXPECT_STREQ(emcyText(0x2310), "continuous over-current");
  EXPECT_STREQ(emcyText(0x4999), "temperature");
}

}  // namespace
}  // namespace saccade::pantilt::canopen
