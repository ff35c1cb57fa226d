// saccade-bench perf camera [--json] [--frames N]: milliseconds per grab() of V4L2Camera over the
// fake V4L2 kernel (virtual time, so only CPU work counts: dequeue, MJPEG or YUYV decode into a
// pooled BGR frame, re-queue), and per StereoGrabber pair.
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "bench_paths.h"
#include "camera/fake_kernel.h"
#include "camera/stereo_grabber.h"
#include "camera/v4l2_camera.h"
#include "registry.h"
#include "timing.h"

namespace saccade::bench {
namespace {

using namespace std::chrono_literals;

struct Case {
  std::string name;
  camera::PixelFormat format;
  std::uint32_t width, height;
  bool stereo;
};

// One case: nullopt-like negative result when the camera would not start (reported).
std::vector<double> runCase(const Case& c, const cv::Mat& scene, int frames, std::string& error) {
  camera::fake::FakeKernel kernel;
  for (const char* node : {"/dev/video0", "/dev/video2"}) {
    camera::fake::FakeDeviceSpec s;
    s.node = node;
    s.scene = scene;
    s.sizes = {{c.width, c.height}};
    s.phase_ns = std::string(node) == "/dev/video2" ? 3'000'000 : 0;
    kernel.addDevice(s);
  }
  auto config = [&](const char* dev) {
    camera::CameraConfig cc;
    cc.name = dev;
    cc.device = dev;
    cc.width = c.width;
    cc.height = c.height;
    cc.format = c.format;
    return cc;
  };
  camera::V4L2Camera left(config("/dev/video0"), kernel), right(config("/dev/video2"), kernel);
  for (camera::V4L2Camera* cam : {&left, &right}) {
    if (cam->open() < 0 || cam->start() < 0) {
      error = cam->lastError();
      return {};
    }
  }
  camera::StereoGrabber stereo(left, right, [&] { return kernel.monotonicNs(); });
  camera::Frame f;
  f.image.create(static_cast<int>(c.height), static_cast<int>(c.width), CV_8UC3);  // pooled
  camera::StereoFrame sf;
  bool ok = true;
  auto ms = timeRuns(5, frames,
                     [&] { ok = ok && (c.stereo ? stereo.grab(sf, 1s) : left.grab(f, 1s)) == camera::GrabResult::Ok; });
  if (!ok) error = c.stereo ? stereo.lastError() : left.lastError();
  return ok ? ms : std::vector<double>{};
}

const Registrar perf_camera{
    {"perf", "camera", "ms per V4L2Camera grab (fake kernel): MJPEG/YUYV decode, stereo pair", [](CLI::App& sub) {
       auto json = std::make_shared<bool>(false);
       auto frames = std::make_shared<int>(100);
       sub.add_flag("--json", *json, "print one JSON object");
       sub.add_option("--frames", *frames, "timed grabs per case")->check(CLI::Range(1, 100000));
       sub.callback([json, frames] {
         const std::string image = bench::benchImage();
         const cv::Mat scene = cv::imread(image, cv::IMREAD_COLOR);
         if (scene.empty()) {
           std::cerr << "perf camera: cannot read " << image << "\n";
           setExitCode(66);
           return;
         }
         const std::vector<Case> cases{
             {"mjpeg_640x480", camera::PixelFormat::Mjpeg, 640, 480, false},
             {"yuyv_640x480", camera::PixelFormat::Yuyv, 640, 480, false},
             {"mjpeg_1920x1080", camera::PixelFormat::Mjpeg, 1920, 1080, false},
             {"stereo_mjpeg_640x480", camera::PixelFormat::Mjpeg, 640, 480, true},
         };
         nlohmann::json out = {{"frames", *frames}, {"cases", nlohmann::json::object()}};
         for (const auto& c : cases) {
           std::string error;
           const auto ms = runCase(c, scene, *frames, error);
           if (ms.empty()) {
             std::cerr << "perf camera: " << c.name << ": " << error << "\n";
             setExitCode(1);
             return;
           }
           out["cases"][c.name] = {{"median_ms", median(ms)}, {"p95_ms", percentile(ms, 0.95)}};
           if (!*json) {
             std::cout << c.name << ": median " << median(ms) << " ms, p95 " << percentile(ms, 0.95) << " ms\n";
           }
         }
         if (*json) std::cout << out.dump() << "\n";
         setExitCode(0);
       });
     }}};

}  // namespace
}  // namespace saccade::bench
