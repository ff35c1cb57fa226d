#include "camera/camera_yaml.h"

#include <yaml-cpp/yaml.h>

#include <set>

namespace saccade::camera {
namespace {

[[noreturn]] void fail(const std::string& where, const YAML::Node& at, const std::string& key, const std::string& why) {
  const auto m = at.Mark();
  std::string msg = where;
  if (m.line >= 0) msg.append(":").append(std::to_string(m.line + 1)).append(":").append(std::to_string(m.column + 1));
  msg.append(": ").append(key).append(": ").append(why);
  throw CameraConfigError(msg);
}

template <typename T>
T scalar(const std::string& where, const YAML::Node& n, const std::string& key) {
  if (!n.IsScalar()) fail(where, n, key, "expected a scalar");
  try {
    return n.as<T>();
  } catch (const YAML::Exception&) {
    fail(where, n, key, "'" + n.Scalar() + "' is not a valid value");
  }
}

CameraConfig parseOne(const YAML::Node& node, const std::string& name, const std::string& where) {
  const std::string prefix = "camera." + name;
  if (!node.IsMap()) fail(where, node, prefix, "expected a mapping");
  CameraConfig c;
  c.name = name;
  for (const auto& kv : node) {
    const std::string key = kv.first.as<std::string>();
    const YAML::Node& v = kv.second;
    const std::string k = prefix + "." + key;
    auto u32 = [&] {
      const long long x = scalar<long long>(where, v, k);
      if (x < 0 || x > 0xffffffffLL) fail(where, v, k, std::to_string(x) + " is not a non-negative 32-bit number");
      return static_cast<std::uint32_t>(x);
    };
    auto i32 = [&] { return scalar<std::int32_t>(where, v, k); };
    if (key == "device") c.device = scalar<std::string>(where, v, k);
    else if (key == "width") c.width = u32();
    else if (key == "height") c.height = u32();
    else if (key == "fps") c.fps = scalar<double>(where, v, k);
    else if (key == "format") {
      const auto f = scalar<std::string>(where, v, k);
      if (f == "mjpeg") c.format = PixelFormat::Mjpeg;
      else if (f == "yuyv") c.format = PixelFormat::Yuyv;
      else fail(where, v, k, "'" + f + "' is not one of mjpeg, yuyv");
    } else if (key == "buffers") c.buffers = u32();
    else if (key == "accept_other_size") c.accept_other_size = scalar<bool>(where, v, k);
    else if (key == "exposure") c.exposure = i32();
    else if (key == "gain") c.gain = i32();
    else if (key == "white_balance") c.white_balance = i32();
    else if (key == "watchdog_ms") c.watchdog_ms = u32();
    else if (key == "reopen_backoff_ms") c.reopen_backoff_ms = u32();
    else if (key == "reopen_backoff_max_ms") c.reopen_backoff_max_ms = u32();
    else if (key == "usb_reset_after") c.usb_reset_after = u32();
    else if (key == "max_recovery_attempts") c.max_recovery_attempts = u32();
    else if (key == "max_timestamp_age_ms") c.max_timestamp_age_ms = u32();
    else if (key == "mjpeg_strict") c.mjpeg_strict = scalar<bool>(where, v, k);
    else fail(where, kv.first, k, "unknown key");
  }
  if (const auto problems = c.validate(); !problems.empty()) fail(where, node, prefix, problems.front());
  return c;
}

}  // namespace

CameraRigConfig parseCameraRig(const YAML::Node& camera, const std::string& where) {
  if (!camera || !camera.IsMap()) fail(where, camera, "camera", "expected a mapping with left, right, tele");
  CameraRigConfig rig;
  if (camera["side_by_side"]) rig.side_by_side = scalar<bool>(where, camera["side_by_side"], "camera.side_by_side");
  if (!camera["left"]) fail(where, camera, "camera.left", "missing (the wide-angle left camera, or the side-by-side device)");
  rig.left = parseOne(camera["left"], "left", where);
  if (camera["right"]) {
    if (rig.side_by_side) fail(where, camera["right"], "camera.right", "not used with side_by_side: true");
    rig.right = parseOne(camera["right"], "right", where);
  } else if (!rig.side_by_side) {
    fail(where, camera, "camera.right", "missing (or set side_by_side: true for one stereo device)");
  }
  if (camera["tele"]) rig.tele = parseOne(camera["tele"], "tele", where);
  if (rig.side_by_side && rig.left.width % 2 != 0) {
    fail(where, camera["left"], "camera.left.width", "a side-by-side frame needs an even width");
  }
  return rig;
}

}  // namespace saccade::camera
