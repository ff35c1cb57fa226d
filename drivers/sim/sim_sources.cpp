// The simulated world behind the device interfaces (sim_sources.h).
#include "sim/sim_sources.h"

#include <algorithm>
#include <atomic>
#include <thread>

#include <nlohmann/json.hpp>

#include "sim/world.h"

namespace saccade::sim {

using nlohmann::json;
using SteadyClk = std::chrono::steady_clock;
using hal::steadyNowNs;

namespace {

// Renders the stereo pair on demand at the base's heading; every pair is a new exposure.
class SimWide final : public hal::WideSource {
 public:
  explicit SimWide(const World& world) : world_(world) {}
  std::string open() override { return ""; }
  cv::Size size() const override { return {world_.stereoRig().intrinsics.width, world_.stereoRig().intrinsics.height}; }
  bool continuous() const override { return false; }
  camera::GrabResult grab(cv::Mat& left, cv::Mat& right, std::int64_t& stamp_ns, double heading_deg, hal::Ms) override {
    world_.renderStereo(heading_deg, ++frame_, left, right);
    stamp_ns = steadyNowNs();
    ++frames_;
    return camera::GrabResult::Ok;
  }
  void requestStop() override {}
  std::string lastError() const override { return ""; }
  json counters() const override { return {{"frames", frames_.load()}}; }

 private:
  const World& world_;
  std::uint64_t frame_ = 0;
  std::atomic<std::uint64_t> frames_{0};
};

// Renders the telephoto view at the PTU's pose (PoseSlot), paced like a 30 fps camera in world
// time.
class SimTele final : public hal::TeleSource {
 public:
  SimTele(const World& world, const hal::PoseSlot& pose, const hal::WorldClock& clock)
      : world_(world), pose_(pose), period_(clock.real(1.0 / 30)) {}
  std::string open() override { return ""; }
  bool continuous() const override { return false; }
  camera::GrabResult grab(cv::Mat& out, std::int64_t& stamp_ns, hal::Ms) override {
    const auto now = SteadyClk::now();
    if (now < next_) std::this_thread::sleep_until(next_);
    next_ = std::max(now, next_) + period_;
    PtuSample s;
    double heading = 0;
    {
      MutexLock lock(pose_.mutex);
      s = pose_.sample;
      heading = pose_.heading_deg;
    }
    world_.renderTelephoto(s, heading, ++frame_, out);
    stamp_ns = steadyNowNs();
    ++frames_;
    return camera::GrabResult::Ok;
  }
  void requestStop() override {}
  std::string lastError() const override { return ""; }
  json counters() const override { return {{"frames", frames_.load()}}; }

 private:
  const World& world_;
  const hal::PoseSlot& pose_;
  SteadyClk::duration period_;
  SteadyClk::time_point next_ = SteadyClk::now();
  std::uint64_t frame_ = 0;
  std::atomic<std::uint64_t> frames_{0};
};

}  // namespace

std::unique_ptr<hal::WideSource> makeSimWide(const World& world) { return std::make_unique<SimWide>(world); }

std::unique_ptr<hal::TeleSource> makeSimTele(const World& world, const hal::PoseSlot& pose,
                                             const hal::WorldClock& clock) {
  return std::make_unique<SimTele>(world, pose, clock);
}

pantilt::PtuLimits fromModelLimits(const PtuLimits& m) {
  pantilt::PtuLimits l;
  l.pan = {m.pan_min_deg, m.pan_max_deg, m.max_velocity_dps, m.max_accel_dps2};
  l.tilt = {m.tilt_min_deg, m.tilt_max_deg, m.max_velocity_dps, m.max_accel_dps2};
  return l;
}

hal::HeadGeometry sceneGeometry(const World& world) {
  return {[&world](cv::Size) { return world.stereoRig(); }, [&world](cv::Size) { return world.ptuKinematics(); }};
}

hal::SceneTask sceneTask(const World& world) {
  const Scene& scene = world.scene();
  hal::SceneTask t;
  t.sample = scene.sample_path;
  t.sample_grey = scene.sample_grey;
  t.targets = static_cast<int>(scene.targets.size());
  t.views = scene.views;
  t.simulated = true;
  return t;
}

}  // namespace saccade::sim
