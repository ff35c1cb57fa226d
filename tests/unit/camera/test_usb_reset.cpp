// The USB reset: sysfs resolution against a fake sysfs tree, and the libusb path, which skips
// with the reason where this machine has no device to reset.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "usb/usb_reset.h"

namespace saccade::usb {
namespace {

namespace fs = std::filesystem;

// A sysfs tree shaped like the kernel's for one UVC camera on bus 1, port 2 (device 7), plus a
// platform (non-USB) video device.
class FakeSysfs : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/saccade-sysfs-XXXXXX";
    ASSERT_NE(mkdtemp(tmpl), nullptr);
    root = tmpl;
    const fs::path usbdev = root / "devices/pci0000:00/0000:00:14.0/usb1/1-2";
    const fs::path video = usbdev / "1-2:1.0/video4linux/video3";
    fs::create_directories(video);
    write(usbdev / "busnum", "1\n");
    write(usbdev / "devnum", "7\n");
    fs::create_directories(root / "class/video4linux");
    fs::create_directory_symlink("../../devices/pci0000:00/0000:00:14.0/usb1/1-2/1-2:1.0/video4linux/video3",
                                 root / "class/video4linux/video3");
    fs::create_directory_symlink("../../../1-2:1.0", video / "device");

    const fs::path vivid = root / "devices/platform/vivid.0/video4linux/video9";
    fs::create_directories(vivid);
    fs::create_directory_symlink("../../devices/platform/vivid.0/video4linux/video9", root / "class/video4linux/video9");
    fs::create_directory_symlink("../../../vivid.0", vivid / "device");
  }
  void TearDown() override { fs::remove_all(root); }
  static void write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }
  fs::path root;
};

TEST_F(FakeSysfs, FindsBusAndDeviceOfAUvcNode) {
  auto addr = usbAddressForVideoNode("/dev/video3", root.string());
  ASSERT_TRUE(addr) << addr.error();
  EXPECT_EQ(addr->bus, 1);
  EXPECT_EQ(addr->device, 7);
  EXPECT_EQ(fs::path(addr->sysfs_path).filename(), "1-2");
  auto bare = usbAddressForVideoNode("video3", root.string());
  ASSERT_TRUE(bare) << bare.error();
  EXPECT_EQ(bare->device, 7);
}

TEST_F(FakeSysfs, PlatformDeviceIsNotUsb) {
  auto addr = usbAddressForVideoNode("/dev/video9", root.string());
  ASSERT_FALSE(addr);
  EXPECT_NE(addr.error().find("is not a USB device"), std::string::npos) << addr.error();
}

TEST_F(FakeSysfs, MissingNodeNamesThePath) {
  auto addr = usbAddressForVideoNode("/dev/video5", root.string());
  ASSERT_FALSE(addr);
  EXPECT_NE(addr.error().find("class/video4linux/video5/device"), std::string::npos) << addr.error();
}

TEST_F(FakeSysfs, MalformedDevnumIsAnError) {
  write(root / "devices/pci0000:00/0000:00:14.0/usb1/1-2/devnum", "seven\n");
  auto addr = usbAddressForVideoNode("/dev/video3", root.string());
  ASSERT_FALSE(addr);
  EXPECT_NE(addr.error().find("busnum/devnum unreadable"), std::string::npos) << addr.error();
}

TEST_F(FakeSysfs, NotAVideoNode) {
  auto addr = usbAddressForVideoNode("/dev/sda", root.string());
  ASSERT_FALSE(addr);
  EXPECT_NE(addr.error().find("not a video node"), std::string::npos);
}

TEST_F(FakeSysfs, ResetterRemembersTheLocatedDevice) {
  LibusbResetter r(root.string());
  EXPECT_EQ(r.reset(), -ENOENT);  // nothing located yet
  EXPECT_NE(r.lastError().find("no USB device located"), std::string::npos);
  ASSERT_EQ(r.locate("/dev/video3"), 0) << r.lastError();
  ASSERT_TRUE(r.address());
  EXPECT_EQ(r.address()->device, 7);
  EXPECT_EQ(r.locate("/dev/video9"), -ENOENT);
  EXPECT_EQ(r.address()->device, 7) << "a failed locate must keep the last good address";
}

TEST(LibusbReset, AbsentAddressIsNoDevice) {
  // USB addresses are 1-127 per bus and buses are numbered from 1; bus 255 does not exist.
  std::string err;
  const int rc = resetUsbDevice(UsbAddress{255, 127, ""}, &err);
  if (rc == -EIO && err.rfind("libusb_init", 0) == 0) GTEST_SKIP() << "libusb cannot start here: " << err;
  EXPECT_EQ(rc, -ENODEV) << err;
  EXPECT_NE(err.find("bus 255 device 127"), std::string::npos) << err;
}

TEST(LibusbReset, ResetsARealCamera) {
  std::error_code ec;
  std::string node;
  for (const auto& e : fs::directory_iterator("/sys/class/video4linux", ec)) {
    node = "/dev/" + e.path().filename().string();
    break;
  }
  if (node.empty()) GTEST_SKIP() << "no V4L2 device in /sys/class/video4linux: no USB camera to reset";
  auto addr = usbAddressForVideoNode(node);
  if (!addr) GTEST_SKIP() << "first video device is not on USB: " << addr.error();
  if (!std::getenv("SACCADE_TEST_USB_RESET")) {
    GTEST_SKIP() << "found " << node << " on USB bus " << addr->bus << " device " << addr->device
                 << "; set SACCADE_TEST_USB_RESET=1 to really reset it";
  }
  std::string err;
  const int rc = resetUsbDevice(addr.value(), &err);
  if (rc == -EACCES) GTEST_SKIP() << err;
  EXPECT_EQ(rc, 0) << err;
}

}  // namespace
}  // namespace saccade::usb
