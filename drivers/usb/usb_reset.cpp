// sysfs walk from a video node to its USB device, and the libusb port reset.
#include "usb/usb_reset.h"

#include <libusb.h>

#include <cerrno>
#include <charconv>
#include <filesystem>
#include <fstream>
#include <memory>
#include <system_error>

namespace saccade::usb {
namespace {

namespace fs = std::filesystem;

// Reads a sysfs attribute holding one decimal number ("5\n").
std::optional<int> readNumber(const fs::path& file) {
  std::ifstream in(file);
  std::string text;
  if (!in || !std::getline(in, text)) return std::nullopt;
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  int value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size() || value <= 0) return std::nullopt;
  return value;
}

int fromLibusb(int rc) {
  switch (rc) {
    case LIBUSB_SUCCESS: return 0;
    case LIBUSB_ERROR_ACCESS: return -EACCES;
    case LIBUSB_ERROR_NO_DEVICE: return -ENODEV;
    case LIBUSB_ERROR_NOT_FOUND: return -ENOENT;
    case LIBUSB_ERROR_BUSY: return -EBUSY;
    case LIBUSB_ERROR_TIMEOUT: return -ETIMEDOUT;
    case LIBUSB_ERROR_NO_MEM: return -ENOMEM;
    case LIBUSB_ERROR_NOT_SUPPORTED: return -EOPNOTSUPP;
    default: return -EIO;
  }
}

void setError(std::string* error, std::string text) {
  if (error) *error = std::move(text);
}

}  // namespace

Result<UsbAddress, std::string> usbAddressForVideoNode(const std::string& video_node,
                                                       const std::string& sysfs_root) {
  using R = Result<UsbAddress, std::string>;
  const std::string name = fs::path(video_node).filename().string();
  if (name.rfind("video", 0) != 0) {
    return R::failure("'" + video_node + "' is not a video node (expected /dev/videoN)");
  }
  const fs::path link = fs::path(sysfs_root) / "class" / "video4linux" / name / "device";
  std::error_code ec;
  const fs::path interface = fs::canonical(link, ec);
  if (ec) return R::failure(link.string() + ": " + ec.message() + " (no sysfs entry for " + video_node + ")");

  // A UVC node's "device" is the USB interface (1-1:1.0); busnum and devnum live one level up,
  // on the USB device (1-1). Looking no higher keeps a non-USB camera from matching a hub.
  fs::path dir = interface;
  for (int level = 0; level < 2; ++level, dir = dir.parent_path()) {
    if (!fs::exists(dir / "busnum", ec) || !fs::exists(dir / "devnum", ec)) continue;
    const auto bus = readNumber(dir / "busnum");
    const auto dev = readNumber(dir / "devnum");
    if (!bus || !dev) {
      return R::failure(dir.string() + ": busnum/devnum unreadable or not a positive number");
    }
    return UsbAddress{*bus, *dev, dir.string()};
  }
  return R::failure(video_node + " is not a USB device (" + interface.string() +
                    " has no busnum/devnum)");
}

int resetUsbDevice(const UsbAddress& addr, std::string* error) {
  const std::string where =
      "USB bus " + std::to_string(addr.bus) + " device " + std::to_string(addr.device);
  libusb_context* raw_ctx = nullptr;
  if (int rc = libusb_init(&raw_ctx); rc != LIBUSB_SUCCESS) {
    setError(error, "libusb_init: " + std::string(libusb_error_name(rc)));
    return -EIO;
  }
  std::unique_ptr<libusb_context, decltype(&libusb_exit)> ctx(raw_ctx, &libusb_exit);

  libusb_device** list = nullptr;
  const ssize_t n = libusb_get_device_list(ctx.get(), &list);
  if (n < 0) {
    setError(error, "libusb_get_device_list: " + std::string(libusb_error_name(static_cast<int>(n))));
    return fromLibusb(static_cast<int>(n));
  }
  std::unique_ptr<libusb_device*, void (*)(libusb_device**)> guard(
      list, [](libusb_device** l) { libusb_free_device_list(l, 1); });

  libusb_device* found = nullptr;
  for (ssize_t i = 0; i < n; ++i) {
    if (libusb_get_bus_number(list[i]) == addr.bus && libusb_get_device_address(list[i]) == addr.device) {
      found = list[i];
      break;
    }
  }
  if (!found) {
    setError(error, where + ": no such device (unplugged?)");
    return -ENODEV;
  }
  libusb_device_handle* handle = nullptr;
  if (int rc = libusb_open(found, &handle); rc != LIBUSB_SUCCESS) {
    setError(error, where + ": libusb_open: " + libusb_error_name(rc) +
                        (rc == LIBUSB_ERROR_ACCESS ? " (needs rw on /dev/bus/usb)" : ""));
    return fromLibusb(rc);
  }
  const int rc = libusb_reset_device(handle);
  libusb_close(handle);
  // NOT_FOUND after a reset: the device came back with other descriptors, so libusb re-enumerated
  // it under a new address. For the camera that is a successful reset.
  if (rc == LIBUSB_SUCCESS || rc == LIBUSB_ERROR_NOT_FOUND) return 0;
  setError(error, where + ": libusb_reset_device: " + libusb_error_name(rc));
  return fromLibusb(rc);
}

int LibusbResetter::locate(const std::string& video_node) {
  auto addr = usbAddressForVideoNode(video_node, sysfs_root_);
  if (!addr) {
    last_error_ = addr.error();
    return -ENOENT;
  }
  address_ = std::move(addr.value());
  return 0;
}

int LibusbResetter::reset() {
  if (!address_) {
    last_error_ = "no USB device located for this camera";
    return -ENOENT;
  }
  return resetUsbDevice(*address_, &last_error_);
}

}  // namespace saccade::usb
