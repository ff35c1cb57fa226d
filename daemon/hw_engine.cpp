// HwEngine: core/search driven by threads and queues over the hardware drivers. The controller
// side (events in, actions out, notices to watchers) follows SimEngine; the pipeline threads talk
// to devices that run in real time and may fail, so every wait is bounded and every failure
// becomes a search::Fault naming the device.
#include "hw_engine.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include "camera/stereo_grabber.h"
#include "camera/v4l2_camera.h"
#include "engine_params.h"
#include "faults.h"
#include "frame_pool.h"
#include "pantilt/robot_base.h"
#include "pantilt/stabiliser.h"
#include "queues.h"
#include "saliency/saliency.h"
#include "search/search.h"
#include "sim/world.h"
#include "threads.h"
#include "usb/usb_reset.h"
#include "verify/locator.h"
#include "verify/verifier.h"
#include "workers.h"

namespace saccade::daemon {
namespace {

using nlohmann::json;
using SteadyClk = std::chrono::steady_clock;
using Ms = std::chrono::milliseconds;

template <class... Ts>
struct Overloaded : Ts... {
  using Ts::operator()...;
};
template <class... Ts>
Overloaded(Ts...) -> Overloaded<Ts...>;

// CLOCK_MONOTONIC in ns: V4L2 buffer timestamps, pantilt::SteadyClock and steady_clock agree.
std::int64_t nowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(SteadyClk::now().time_since_epoch()).count();
}

double wrap360(double d) {
  d = std::fmod(d, 360.0);
  return d < 0 ? d + 360.0 : d;
}
double wrap180(double d) {
  d = wrap360(d);
  return d > 180.0 ? d - 360.0 : d;
}

std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

json cameraCounters(const camera::CameraCounters& c) {
  return {{"frames", c.frames},
          {"dropped", c.dropped},
          {"error_buffers", c.error_buffers},
          {"decode_errors", c.decode_errors},
          {"timestamp_fallbacks", c.timestamp_fallbacks},
          {"disconnects", c.disconnects},
          {"frozen", c.frozen},
          {"reopens", c.reopens},
          {"failed_reopens", c.failed_reopens},
          {"usb_resets", c.usb_resets}};
}

// ---------------------------------------------------------------- image sources

// The wide stereo pair. open() runs before the threads start; grab() is bound to the grab thread;
// counters() and requestStop() are thread-safe.
class WideSource {
 public:
  virtual ~WideSource() = default;
  virtual std::string open() = 0;  // "" or what failed
  virtual cv::Size size() const = 0;
  // True for a real stream, which must be read all the time (the driver's queue stays fresh and
  // its watchdog fed); false: frames are made on demand.
  virtual bool continuous() const = 0;
  // A pair into left and right (pooled BGR frames of size()); heading_deg is where the base is.
  virtual camera::GrabResult grab(cv::Mat& left, cv::Mat& right, std::int64_t& stamp_ns, double heading_deg,
                                  Ms timeout) = 0;
  virtual void requestStop() = 0;
  virtual std::string lastError() const = 0;
  virtual json counters() const = 0;
};

class V4L2Wide final : public WideSource {
 public:
  explicit V4L2Wide(const camera::CameraRigConfig& rig) : rig_(rig) {}

  std::string open() override {
    left_ = std::make_unique<camera::V4L2Camera>(rig_.left, camera::linuxSyscalls(), &usb_left_);
    if (auto e = openOne(*left_); !e.empty()) return e;
    const auto& nl = left_->negotiated();
    if (rig_.side_by_side) {
      if (nl.width % 2) return "camera left: the side-by-side device gives an odd width " + std::to_string(nl.width);
      size_ = {static_cast<int>(nl.width / 2), static_cast<int>(nl.height)};
      grabber_ = std::make_unique<camera::StereoGrabber>(*left_);
      return "";
    }
    right_ = std::make_unique<camera::V4L2Camera>(*rig_.right, camera::linuxSyscalls(), &usb_right_);
    if (auto e = openOne(*right_); !e.empty()) return e;
    const auto& nr = right_->negotiated();
    if (nl.width != nr.width || nl.height != nr.height)
      return "cameras left and right deliver different sizes (" + std::to_string(nl.width) + "x" +
             std::to_string(nl.height) + " and " + std::to_string(nr.width) + "x" + std::to_string(nr.height) +
             "): the stereo pair must match";
    size_ = {static_cast<int>(nl.width), static_cast<int>(nl.height)};
    grabber_ = std::make_unique<camera::StereoGrabber>(*left_, *right_);
    return "";
  }
  cv::Size size() const override { return size_; }
  bool continuous() const override { return true; }
  camera::GrabResult grab(cv::Mat& left, cv::Mat& right, std::int64_t& stamp_ns, double, Ms timeout) override {
    frame_.left.image = left;  // the grabber copies into these buffers (same size: no allocation)
    frame_.right.image = right;
    const auto r = grabber_->grab(frame_, timeout);
    if (r == camera::GrabResult::Ok) {
      stamp_ns = frame_.left.timestamp_ns;
      if (frame_.left.image.data != left.data) frame_.left.image.copyTo(left);
      if (frame_.right.image.data != right.data) frame_.right.image.copyTo(right);
    }
    return r;
  }
  void requestStop() override {
    if (grabber_) grabber_->requestStop();
  }
  std::string lastError() const override { return grabber_ ? grabber_->lastError() : std::string(); }
  json counters() const override {
    json j = {{"left", cameraCounters(left_->counters())}, {"left_state", camera::toString(left_->state())}};
    if (right_) {
      j["right"] = cameraCounters(right_->counters());
      j["right_state"] = camera::toString(right_->state());
    }
    const auto s = grabber_->counters();
    j["pairs"] = s.pairs;
    j["unpaired_left"] = s.unpaired_left;
    j["unpaired_right"] = s.unpaired_right;
    j["max_skew_ms"] = static_cast<double>(s.max_skew_ns) / 1e6;
    return j;
  }

 private:
  static std::string openOne(camera::V4L2Camera& cam) {
    if (cam.open() < 0 || cam.start() < 0) return cam.lastError();  // it names the camera and the device
    return "";
  }
  camera::CameraRigConfig rig_;
  usb::LibusbResetter usb_left_, usb_right_;
  std::unique_ptr<camera::V4L2Camera> left_, right_;
  std::unique_ptr<camera::StereoGrabber> grabber_;
  camera::StereoFrame frame_;
  cv::Size size_;
};

class SimWide final : public WideSource {
 public:
  explicit SimWide(const sim::World& world) : world_(world) {}
  std::string open() override { return ""; }
  cv::Size size() const override { return {world_.stereoRig().intrinsics.width, world_.stereoRig().intrinsics.height}; }
  bool continuous() const override { return false; }
  camera::GrabResult grab(cv::Mat& left, cv::Mat& right, std::int64_t& stamp_ns, double heading_deg, Ms) override {
    world_.renderStereo(heading_deg, ++frame_, left, right);
    stamp_ns = nowNs();
    ++frames_;
    return camera::GrabResult::Ok;
  }
  void requestStop() override {}
  std::string lastError() const override { return ""; }
  json counters() const override { return {{"frames", frames_.load()}}; }

 private:
  const sim::World& world_;
  std::uint64_t frame_ = 0;
  std::atomic<std::uint64_t> frames_{0};
};

// The PTU's measured pose, published by the ptu thread for the simulated telephoto camera.
struct PoseSlot {
  mutable std::mutex mutex;
  sim::PtuSample sample{0, 0, 0, 0, false, false};
  double heading_deg = 0;
};

// The telephoto camera. Same threading as WideSource, on the tele-grab thread.
class TeleSource {
 public:
  virtual ~TeleSource() = default;
  virtual std::string open() = 0;
  virtual bool continuous() const = 0;
  virtual camera::GrabResult grab(cv::Mat& out, std::int64_t& stamp_ns, Ms timeout) = 0;
  virtual void requestStop() = 0;
  virtual std::string lastError() const = 0;
  virtual json counters() const = 0;
};

class V4L2Tele final : public TeleSource {
 public:
  explicit V4L2Tele(const camera::CameraConfig& c) : config_(c) {}
  std::string open() override {
    cam_ = std::make_unique<camera::V4L2Camera>(config_, camera::linuxSyscalls(), &usb_);
    if (cam_->open() < 0 || cam_->start() < 0) return cam_->lastError();
    return "";
  }
  bool continuous() const override { return true; }
  camera::GrabResult grab(cv::Mat& out, std::int64_t& stamp_ns, Ms timeout) override {
    frame_.image = out;
    const auto r = cam_->grab(frame_, timeout);
    if (r == camera::GrabResult::Ok) {
      out = frame_.image;
      stamp_ns = frame_.timestamp_ns;
    }
    return r;
  }
  void requestStop() override {
    if (cam_) cam_->requestStop();
  }
  std::string lastError() const override { return cam_ ? cam_->lastError() : std::string(); }
  json counters() const override {
    json j = cameraCounters(cam_->counters());
    j["state"] = camera::toString(cam_->state());
    return j;
  }

 private:
  camera::CameraConfig config_;
  usb::LibusbResetter usb_;
  std::unique_ptr<camera::V4L2Camera> cam_;
  camera::Frame frame_;
};

// Renders the telephoto view at the PTU's measured pose, paced like a 30 fps camera.
class SimTele final : public TeleSource {
 public:
  SimTele(const sim::World& world, const PoseSlot& pose) : world_(world), pose_(pose) {}
  std::string open() override { return ""; }
  bool continuous() const override { return false; }
  camera::GrabResult grab(cv::Mat& out, std::int64_t& stamp_ns, Ms) override {
    const auto now = SteadyClk::now();
    if (now < next_) std::this_thread::sleep_until(next_);
    next_ = std::max(now, next_) + std::chrono::microseconds(33333);
    sim::PtuSample s;
    double heading = 0;
    {
      std::lock_guard lock(pose_.mutex);
      s = pose_.sample;
      heading = pose_.heading_deg;
    }
    world_.renderTelephoto(s, heading, ++frame_, out);
    stamp_ns = nowNs();
    ++frames_;
    return camera::GrabResult::Ok;
  }
  void requestStop() override {}
  std::string lastError() const override { return ""; }
  json counters() const override { return {{"frames", frames_.load()}}; }

 private:
  const sim::World& world_;
  const PoseSlot& pose_;
  SteadyClk::time_point next_ = SteadyClk::now();
  std::uint64_t frame_ = 0;
  std::atomic<std::uint64_t> frames_{0};
};

// The latest telephoto frame (tele-grab thread -> ptu and verifier threads).
struct TeleSlot {
  std::mutex mutex;
  std::condition_variable changed;
  cv::Mat image;
  std::int64_t stamp_ns = 0;
  std::uint64_t seq = 0;
  std::string error;  // why the camera gives nothing, while it does not
};

// ---------------------------------------------------------------- jobs and events

struct GrabJob {
  std::uint64_t search = 0;
  double heading_deg = 0;
  saliency::Weights weights;
  std::int64_t not_before_ns = 0;                  // only a pair exposed after the request is fresh
  std::shared_ptr<const verify::Locator> locator;  // set: compute the sample evidence too
};
struct SaliencyJob {
  std::uint64_t search = 0;
  FrameHandle left, right;
  double heading_deg = 0;
  saliency::Weights weights;
  std::shared_ptr<const verify::Locator> locator;
};
struct MechJob {
  enum class Kind { Move, Stop, Rotate, Halt } kind = Kind::Stop;
  std::uint64_t search = 0;
  geometry::PanTilt target;
  double stabilisation_s = 0;
  double heading_deg = 0;
  // Move: ptu.stabilisation_* as configured when the move was sent (reloadable on SIGHUP, so the
  // ptu thread never reads the controller's Config).
  pantilt::StabilisationConfig stabilisation;
};
struct VerifyJob {
  std::uint64_t search = 0;
  std::shared_ptr<verify::Verifier> verifier;
  int attempts = 10;
  std::optional<cv::Rect> hint;
  std::int64_t not_before_ns = 0;  // frames after the PTU settled
};
struct EngineEvent {
  std::uint64_t search = 0;
  std::optional<search::Event> event;  // for the machine
  cv::Mat view;                        // MapsReady: the left wide image, for pictures
  std::string kind;                    // else a notice for watchers (rotate_request)
  json fields;
  std::string line;
  const char* fault_kind = nullptr;  // a Fault's kind for its report (default "device_fault")
};

// A job that arrived while the ptu thread waited on another (a new target replaces a move).
// Not std::optional: GCC 12 warns maybe-uninitialized through it.
struct Preempt {
  bool has = false;
  MechJob job;
};

// What `status` shows of the PTU; written by the ptu thread.
struct PtuSnapshot {
  std::string state = "unconfigured";
  pantilt::PtuCounters counters;
  std::optional<std::string> last_fault;
  pantilt::PtuPose pose;
  std::uint64_t recoveries_tried = 0;
};

// Counts a consumer of telephoto frames while it lives (sim cameras render only on demand).
class Demand {
 public:
  explicit Demand(std::atomic<int>& d) : d_(d) { d_.fetch_add(1); }
  ~Demand() { d_.fetch_sub(1); }
  Demand(const Demand&) = delete;
  Demand& operator=(const Demand&) = delete;

 private:
  std::atomic<int>& d_;
};

// ---------------------------------------------------------------- the engine

class HwEngine final : public SearchEngine {
 public:
  HwEngine(const Config& config, Counters& counters, std::unique_ptr<sim::World> world)
      : config_(config),
        counters_(counters),
        world_(std::move(world)),
        grab_q_(static_cast<std::size_t>(threadSpec("grab").queue_depth)),
        saliency_q_(static_cast<unsigned>(threadSpec("saliency").queue_depth)),
        mech_q_(static_cast<std::size_t>(threadSpec("ptu").queue_depth)),
        verify_q_(static_cast<std::size_t>(threadSpec("verifier").queue_depth)),
        events_(256) {
    saliency_params_.output_level = config.saliency.output_level;
    saliency_params_.gabor_wavelength = config.saliency.gabor_wavelength;
    saliency_params_.gabor_sigma = config.saliency.gabor_sigma;
    saliency_params_.gabor_size = config.saliency.gabor_size;
    saliency_params_.joint_orientation = config.saliency.orientation_cm == "joint";
    if (world_) {
      scene_sample_ = world_->scene().sample_path;
      scene_targets_ = static_cast<int>(world_->scene().targets.size());
      scene_views_ = world_->scene().views;
    }
  }

  ~HwEngine() override {
    // The threads are joined by then (ThreadGroup lives in main); power off if they never ran.
    if (ptu_ && !ptu_thread_ran_) {
      ptu_->stop();
      ptu_->deactivate();
      ptu_->cleanup();
    }
  }

  // Opens every device; "" or the first failure. Cameras first: they do not move.
  std::string open() {
    if (world_) {
      wide_ = std::make_unique<SimWide>(*world_);
      tele_ = std::make_unique<SimTele>(*world_, pose_slot_);
    } else {
      wide_ = std::make_unique<V4L2Wide>(config_.camera.rig);
      tele_ = std::make_unique<V4L2Tele>(*config_.camera.rig.tele);
    }
    if (auto e = wide_->open(); !e.empty()) return e;
    if (auto e = tele_->open(); !e.empty()) return e;
    const cv::Size s = wide_->size();
    pool_ = std::make_unique<FramePool>(config_.camera.frame_pool * 2, s.width, s.height, CV_8UC3);
    rig_ = stereoRig(s);
    kinematics_ = ptuKinematics();

    ptu_ = pantilt::makePtu(config_.ptu.driver, clock_);
    ptu_name_ = describePtu();
    move_timeout_s_ = config_.ptu.driver.move_timeout_s;
    const std::string& where = ptu_name_;
    if (auto r = ptu_->configure(); !r) return where + ": configure: " + r.error().message();
    if (auto r = ptu_->activate(); !r) {
      ptu_->cleanup();
      return where + ": activate: " + r.error().message();
    }
    samplePose();
    publishPtu();

    const auto& b = config_.base;
    if (b.driver == "sim") {
      base_ = std::make_unique<pantilt::SimulatedBase>(b.sim, clock_);
    } else if (b.driver == "external") {
      auto ext = std::make_unique<pantilt::ExternalBase>(
          b.external_timeout_s, [this](const pantilt::RotateRequest& r) { rotateRequested(r); }, clock_,
          b.sim.start_heading_deg);
      external_ = ext.get();
      base_ = std::move(ext);
    }
    heading_deg_.store(base_ ? base_->headingDeg() : 0.0);
    {
      std::lock_guard lock(pose_slot_.mutex);
      pose_slot_.heading_deg = heading_deg_.load();
    }
    spdlog::info("hardware engine: cameras {} ({}x{} wide), {}, base {}", world_ ? "sim" : "v4l2", s.width, s.height,
                 where, b.driver);
    return "";
  }

  void attach(EngineSink sink) override { sink_ = std::move(sink); }

  void startThreads(ThreadGroup& threads) override {
    ptu_thread_ran_ = true;
    threads.start("verifier", threadSpec("verifier").priority, [this](Worker& w) { verifierLoop(w); });
    threads.start("ptu", threadSpec("ptu").priority, [this](Worker& w) { mechLoop(w); });
    for (int i = 0; i < config_.threads.saliency_workers; ++i)
      threads.start("saliency-" + std::to_string(i), threadSpec("saliency").priority,
                    [this](Worker& w) { saliencyLoop(w); });
    threads.start("tele-grab", threadSpec("tele-grab").priority, [this](Worker& w) { teleLoop(w); });
    threads.start("grab", threadSpec("grab").priority, [this](Worker& w) { grabLoop(w); });
  }

  std::string check(const SearchRequest& r, std::string& sample) const override {
    if (machine_ && active()) return "a search is running; stop it first";
    if (!attention::parseStrategy(r.strategy.empty() ? config_.search.strategy : r.strategy))
      return "unknown strategy " + r.strategy;
    sample = r.sample.empty() ? scene_sample_ : r.sample;
    if (sample.empty()) return "no sample image given (real cameras have no scene sample)";
    return "";
  }

  std::string start(const SearchRequest& r, const PreparedSample& prepared) override {
    std::string sample;
    if (std::string err = check(r, sample); !err.empty()) return err;
    if (!prepared.error.empty()) return prepared.error;
    if (prepared.path != sample || !prepared.verifier) return "internal: the prepared sample is not " + sample;
    const auto strategy = attention::parseStrategy(r.strategy.empty() ? config_.search.strategy : r.strategy);
    verifier_ = prepared.verifier;
    locator_ = prepared.locator;
    machine_ = std::make_unique<search::SearchMachine>(searchParams(), rig_, kinematics_);
    ++search_id_;
    found_truth_.clear();
    false_positives_ = 0;
    detections_ = json::array();
    search::SearchRequest req;
    req.count = r.count > 0 ? r.count : std::max(1, scene_targets_);
    req.strategy = *strategy;
    // Without a base the head cannot turn: one view, where it looks now.
    int views = std::max(1, r.views);
    if (!base_) views = 1;
    req.views.clear();
    const double here = heading_deg_.load();
    for (int i = 0; i < views; ++i) {
      // The scene's headings where the world is simulated; else views around the current heading.
      if (world_ && i < static_cast<int>(scene_views_.size()))
        req.views.push_back(scene_views_[static_cast<std::size_t>(i)]);
      else
        req.views.push_back(wrap360(here + i * config_.search.rotate_deg));
    }
    req.max_fixations = config_.search.max_fixations;
    request_ = {{"sample", sample},
                {"count", req.count},
                {"strategy", std::string(attention::toString(*strategy))},
                {"views", views}};
    started_at_ = SteadyClk::now();
    sink_.event("search", request_,
                "search for " + std::to_string(req.count) + " x " + sample + " (" +
                    std::string(attention::toString(*strategy)) + ", " + std::to_string(views) + " views" +
                    (!base_ && r.views > 1 ? "; drivers.base: none allows one" : "") + ")");
    execute(machine_->handle(search::Start{req}));
    return "";
  }

  std::string stop() override {
    if (!machine_ || !active()) return "no search is running";
    execute(machine_->handle(search::Stop{}));
    mech_q_.try_enqueue(MechJob{MechJob::Kind::Stop, search_id_, {}, 0, 0});
    return "";
  }

  std::string pause() override {
    if (!machine_ || !active()) return "no search is running";
    if (machine_->state() == search::State::Paused) return "already paused";
    execute(machine_->handle(search::Pause{}));
    return "";
  }

  std::string resume() override {
    if (!machine_ || machine_->state() != search::State::Paused) return "the search is not paused";
    execute(machine_->handle(search::Resume{}));
    return "";
  }

  void poll() override {
    EngineEvent e;
    for (int i = 0; i < 16 && events_.pop(e, Ms(0)); ++i) {
      if (!e.kind.empty()) sink_.event(e.kind, e.fields, e.line);
      if (!e.event || !machine_ || e.search != search_id_) continue;
      if (!e.view.empty()) last_view_ = e.view;
      if (auto* f = std::get_if<search::Fault>(&*e.event); f && !reportFault(*f, e.fault_kind)) continue;
      execute(machine_->handle(*e.event));
    }
    if (machine_ && active() &&
        std::chrono::duration<double>(SteadyClk::now() - started_at_).count() > config_.search.timeout_s) {
      reporter_.report(sink_, {"search", "search_timeout", "search exceeded search.timeout_s; stopping", "fault"});
      execute(machine_->handle(search::Stop{}));
      mech_q_.try_enqueue(MechJob{MechJob::Kind::Stop, search_id_, {}, 0, 0});
    }
  }

  // Controller thread: every device fault becomes a watch event, a journal line and a counter, as
  // in the simulated engine; the drivers have already retried what they could (link retries,
  // re-opened cameras), so the engine retries nothing. False: the search already ended, the fault
  // is reported as ignored and the machine does not see it.
  bool reportFault(const search::Fault& f, const char* kind) {
    const std::string device = search::toString(f.device);
    const std::string k = kind ? kind : "device_fault";
    if (!active()) {
      reporter_.report(sink_, {device, k, f.message + " (no search running)", "ignored"});
      return false;
    }
    if (f.device == search::Device::Verifier && f.recoverable)
      reporter_.report(sink_, {device, k, f.message + "; the candidate is skipped", "skip"});
    else
      reporter_.report(sink_, {device, k, f.message, "fault"});
    return true;
  }

  void halt() override {
    if (machine_ && active()) execute(machine_->handle(search::Stop{}));
    ++search_id_;
    mech_q_.try_enqueue(MechJob{MechJob::Kind::Halt, search_id_, {}, 0, 0});
  }

  json status() const override {
    if (!machine_) return nullptr;
    const auto& st = machine_->stats();
    json j = {{"request", request_},
              {"machine_state", search::toString(machine_->state())},
              {"end_reason", search::toString(machine_->endReason())},
              {"view", machine_->view()},
              {"fixations", st.fixations},
              {"found", st.found},
              {"sift_runs", st.sift_runs},
              {"recombinations", st.recombinations},
              {"views_searched", st.views_searched},
              {"modeled_time_s", st.modeledTimeS()},
              {"elapsed_s", std::chrono::duration<double>(SteadyClk::now() - started_at_).count()},
              {"detections", detections_}};
    json reported = json::object();
    for (const auto& [kind, n] : reporter_.reported()) reported[kind] = n;
    j["faults"] = {{"injected", json::object()}, {"reported", reported}};  // nothing is injected here
    if (world_) {
      j["found_true"] = static_cast<int>(found_truth_.size());
      j["false_positives"] = false_positives_;
      j["scene_targets"] = scene_targets_;
    }
    if (!machine_->lastFault().empty()) j["last_fault"] = machine_->lastFault();
    return j;
  }

  json devices() const override {
    json ptu;
    {
      std::lock_guard lock(ptu_status_mutex_);
      const auto& c = ptu_status_.counters;
      ptu = {{"driver", config_.ptu.driver.driver},
             {"state", ptu_status_.state},
             {"pan", ptu_status_.pose.pan_deg},
             {"tilt", ptu_status_.pose.tilt_deg},
             {"counters",
              {{"moves", c.moves},
               {"rejected_moves", c.rejected_moves},
               {"clamped_moves", c.clamped_moves},
               {"stops", c.stops},
               {"faults", c.faults},
               {"recoveries", c.recoveries},
               {"timeouts", c.timeouts},
               {"retries", c.retries},
               {"link_errors", c.link_errors},
               {"protocol_errors", c.protocol_errors},
               {"emergencies", c.emergencies}}},
             {"last_fault", ptu_status_.last_fault ? json(*ptu_status_.last_fault) : json(nullptr)}};
    }
    json base = {{"driver", config_.base.driver}, {"heading", heading_deg_.load()}};
    if (external_) {
      const auto p = external_->pending();
      base["pending"] = p ? json{{"request", p->id},
                                 {"heading", p->target_heading_deg},
                                 {"delta", p->delta_deg},
                                 {"timeout_s", p->timeout_s}}
                          : json(nullptr);
    }
    return {{"ptu", ptu},
            {"cameras", {{"driver", config_.drivers.camera}, {"wide", wide_->counters()}, {"tele", tele_->counters()}}},
            {"base", base}};
  }

  std::string snapshot(const OutputDir& dir, json& files) override {
    cv::Mat tele;
    {
      std::lock_guard lock(tele_mutex_);
      tele = last_tele_.clone();
    }
    return writeSnapshot(dir, snapshotImages(machine_.get(), last_view_, tele), files, nullptr,
                         [&](const std::string& name, const std::string& err, bool) {
                           reporter_.report(
                               sink_, {"disk", "snapshot_write",
                                       "cannot write " + (std::filesystem::path(dir.shown) / name).string() + ": " +
                                           err + "; the search goes on",
                                       "continue"});
                         });
  }

  void reconfigure(const Config& config) override { config_ = config; }

  std::string baseConfirm(std::uint64_t request, bool ok, std::optional<double> heading_deg,
                          const std::string& reason) override {
    if (!external_) return "this daemon's robot base is not external (drivers.base: " + config_.base.driver + ")";
    if (auto r = external_->confirm(request, ok, heading_deg, reason); !r) return r.error().context;
    return "";
  }

 private:
  bool active() const {
    const auto s = machine_->state();
    return s != search::State::Idle && s != search::State::Done && s != search::State::Fault;
  }

  // Set once in open(): the pipeline threads must not read config_ (SIGHUP replaces it).
  std::string describePtu() const {
    const auto& d = config_.ptu.driver;
    if (d.driver == "canopen") return "ptu (canopen on " + d.canopen.interface + ")";
    if (d.driver == "modbus") {
      const auto& l = d.modbus.link;
      return l.kind == pantilt::ModbusLinkConfig::Kind::Tcp
                 ? "ptu (modbus tcp " + l.host + ":" + std::to_string(l.port) + ")"
                 : "ptu (modbus rtu " + l.device + ")";
    }
    return "ptu (sim)";
  }

  // The head's calibration: the scene's for simulated cameras, the head: section for real ones
  // (sizes from what the cameras negotiated). The PTU limits the machine clamps to are the
  // configured ones, so it never asks for a pose the driver would refuse.
  geometry::StereoRig stereoRig(cv::Size s) const {
    if (world_) return world_->stereoRig();
    geometry::StereoRig rig;
    rig.intrinsics = geometry::Intrinsics::fromHorizontalFov(s.width, s.height, config_.head.wide_hfov_deg);
    rig.baseline_m = config_.head.baseline_m;
    rig.left_in_head = geometry::Pose(Eigen::Translation3d(-0.5 * rig.baseline_m, 0, 0));
    return rig;
  }
  geometry::PanTiltKinematics ptuKinematics() const {
    geometry::PanTiltKinematics k;
    if (world_) {
      k = world_->ptuKinematics();
    } else {
      const auto& h = config_.head;
      const auto& t = *config_.camera.rig.tele;
      k.base_in_head = geometry::Pose(Eigen::Translation3d(h.ptu_origin_m[0], h.ptu_origin_m[1], h.ptu_origin_m[2]));
      k.camera_offset = {h.tele_offset_m[0], h.tele_offset_m[1], h.tele_offset_m[2]};
      k.telephoto = geometry::Intrinsics::fromHorizontalFov(static_cast<int>(t.width), static_cast<int>(t.height),
                                                            h.tele_hfov_deg);
    }
    const auto& l = config_.ptu.driver.limits;
    k.limits = {l.pan.min_deg, l.pan.max_deg, l.tilt.min_deg, l.tilt.max_deg};
    return k;
  }

  verify::VerifierParams verifierParams() const { return daemon::verifierParams(config_); }

  search::SearchParams searchParams() const { return daemon::searchParams(config_); }

  // ---- controller thread ----

  void execute(const std::vector<search::Action>& actions) {
    for (const auto& a : actions) {
      std::visit(Overloaded{
                     [&](const search::RequestMaps& m) {
                       if (!grab_q_.try_enqueue(
                               GrabJob{search_id_, m.heading_deg, m.weights, nowNs(), m.evidence ? locator_ : nullptr}))
                         fault(search::Device::Cameras, "grab queue full");
                     },
                     [&](const search::MovePtu& m) {
                       bump(counters_.ptu_moves);
                       if (!mech_q_.try_enqueue(MechJob{MechJob::Kind::Move, search_id_, m.target, m.stabilisation_s, 0,
                                                        config_.ptu.driver.stabilisation}))
                         fault(search::Device::Ptu, "PTU queue full");
                     },
                     [&](const search::StopPtu&) {
                       mech_q_.try_enqueue(MechJob{MechJob::Kind::Stop, search_id_, {}, 0, 0});
                     },
                     [&](const search::Verify& v) {
                       if (!verify_q_.try_enqueue(VerifyJob{search_id_, verifier_, v.attempts, v.hint, nowNs()}))
                         fault(search::Device::Verifier, "verifier queue full");
                     },
                     [&](const search::RotateBase& r) {
                       if (!mech_q_.try_enqueue(MechJob{MechJob::Kind::Rotate, search_id_, {}, 0, r.heading_deg}))
                         fault(search::Device::Base, "PTU queue full");
                     },
                     [&](const search::Notice& n) { notice(n); },
                 },
                 a);
    }
  }

  void fault(search::Device d, const std::string& message) { pushFault(search_id_, d, message, false, "queue_full"); }

  void notice(const search::Notice& n) {
    using K = search::Notice::Kind;
    switch (n.kind) {
      case K::StateChanged: {
        std::string state = "searching";
        if (n.state == search::State::Paused)
          state = "paused";
        else if (n.state == search::State::Idle)
          state = "idle";
        else if (n.state == search::State::Done)
          state = machine_ && machine_->endReason() == search::EndReason::Stopped ? "stopped" : "done";
        else if (n.state == search::State::Fault)
          state = "failed";
        const std::string detail = state == "searching" ? lower(search::toString(n.state)) : n.message;
        sink_.state(state, detail);
        return;
      }
      case K::Fixation: {
        if (!n.fixation) return;
        const auto& f = *n.fixation;
        int truth_target = -1;
        std::string truth;
        if (world_) {
          const sim::Sighting s = world_->telephotoSees(f.pan_tilt, f.heading_deg);
          truth_target = f.is_target ? world_->judgeVerified(f.pan_tilt, f.heading_deg, f.quadCentre())
                                     : world_->targetSeen(f.pan_tilt, f.heading_deg);
          truth = truth_target >= 0 ? " [truth: target]" : s.distractor >= 0 ? " [truth: distractor]" : "";
        }
        char line[256];
        std::snprintf(line, sizeof(line),
                      "fixation %d: view %d band %d rank %d, pan %.2f tilt %.2f -> %s (%d inliers, %d tries)%s",
                      f.number, f.view, f.band, f.rank, f.pan_tilt.pan_deg, f.pan_tilt.tilt_deg,
                      f.is_target ? (f.duplicate ? "target again" : "TARGET") : "no target", f.inliers, f.attempts,
                      truth.c_str());
        json fields = {{"fixation", f.number},
                       {"pass", search::toString(f.pass)},
                       {"view", f.view},
                       {"band", f.band},
                       {"rank", f.rank},
                       {"pan", f.pan_tilt.pan_deg},
                       {"tilt", f.pan_tilt.tilt_deg},
                       {"target", f.is_target ? 1 : 0},
                       {"duplicate", f.duplicate},
                       {"inliers", f.inliers},
                       {"attempts", f.attempts}};
        if (world_) fields["truth_target"] = truth_target;
        sink_.event("fixation", fields, line);
        if (world_ && f.is_target && !f.duplicate) {
          if (truth_target >= 0)
            found_truth_.insert(truth_target);
          else
            ++false_positives_;
        }
        return;
      }
      case K::Detection: {
        if (!n.detection) return;
        const auto& d = *n.detection;
        detections_.push_back({{"fixation", d.fixation},
                               {"azimuth", d.direction.azimuth_deg},
                               {"elevation", d.direction.elevation_deg},
                               {"heading", d.heading_deg},
                               {"inliers", d.inliers}});
        char line[192];
        std::snprintf(line, sizeof(line), "detection %d at azimuth %.1f elevation %.1f (fixation %d, %d inliers)",
                      static_cast<int>(detections_.size()), d.direction.azimuth_deg, d.direction.elevation_deg,
                      d.fixation, d.inliers);
        sink_.event("detection",
                    {{"target", static_cast<int>(detections_.size())},
                     {"fixation", d.fixation},
                     {"azimuth", d.direction.azimuth_deg},
                     {"elevation", d.direction.elevation_deg},
                     {"inliers", d.inliers}},
                    line);
        return;
      }
      case K::Verdict:
        sink_.event("verdict", {{"detail", n.message}}, n.message.empty() ? "verdict" : n.message);
        return;
      case K::WeightsUpdated:
        sink_.event("weights", {{"detail", n.message}}, n.message.empty() ? "weights updated" : n.message);
        return;
      case K::ViewStarted:
        sink_.event("view", {{"view", machine_ ? machine_->view() : 0}},
                    n.message.empty() ? "view started" : n.message);
        return;
      case K::Done: {
        const auto& st = machine_->stats();
        char line[256];
        std::snprintf(line, sizeof(line), "search done (%s): %d of %d found in %d fixations, modelled %.1f s",
                      search::toString(machine_->endReason()), st.found, request_.value("count", 0), st.fixations,
                      st.modeledTimeS());
        json fields = {
            {"found", st.found}, {"fixations", st.fixations}, {"end_reason", search::toString(machine_->endReason())}};
        if (world_) fields["found_true"] = static_cast<int>(found_truth_.size());
        sink_.event("done", fields, line);
        return;
      }
      case K::Fault:
        sink_.event("fault", {{"message", n.message}}, "fault: " + n.message);
        return;
    }
  }

  // Any thread -> controller.
  void push(std::uint64_t search, search::Event e, cv::Mat view = {}) {
    EngineEvent ev;
    ev.search = search;
    ev.event = std::move(e);
    ev.view = std::move(view);
    if (!events_.push(std::move(ev))) bump(counters_.controller_queue_full);
  }

  // Any thread -> controller: a device fault, reported by kind (docs/config.md "faults:").
  void pushFault(std::uint64_t search, search::Device d, std::string message, bool recoverable, const char* kind) {
    EngineEvent ev;
    ev.search = search;
    ev.event = search::Fault{d, std::move(message), recoverable};
    ev.fault_kind = kind;
    if (!events_.push(std::move(ev))) bump(counters_.controller_queue_full);
  }

  // ptu thread, from ExternalBase::rotateBy(): the outside controller is asked on watch.
  void rotateRequested(const pantilt::RotateRequest& r) {
    EngineEvent ev;
    ev.search = rotate_search_;
    ev.kind = "rotate_request";
    ev.fields = {
        {"request", r.id}, {"heading", r.target_heading_deg}, {"delta", r.delta_deg}, {"timeout_s", r.timeout_s}};
    char line[200];
    std::snprintf(
        line, sizeof(line),
        "rotate request %llu: turn the base by %+.1f deg to heading %.1f; confirm with base_confirm within %.0f s",
        static_cast<unsigned long long>(r.id), r.delta_deg, r.target_heading_deg, r.timeout_s);
    ev.line = line;
    if (!events_.push(std::move(ev))) bump(counters_.controller_queue_full);
  }

  // ---- grab thread ----

  void grabLoop(Worker& w) {
    std::optional<GrabJob> job;
    cv::Mat scratch_l, scratch_r;
    SteadyClk::time_point job_deadline;
    bool reported = false;
    while (!w.stopping()) {
      w.beat();
      if (!job) {
        GrabJob next;
        if (grab_q_.wait_dequeue_timed(next, wide_->continuous() ? Ms(0) : Ms(50))) {
          job = next;
          job_deadline = SteadyClk::now() + Ms(3000);
        }
      }
      if (!job) {
        if (!wide_->continuous()) continue;
        // Keep the stream moving between requests; these frames are nobody's.
        if (scratch_l.empty()) {
          scratch_l.create(wide_->size(), CV_8UC3);
          scratch_r.create(wide_->size(), CV_8UC3);
        }
        std::int64_t stamp = 0;
        const auto r = wide_->grab(scratch_l, scratch_r, stamp, heading_deg_.load(), Ms(100));
        if (r == camera::GrabResult::Failed && !reported) {
          spdlog::error("wide cameras failed: {}", wide_->lastError());
          reported = true;
        }
        if (r == camera::GrabResult::Failed) std::this_thread::sleep_for(Ms(100));
        continue;
      }
      FrameHandle l = pool_->acquire(), r = pool_->acquire();
      if (!l.valid() || !r.valid()) {
        pool_->release(l);
        pool_->release(r);
        bump(counters_.frames_dropped);
        pushFault(job->search, search::Device::Cameras, "frame pool exhausted", true, "frame_pool_exhausted");
        job.reset();
        continue;
      }
      std::int64_t stamp = 0;
      const auto got = wide_->grab(pool_->at(l), pool_->at(r), stamp, heading_deg_.load(), Ms(100));
      const bool fresh = got == camera::GrabResult::Ok && stamp >= job->not_before_ns;
      if (!fresh) {
        pool_->release(l);
        pool_->release(r);
        if (got == camera::GrabResult::Failed || SteadyClk::now() > job_deadline) {
          const std::string why = got == camera::GrabResult::Failed
                                      ? wide_->lastError()
                                      : "no fresh stereo pair within 3 s (" + std::string(camera::toString(got)) + ")";
          pushFault(job->search, search::Device::Cameras, why, false,
                    got == camera::GrabResult::Failed ? "camera_error" : "camera_timeout");
          job.reset();
        }
        continue;
      }
      reported = false;
      l.sequence = r.sequence = ++frame_seq_;
      l.stamp_ns = r.stamp_ns = stamp;
      bump(counters_.frames_grabbed);
      if (!saliency_q_.push(SaliencyJob{job->search, l, r, job->heading_deg, job->weights, job->locator})) {
        pool_->release(l);
        pool_->release(r);
        bump(counters_.frames_dropped);
        pushFault(job->search, search::Device::Cameras, "saliency queue full", true, "queue_full");
      }
      job.reset();
    }
    wide_->requestStop();
  }

  // ---- saliency-N threads ----

  void saliencyLoop(Worker& w) {
    saliency::SaliencyEngine engine(saliency_params_);
    SaliencyJob job;
    while (!w.stopping()) {
      w.beat();
      if (!saliency_q_.pop(job, Ms(50))) continue;
      const auto t0 = SteadyClk::now();
      auto maps = std::make_shared<saliency::SaliencyMaps>();
      saliency::SaliencyError err{};
      const bool ok = engine.compute(pool_->at(job.left), job.weights, *maps, &err);
      search::MapsReady ready;
      ready.maps = maps;
      cv::cvtColor(pool_->at(job.left), ready.left_grey, cv::COLOR_BGR2GRAY);
      cv::cvtColor(pool_->at(job.right), ready.right_grey, cv::COLOR_BGR2GRAY);
      cv::Mat view = pool_->at(job.left).clone();
      pool_->release(job.left);
      pool_->release(job.right);
      if (!ok) {
        pushFault(job.search, search::Device::Cameras, "saliency: " + saliency::toString(err), false, "saliency_error");
        continue;
      }
      // The sample-evidence and appearance maps (RequestMaps::evidence).
      if (job.locator) {
        verify::Evidence ev = job.locator->locate(view, maps->saliency.size());
        ready.evidence = std::move(ev.votes);
        ready.appearance = std::move(ev.appearance);
        releaseFreeMemory();
      }
      bump(counters_.maps_computed);
      ready.heading_deg = job.heading_deg;
      ready.compute_ms = std::chrono::duration<double, std::milli>(SteadyClk::now() - t0).count();
      push(job.search, std::move(ready), std::move(view));
    }
  }

  // ---- tele-grab thread ----

  void teleLoop(Worker& w) {
    cv::Mat buf;
    bool reported = false;
    while (!w.stopping()) {
      w.beat();
      if (!tele_->continuous() && tele_demand_.load() == 0) {
        std::this_thread::sleep_for(Ms(5));
        continue;
      }
      std::int64_t stamp = 0;
      const auto r = tele_->grab(buf, stamp, Ms(100));
      if (r == camera::GrabResult::Ok) {
        {
          std::lock_guard lock(tele_slot_.mutex);
          std::swap(tele_slot_.image, buf);  // the old slot buffer is grabbed into next: no copy
          tele_slot_.stamp_ns = stamp;
          ++tele_slot_.seq;
          tele_slot_.error.clear();
        }
        tele_slot_.changed.notify_all();
        reported = false;
        continue;
      }
      if (r == camera::GrabResult::Timeout || r == camera::GrabResult::Stopped) continue;
      {
        std::lock_guard lock(tele_slot_.mutex);
        tele_slot_.error = tele_->lastError().empty() ? std::string(camera::toString(r)) : tele_->lastError();
      }
      if (r == camera::GrabResult::Failed) {
        if (!reported) spdlog::error("telephoto camera failed: {}", tele_->lastError());
        reported = true;
        std::this_thread::sleep_for(Ms(100));
      }
    }
    tele_->requestStop();
  }

  // The next telephoto frame after seq `after` exposed at or after not_before_ns, copied into out;
  // its seq, or nullopt after timeout (beating meanwhile).
  std::optional<std::uint64_t> waitTele(Worker& w, std::uint64_t after, std::int64_t not_before_ns, cv::Mat& out,
                                        Ms timeout, std::int64_t* stamp_ns = nullptr) {
    const auto deadline = SteadyClk::now() + timeout;
    std::unique_lock lock(tele_slot_.mutex);
    while (!(tele_slot_.seq > after && tele_slot_.stamp_ns >= not_before_ns)) {
      if (w.stopping() || SteadyClk::now() > deadline) return std::nullopt;
      tele_slot_.changed.wait_for(lock, Ms(50));
      w.beat();
    }
    tele_slot_.image.copyTo(out);
    if (stamp_ns) *stamp_ns = tele_slot_.stamp_ns;
    return tele_slot_.seq;
  }

  std::string teleError() {
    std::lock_guard lock(tele_slot_.mutex);
    return tele_slot_.error.empty() ? "no frame arrived" : tele_slot_.error;
  }

  // ---- ptu thread: the Ptu and the base belong to it ----

  void samplePose() {
    auto p = ptu_->position();
    if (!p) return;
    const double now = clock_.now();
    const double dt = now - last_pose_t_;
    sim::PtuSample s{p.value().pan_deg, p.value().tilt_deg, 0, 0, ptu_->state() == pantilt::PtuState::Moving, false};
    if (last_pose_t_ > 0 && dt > 1e-4 && dt < 0.5) {
      s.pan_velocity_dps = (s.pan_deg - last_pose_.pan_deg) / dt;
      s.tilt_velocity_dps = (s.tilt_deg - last_pose_.tilt_deg) / dt;
    }
    last_pose_ = p.value();
    last_pose_t_ = now;
    std::lock_guard lock(pose_slot_.mutex);
    pose_slot_.sample = s;
  }

  void publishPtu() {
    std::lock_guard lock(ptu_status_mutex_);
    ptu_status_.state = lower(pantilt::toString(ptu_->state()));
    ptu_status_.counters = ptu_->counters();
    if (auto f = ptu_->lastFault()) ptu_status_.last_fault = f->message();
    ptu_status_.pose = last_pose_;
  }

  // Brings a faulted or powered-off PTU back to Active; "" or why not.
  std::string ensureActive() {
    using S = pantilt::PtuState;
    if (ptu_->state() == S::Fault) {
      if (auto r = ptu_->recover(); !r) return "recover: " + r.error().message();
      spdlog::info("{}: recovered from fault", ptu_name_);
    }
    if (ptu_->state() == S::Inactive) {
      if (auto r = ptu_->activate(); !r) return "activate: " + r.error().message();
    }
    if (ptu_->state() == S::Unconfigured) return "not configured";
    return "";
  }

  void ptuFault(std::uint64_t search, const std::string& what) {
    publishPtu();
    pushFault(search, search::Device::Ptu, what, false, "ptu_error");
  }

  // Waits up to 5 ms for the next job; true (and the job in preempt) when one came.
  bool nextJob(Preempt& preempt) {
    if (mech_q_.wait_dequeue_timed(preempt.job, Ms(5))) {
      preempt.has = true;
      return true;
    }
    return false;
  }

  void moveJob(Worker& w, const MechJob& job, Preempt& preempt) {
    if (auto e = ensureActive(); !e.empty()) return ptuFault(job.search, ptu_name_ + ": " + e);
    const double t0 = clock_.now();
    auto cmd = ptu_->moveTo(job.target.pan_deg, job.target.tilt_deg);
    if (!cmd) return ptuFault(job.search, ptu_name_ + ": " + cmd.error().message());
    const double deadline = t0 + move_timeout_s_;
    for (;;) {
      w.beat();
      if (w.stopping()) return;
      auto reached = ptu_->targetReached();
      samplePose();
      if (!reached) return ptuFault(job.search, ptu_name_ + ": " + reached.error().message());
      if (reached.value()) break;
      if (clock_.now() > deadline) {
        ptu_->stop();
        char buf[200];
        std::snprintf(buf, sizeof buf,
                      "%s: move to pan %.2f tilt %.2f not reached within %.1f s (at pan %.2f tilt %.2f)",
                      ptu_name_.c_str(), cmd.value().pan_deg, cmd.value().tilt_deg, move_timeout_s_, last_pose_.pan_deg,
                      last_pose_.tilt_deg);
        return ptuFault(job.search, buf);
      }
      if (nextJob(preempt)) return;  // a new target or a stop replaces this move
    }
    const double arrived = clock_.now();
    publishPtu();
    push(job.search, search::PtuArrived{{last_pose_.pan_deg, last_pose_.tilt_deg}, arrived - t0});

    // Stabilisation: the configured upper bound, ended early on steady telephoto frames when
    // ptu.stabilisation_early_exit is on.
    pantilt::StabilisationConfig sc = job.stabilisation;
    sc.max_wait_s = job.stabilisation_s;
    sc.min_wait_s = std::min(sc.min_wait_s, sc.max_wait_s);
    pantilt::Stabiliser st(sc);
    st.start(arrived);
    std::optional<Demand> demand;
    if (sc.early_exit) demand.emplace(tele_demand_);
    std::uint64_t seq = 0;
    cv::Mat frame, grey;
    while (st.poll(clock_.now()) == pantilt::Stabiliser::Outcome::Waiting) {
      w.beat();
      if (w.stopping()) return;
      samplePose();
      if (sc.early_exit) {
        std::int64_t stamp = 0;
        if (auto s = waitTele(w, seq, 0, frame, Ms(5), &stamp)) {
          seq = *s;
          cv::cvtColor(frame, grey, cv::COLOR_BGR2GRAY);
          st.feed({grey.data, grey.cols, grey.rows, grey.step[0]}, static_cast<double>(stamp) * 1e-9);
          continue;
        }
      }
      if (nextJob(preempt)) return;
    }
    const double ended = st.endedAt().value_or(clock_.now());
    push(job.search, search::PtuSettled{ended - arrived});
  }

  void rotateJob(Worker& w, const MechJob& job, Preempt& preempt) {
    const double t0 = clock_.now();
    if (!base_) {
      pushFault(job.search, search::Device::Base, "no robot base (drivers.base: none)", false, "no_base");
      return;
    }
    const double delta = wrap180(job.heading_deg - base_->headingDeg());
    if (std::fabs(delta) > 1e-6) {
      rotate_search_ = job.search;
      if (auto r = base_->rotateBy(delta); !r) {
        pushFault(job.search, search::Device::Base, r.error().message(), false, "base_error");
        return;
      }
      // The base turns whatever happens to the search: a stop does not end the wait (later jobs
      // queue behind it); shutdown does.
      for (;;) {
        w.beat();
        if (w.stopping()) return;
        auto done = base_->done();
        if (!done) {
          pushFault(job.search, search::Device::Base, done.error().message(), false, "base_error");
          return;
        }
        if (done.value()) break;
        if (!preempt.has && mech_q_.wait_dequeue_timed(preempt.job, Ms(10))) {
          preempt.has = true;
          if (preempt.job.kind == MechJob::Kind::Halt) return;
        } else if (preempt.has) {
          std::this_thread::sleep_for(Ms(10));
        }
      }
    }
    heading_deg_.store(base_->headingDeg());
    {
      std::lock_guard lock(pose_slot_.mutex);
      pose_slot_.heading_deg = heading_deg_.load();
    }
    push(job.search, search::BaseRotated{base_->headingDeg(), clock_.now() - t0});
  }

  void mechLoop(Worker& w) {
    Preempt pending;
    double last_update = 0;
    while (!w.stopping()) {
      w.beat();
      MechJob job;
      if (pending.has) {
        job = pending.job;
        pending.has = false;
      } else if (!mech_q_.wait_dequeue_timed(job, Ms(20))) {
        // Idle: keep the link and the heartbeats serviced, and the pose current.
        if (clock_.now() - last_update > 0.05) {
          last_update = clock_.now();
          if (ptu_->state() != pantilt::PtuState::Unconfigured && ptu_->state() != pantilt::PtuState::Fault) {
            ptu_->update();
            samplePose();
          }
          publishPtu();
        }
        continue;
      }
      switch (job.kind) {
        case MechJob::Kind::Stop:
        case MechJob::Kind::Halt:
          if (ptu_->state() == pantilt::PtuState::Moving) ptu_->stop();
          publishPtu();
          break;
        case MechJob::Kind::Move:
          moveJob(w, job, pending);
          break;
        case MechJob::Kind::Rotate:
          rotateJob(w, job, pending);
          break;
      }
    }
    // Shutdown: stop, power off (brakes engage), close the link.
    ptu_->stop();
    ptu_->deactivate();
    ptu_->cleanup();
    publishPtu();
  }

  // ---- verifier thread ----

  void verifierLoop(Worker& w) {
    VerifyJob job;
    cv::Mat tele;
    while (!w.stopping()) {
      w.beat();
      if (!verify_q_.wait_dequeue_timed(job, Ms(50))) continue;
      if (!job.verifier) continue;
      const auto t0 = SteadyClk::now();
      Demand demand(tele_demand_);
      std::uint64_t seq = 0;
      int frames = 0;
      // Each attempt takes a fresh telephoto frame, exposed after the PTU settled.
      auto source = [&](cv::Mat& out) {
        w.beat();
        auto s = waitTele(w, seq, job.not_before_ns, tele, Ms(2000));
        if (!s) return false;
        seq = *s;
        ++frames;
        out = tele;
        std::lock_guard lock(tele_mutex_);
        tele.copyTo(last_tele_);
        return true;
      };
      const verify::AttemptsVerdict v = job.verifier->verifyAttempts(source, job.attempts, job.hint);
      bump(counters_.verifications);
      releaseFreeMemory();
      if (frames == 0) {
        pushFault(job.search, search::Device::Verifier, "no telephoto frame within 2 s: " + teleError(), true,
                  "tele_timeout");
        continue;
      }
      search::VerdictReady ready;
      ready.is_target = v.verdict.is_target;
      ready.inliers = v.verdict.inliers;
      ready.attempts = v.attempts;
      ready.quad = v.verdict.quad;
      ready.compute_ms = std::chrono::duration<double, std::milli>(SteadyClk::now() - t0).count();
      push(job.search, ready);
    }
  }

  Config config_;
  Counters& counters_;
  FaultReporter reporter_{counters_};  // controller thread
  EngineSink sink_;
  std::unique_ptr<sim::World> world_;  // drivers.camera: sim
  std::string scene_sample_;
  int scene_targets_ = 0;
  std::vector<double> scene_views_;
  pantilt::SteadyClock clock_;
  saliency::SaliencyParams saliency_params_;  // read by the saliency workers
  std::string ptu_name_;                      // "ptu (modbus tcp host:port)", for messages
  double move_timeout_s_ = 5;
  std::unique_ptr<WideSource> wide_;
  std::unique_ptr<TeleSource> tele_;
  std::unique_ptr<FramePool> pool_;
  geometry::StereoRig rig_;
  geometry::PanTiltKinematics kinematics_;
  // ptu thread (opened in open(), before the thread starts).
  std::unique_ptr<pantilt::Ptu> ptu_;
  std::unique_ptr<pantilt::RobotBase> base_;
  pantilt::ExternalBase* external_ = nullptr;  // base_ when drivers.base: external (confirm() is thread-safe)
  bool ptu_thread_ran_ = false;
  pantilt::PtuPose last_pose_;
  double last_pose_t_ = 0;
  std::uint64_t rotate_search_ = 0;
  mutable std::mutex ptu_status_mutex_;
  PtuSnapshot ptu_status_;
  std::atomic<double> heading_deg_{0};
  PoseSlot pose_slot_;
  TeleSlot tele_slot_;
  std::atomic<int> tele_demand_{0};
  std::uint64_t frame_seq_ = 0;  // grab thread
  SpscQueue<GrabJob> grab_q_;
  MpscInbox<SaliencyJob> saliency_q_;
  SpscQueue<MechJob> mech_q_;
  SpscQueue<VerifyJob> verify_q_;
  MpscInbox<EngineEvent> events_;
  std::mutex tele_mutex_;
  cv::Mat last_tele_;
  // Controller-thread state.
  std::unique_ptr<search::SearchMachine> machine_;
  std::shared_ptr<verify::Verifier> verifier_;
  std::shared_ptr<const verify::Locator> locator_;  // null: the search runs on saliency alone
  std::uint64_t search_id_ = 0;
  json request_;
  json detections_ = json::array();
  std::set<int> found_truth_;
  int false_positives_ = 0;
  cv::Mat last_view_;
  SteadyClk::time_point started_at_ = SteadyClk::now();
};

}  // namespace

std::unique_ptr<SearchEngine> makeHwEngine(const Config& config, Counters& counters, std::string& error) {
  std::unique_ptr<sim::World> world;
  if (config.drivers.camera == "sim") {
    try {
      world = std::make_unique<sim::World>(sim::loadScene(config.sim.scene));
    } catch (const std::exception& e) {
      error = "scene " + config.sim.scene + ": " + e.what();
      return nullptr;
    }
  } else if (!config.camera.has_rig || !config.camera.rig.tele) {
    error = "drivers.camera: v4l2 needs camera.left, camera.right (or side_by_side) and camera.tele";
    return nullptr;
  }
  auto engine = std::make_unique<HwEngine>(config, counters, std::move(world));
  error = engine->open();
  if (!error.empty()) return nullptr;
  return engine;
}

}  // namespace saccade::daemon
