// libFuzzer target: saccaded's configuration file (daemon/config/config.h parseConfig) and the sections
// the drivers read from the same file (camera: parseCameraRig, ptu: parsePtuConfig, base:
// parseBaseConfig). A bad file must end in the loader's own error type, never another exception,
// a crash or a hang.
#include <cstddef>
#include <cstdint>
#include <string>

#include <yaml-cpp/yaml.h>

#include "camera/camera_yaml.h"
#include "config/config.h"
#include "pantilt/ptu_config.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto cfg = saccade::daemon::parseConfig(text, "fuzz.yaml", "/nonexistent-fuzz-dir");
    (void)saccade::daemon::unsafeReloadDifferences(cfg, cfg);
  } catch (const saccade::daemon::ConfigError&) {
  }
  // The driver sections: yaml-cpp's own syntax errors are the daemon loader's business (above).
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception&) {
    return 0;
  }
  if (!root.IsMap()) return 0;
  try {
    if (root["camera"]) (void)saccade::camera::parseCameraRig(root["camera"], "fuzz.yaml");
  } catch (const saccade::camera::CameraConfigError&) {
  }
  for (const char* driver : {"canopen", "modbus", "sim"}) {
    try {
      if (root["ptu"]) (void)saccade::pantilt::parsePtuConfig(root["ptu"], driver, "fuzz.yaml");
    } catch (const saccade::pantilt::PtuConfigError&) {
    }
  }
  for (const char* driver : {"sim", "external", "none"}) {
    try {
      if (root["base"]) (void)saccade::pantilt::parseBaseConfig(root["base"], driver, "fuzz.yaml");
    } catch (const saccade::pantilt::PtuConfigError&) {
    }
  }
  return 0;
}
