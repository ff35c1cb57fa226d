// libFuzzer target: a simulated-world scene file (drivers/sim/scene.h parseScene). Relative image
// paths resolve against tests/fuzz/data/, which holds small images, so that a well-formed scene
// loads fully. A bad scene must end in SceneError, never another exception, a crash or a hang.
#include <cstddef>
#include <cstdint>
#include <string>

#include "sim/scene.h"

#ifndef SACCADE_FUZZ_DATA_DIR
#error "SACCADE_FUZZ_DATA_DIR must name tests/fuzz/data"
#endif

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto scene = saccade::sim::parseScene(text, SACCADE_FUZZ_DATA_DIR "/fuzz_scene.yaml");
    // A scene that loaded is usable: its plates have finite geometry.
    for (const auto& p : scene.targets) (void)p.cornersWorld();
    for (const auto& p : scene.distractors) (void)p.cornersWorld();
  } catch (const saccade::sim::SceneError&) {
  }
  return 0;
}
