// YAML -> Config with validation. Exceptions are used here only (ConfigError).
#include "config/config.h"

#include <cerrno>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <grp.h>

#include <yaml-cpp/yaml.h>

#include "common/printable.h"
#include "config/config_json.h"
#include "config/map_reader.h"
#include "config/schema.h"
#include "sim/bounded_file.h"

namespace saccade::daemon {
namespace {

// Runs a driver's section parser and turns its exception into a ConfigError (the message already
// names file:line:column and the key).
template <typename Fn>
void driverSection(const Ctx& ctx, Fn&& fn) {
  try {
    fn();
  } catch (const camera::CameraConfigError& e) {
    throw ConfigError(e.what());
  } catch (const pantilt::PtuConfigError& e) {
    throw ConfigError(e.what());
  } catch (const YAML::Exception& e) {
    fail(ctx, e.mark, "", e.msg);
  }
}

// Keys the daemon used to read, and what replaced them (a clearer message than "unknown key").
const std::pair<const char*, const char*> kMovedCameraKeys[] = {
    {"wide_width", "camera.left.width (and camera.right.width)"},
    {"wide_height", "camera.left.height (and camera.right.height)"},
    {"wide_fps", "camera.left.fps (and camera.right.fps)"},
    {"tele_width", "camera.tele.width"},
    {"tele_height", "camera.tele.height"},
    {"left_device", "camera.left.device"},
    {"right_device", "camera.right.device"},
    {"tele_device", "camera.tele.device"},
};
const std::pair<const char*, const char*> kMovedPtuKeys[] = {
    {"device", "ptu.canopen.interface or ptu.modbus.device"},
    {"node_id", "ptu.canopen.pan.node_id and ptu.canopen.tilt.node_id"},
};

void readCamera(const Ctx& ctx, const YAML::Node& n, const std::string& f, Config& c) {
  MapReader r(ctx, n, f);
  for (const auto& moved : kMovedCameraKeys) {
    const char* old_key = moved.first;  // not a structured binding: clang 14 cannot capture one
    const char* now = moved.second;
    r.with(old_key, [&](const YAML::Node& v, const std::string& fld) {
      fail(ctx, v.Mark(), fld, std::string("replaced by ") + now + " (docs/config.md, \"Cameras\")");
    });
  }
  readKey(r, *findKey("camera.frame_pool"), c);
  bool rig = false;
  for (const char* key : {"left", "right", "tele", "side_by_side", "rectification"})
    r.with(key, [&](const YAML::Node&, const std::string&) { rig = true; });
  r.finish();
  const bool webcam = c.drivers.camera == "webcam";
  if (!rig && c.drivers.camera != "v4l2" && !webcam) return;  // the simulated cameras come from the scene
  driverSection(ctx, [&] { c.camera.rig = camera::parseCameraRig(n, ctx.name, webcam); });
  c.camera.has_rig = true;
  if (c.drivers.camera == "v4l2" && !c.camera.rig.tele)
    fail(ctx, n.Mark(), "camera.tele", "missing: drivers.camera: v4l2 verifies on the telephoto camera");
}

void readPtu(const Ctx& ctx, const YAML::Node& n, Config& c) {
  if (n && n.IsMap()) {
    for (const auto& [old_key, now] : kMovedPtuKeys) {
      if (const YAML::Node v = n[old_key])
        fail(ctx, v.Mark(), std::string("ptu.") + old_key, std::string("replaced by ") + now);
    }
  }
  driverSection(ctx, [&] { c.ptu.driver = pantilt::parsePtuConfig(n, c.drivers.ptu, ctx.name); });
  c.ptu.stabilisation_s = c.ptu.driver.stabilisation.max_wait_s;
}

// With camera.rectification the rectified pair defines the wide cameras: head.wide.baseline_m
// is |T| and head.wide.hfov_deg the rectified field of view. Given as well, they must agree.
void wideFromRectification(const Ctx& ctx, const YAML::Node& root, Config& c) {
  const calib::StereoCalibration& r = *c.camera.rig.rectification;
  const double baseline = r.baseline();
  const double hfov = 2.0 * std::atan(0.5 * r.image_size.width / r.rectifiedFocal()) * 180.0 / M_PI;
  const YAML::Node head = root["head"];
  const YAML::Node wide = head && head.IsMap() ? head["wide"] : YAML::Node();
  auto check = [&](const char* key, double derived, double& value, double tolerance, double lo, double hi,
                   const char* what) {
    const std::string field = std::string("head.wide.") + key;
    if (wide && wide.IsMap() && wide[key]) {
      if (std::abs(value - derived) > tolerance)
        fail(ctx, wide[key].Mark(), field,
             std::to_string(value) + " disagrees with camera.rectification's " + what + " " + std::to_string(derived) +
                 " (leave it out: it follows the calibration)");
      return;
    }
    if (derived < lo || derived > hi)
      fail(ctx, root["camera"]["rectification"].Mark(), "camera.rectification",
           std::string("its ") + what + " " + std::to_string(derived) + " lies outside " + field + "'s range " +
               std::to_string(lo) + ".." + std::to_string(hi));
    value = derived;
  };
  check("baseline_m", baseline, c.head.baseline_m, 0.01 * baseline, 0.01, 1, "baseline |T| (m)");
  check("hfov_deg", hfov, c.head.wide_hfov_deg, 0.5, 10, 150, "rectified horizontal field of view (deg)");
}

// What drivers.camera needs of the camera: section.
void checkCameraDrivers(const Ctx& ctx, const YAML::Node& root, const Config& c) {
  if (c.drivers.camera == "webcam") {
    const auto mark = root["drivers"] ? root["drivers"].Mark() : root.Mark();
    if (!c.camera.has_rig)
      fail(ctx, root.Mark(), "camera.left", "drivers.camera: webcam needs camera.left (the webcam)");
    if (c.drivers.ptu != "sim")
      fail(ctx, mark, "drivers.ptu", "drivers.camera: webcam turns a virtual telephoto: set drivers.ptu: sim");
    if (c.drivers.base != "none")
      fail(ctx, mark, "drivers.base", "drivers.camera: webcam sees one view: set drivers.base: none");
  }
  if (c.drivers.camera == "v4l2" && !c.camera.has_rig)
    fail(ctx, root.Mark(), "camera",
         "drivers.camera: v4l2 needs camera.left, camera.right (or side_by_side: true) and camera.tele");
}

// Cross-field checks, reported at the section they concern.
void checkAcrossSections(const Ctx& ctx, const YAML::Node& root, const Config& c) {
  if (c.drivers.camera == "sim" && c.sim.scene.empty())
    fail(ctx, root["sim"] ? root["sim"].Mark() : root.Mark(), "sim.scene",
         "the simulated cameras (drivers.camera: sim) need a scene file");
  if (c.drivers.camera == "replay" && c.replay.file.empty())
    fail(ctx, root["replay"] ? root["replay"].Mark() : root.Mark(), "replay.file",
         "drivers.camera: replay needs the recording to replay (replay.file)");
  if (c.sim.mock_hardware) {
    const auto mark = root["sim"] ? root["sim"].Mark() : root.Mark();
    if (c.sim.scene.empty()) fail(ctx, mark, "sim.mock_hardware", "needs sim.scene (the world the mock hardware sees)");
    if (c.drivers.camera != "v4l2" && c.drivers.camera != "webcam" && c.drivers.ptu != "canopen")
      fail(ctx, mark, "sim.mock_hardware",
           "mocks the V4L2 cameras and the CANopen PTU: set drivers.camera: v4l2 or webcam, or drivers.ptu: canopen");
  }
}

}  // namespace

Config parseConfig(const std::string& text, const std::string& name, const std::string& base_dir) {
  Ctx ctx{name, base_dir};
  YAML::Node root;
  try {
    std::vector<YAML::Node> docs = YAML::LoadAll(text);
    // A second document was silently ignored (issue 27).
    for (std::size_t i = 1; i < docs.size(); ++i)
      if (!docs[i].IsNull())
        fail(ctx, docs[i].Mark(), "",
             "a second YAML document (after ---) would be ignored; keep the configuration in one document");
    if (!docs.empty()) root = docs.front();
  } catch (const YAML::ParserException& e) {
    fail(ctx, e.mark, "", "YAML syntax: " + e.msg);
  }
  Config c;
  c.path = name;
  // An empty file is more often a truncated or unwritten one than a wish for every default, and
  // start-up refuses it; `{}` asks for the defaults.
  if (root.IsNull())
    fail(ctx, root.Mark(), "", "the file is empty: nothing is configured (a truncated or unwritten file?)");

  // Every key is the schema's (config/schema.h), read by readKeys() in its order; the drivers'
  // sections camera:, ptu: and base: are read by their own parsers, which check every key and
  // report file:line:column (their exceptions become ConfigError here).
  MapReader top(ctx, root, "");
  const auto section = [&](const char* key) { top.section(key, [&](MapReader& r) { readKeys(r, key, c); }); };
  for (const char* key : {"control", "threads", "drivers", "sim"}) section(key);
  // Where the file names control.group, for controlGroupError()'s FILE:LINE:COLUMN.
  if (root.IsMap() && root["control"].IsMap() && root["control"]["group"]) {
    const YAML::Mark m = root["control"]["group"].Mark();
    c.control.group_at = ctx.name + ":" + std::to_string(m.line + 1) + ":" + std::to_string(m.column + 1);
  }
  top.with("camera", [&](const YAML::Node& n, const std::string& f) { readCamera(ctx, n, f, c); });
  checkCameraDrivers(ctx, root, c);
  {
    YAML::Node ptu;
    top.with("ptu", [&](const YAML::Node& n, const std::string&) { ptu = n; });
    readPtu(ctx, ptu, c);
    YAML::Node base;
    top.with("base", [&](const YAML::Node& n, const std::string&) { base = n; });
    driverSection(ctx, [&] { c.base = pantilt::parseBaseConfig(base, c.drivers.base, ctx.name); });
  }
  section("head");
  if (c.camera.rig.rectification) wideFromRectification(ctx, root, c);
  for (const char* key : {"saliency", "attention", "kalman", "verify", "search", "logging", "metrics", "debug",
                          "faults", "record", "replay"})
    section(key);
  top.finish();

  // The core's own checks (they name the field; the readers above range-check every key, so
  // these fire only on what spans keys).
  if (const Status v = c.verify.params.validate(); !v) throw ConfigError(ctx.name + ": " + v.error().message);
  if (const Status v = machineParams(c).validate(); !v) throw ConfigError(ctx.name + ": " + v.error().message);

  checkAcrossSections(ctx, root, c);
  return c;
}

search::SearchParams machineParams(const Config& c) {
  search::SearchParams p = c.search.params;
  p.stabilisation_s = c.ptu.stabilisation_s;
  p.verify_attempts = c.verify.params.max_attempts;
  return p;
}

// The most a configuration file may hold (docs/config.md).
constexpr std::size_t kMaxConfigBytes = std::size_t{4} << 20;

Config loadConfig(const std::string& path) {
  // A regular file of bounded size, or --check-config read /dev/zero until 8.4 GB (issue 27).
  std::string text;
  if (const std::string err = sim::readBoundedFile(path, kMaxConfigBytes, text); !err.empty())
    throw ConfigError(path + ": cannot read: " + err);
  const std::string base = std::filesystem::absolute(path).parent_path().string();
  Config c = parseConfig(text, path, base);
  if (!c.sim.scene.empty() && (c.drivers.camera == "sim" || c.sim.mock_hardware)) {
    if (const std::string err = sim::checkRegularFile(c.sim.scene, sim::kMaxSceneBytes); !err.empty())
      throw ConfigError(path + ": sim.scene: " + err + ": " + c.sim.scene);
  }
  return c;
}

namespace {

// A restart-only key's value with the live keys inside it (a driver's section) left out.
nlohmann::json restartPart(const Key& k, const Config& c) {
  nlohmann::json v = k.get(c);
  if (k.type != Type::Section) return v;
  for (const Key& inner : configSchema()) {
    if (inner.name.rfind(k.name + ".", 0) == 0) v.erase(inner.name.substr(k.name.size() + 1));
  }
  return v;
}

}  // namespace

namespace {

bool groupExists(const std::string& name) {
  std::vector<char> buf(16384);
  group gr{};
  group* found = nullptr;
  int rc = 0;
  while ((rc = getgrnam_r(name.c_str(), &gr, buf.data(), buf.size(), &found)) == ERANGE && buf.size() < (1u << 24))
    buf.resize(buf.size() * 2);
  return rc == 0 && found != nullptr;
}

}  // namespace

std::string controlGroupError(const ControlConfig& c) {
  // Start-up ran without a group that does not exist, where the operator meant to give its
  // members control (issue 27); "" is the way to say no group.
  if (c.group.empty() || groupExists(c.group)) return "";
  return (c.group_at.empty() ? std::string() : c.group_at + ": ") + "control.group: no group '" + printable(c.group) +
         "' on this system (getent group); create it, or set control.group: \"\" (only root and the daemon's "
         "own user may then change anything)";
}

std::string unsafeReloadDifferences(const Config& a, const Config& b) {
  // Threads, devices and the socket are set up once: the schema's restart keys. Everything the
  // controller reads per search (attention, kalman, verify, search, logging level, timeouts) is live.
  std::string diff;
  for (const Key& k : configSchema()) {
    if (k.reload != Reload::Restart || !k.alias_of.empty()) continue;
    if (restartPart(k, a) != restartPart(k, b)) diff += (diff.empty() ? "" : ", ") + k.name;
  }
  return diff;
}

Config reloadedConfig(const Config& running, const Config& loaded) {
  Config applied = loaded;
  for (const Key& k : configSchema()) {
    if (k.reload != Reload::Restart || !k.alias_of.empty()) continue;
    if (k.keep) {
      k.keep(applied, running);
    } else {
      k.set(applied, k.get(running));
    }
  }
  // The live keys inside a kept section (ptu.stabilisation_*) take the file's value.
  for (const Key& k : configSchema()) {
    if (k.reload == Reload::Live && k.type == Type::Driver) k.set(applied, k.get(loaded));
  }
  return applied;
}

}  // namespace saccade::daemon
