// Resets the USB device behind a V4L2 video node: sysfs gives its bus and device numbers, libusb
// (libusb_reset_device) does a port reset, which re-enumerates a wedged UVC camera.
// Thread-safety: free functions are reentrant; a LibusbResetter is thread-bound.
#pragma once

#include <optional>
#include <string>

#include "common/result.h"

namespace saccade::usb {

// Where a USB device sits: /dev/bus/usb/<bus>/<device>, and the sysfs folder that said so.
struct UsbAddress {
  int bus = 0;
  int device = 0;
  std::string sysfs_path;  // e.g. /sys/devices/pci0000:00/0000:00:14.0/usb1/1-1
};

// The USB device of a video node ("/dev/video0" or "video0"): follows
// <sysfs_root>/class/video4linux/videoN/device (the USB interface) up to the first folder holding
// busnum and devnum. Errors name the node and the sysfs path that was missing or malformed;
// a video device that is not on USB (a CSI sensor, vivid) is an error too.
Result<UsbAddress, std::string> usbAddressForVideoNode(const std::string& video_node,
                                                       const std::string& sysfs_root = "/sys");

// libusb_reset_device on the device at addr. 0 on success (also when the device re-enumerated
// under a new address, which libusb reports as NOT_FOUND after the reset), else -errno:
// -ENODEV no such device, -EACCES no permission on /dev/bus/usb (see docs/drivers-camera.md),
// -EIO libusb could not start or the reset failed. error (if given) says which.
int resetUsbDevice(const UsbAddress& addr, std::string* error = nullptr);

// The camera's hook: remembers the device of the last opened node (while its sysfs entry exists)
// so that it can still be reset after the video node stopped answering.
class UsbDeviceResetter {
 public:
  virtual ~UsbDeviceResetter() = default;
  // Finds and remembers the USB device behind video_node; 0 or -errno (the camera works without).
  virtual int locate(const std::string& video_node) = 0;
  // Resets the remembered device; 0 or -errno. -ENOENT when nothing was located.
  virtual int reset() = 0;
  virtual const std::string& lastError() const = 0;
};

class LibusbResetter final : public UsbDeviceResetter {
 public:
  explicit LibusbResetter(std::string sysfs_root = "/sys") : sysfs_root_(std::move(sysfs_root)) {}
  int locate(const std::string& video_node) override;
  int reset() override;
  const std::string& lastError() const override { return last_error_; }
  const std::optional<UsbAddress>& address() const { return address_; }

 private:
  std::string sysfs_root_;
  std::optional<UsbAddress> address_;
  std::string last_error_;
};

}  // namespace saccade::usb
