// The V4L2 cameras behind the device interfaces (hal/wide_source.h, hal/tele_source.h): the wide
// pair (V4L2Camera x 2 or one side-by-side device, StereoGrabber) and the telephoto (V4L2Camera),
// over a kernel (the real one: linuxSyscalls(); a simulated one: FakeKernel). usb_reset: a frozen
// camera may be reset through libusb.
#pragma once

#include <memory>

#include "camera/camera_config.h"
#include "camera/camera_yaml.h"
#include "camera/syscalls.h"
#include "hal/tele_source.h"
#include "hal/wide_source.h"

namespace saccade::camera {

std::unique_ptr<hal::WideSource> makeV4L2Wide(const CameraRigConfig& rig, Syscalls& sys, bool usb_reset);
std::unique_ptr<hal::TeleSource> makeV4L2Tele(const CameraConfig& camera, Syscalls& sys, bool usb_reset);

}  // namespace saccade::camera
