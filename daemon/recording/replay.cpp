// A recording behind the device interfaces (replay.h).
#include "recording/replay.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <map>

#include <sys/mman.h>
#include <unistd.h>

#include "common/angles.h"
#include "pantilt/ptu_base.h"
#include "pantilt/robot_base.h"
#include "recording/bag_io.h"
#include "recording/recorder.h"

namespace saccade::daemon {

using nlohmann::json;

namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;
constexpr double kSameDeg = 0.01;  // a replayed target or heading is the recorded one within this

json intrinsicsJson(const geometry::Intrinsics& i) {
  return {{"width", i.width}, {"height", i.height}, {"fx", i.fx}, {"fy", i.fy}, {"cx", i.cx}, {"cy", i.cy}};
}
geometry::Intrinsics intrinsicsFrom(const json& j) {
  geometry::Intrinsics i;
  i.width = j.at("width");
  i.height = j.at("height");
  i.fx = j.at("fx");
  i.fy = j.at("fy");
  i.cx = j.at("cx");
  i.cy = j.at("cy");
  return i;
}
json poseJson(const geometry::Pose& p) {
  json a = json::array();
  for (int i = 0; i < 16; ++i) a.push_back(p.matrix()(i % 4, i / 4));
  return a;
}
geometry::Pose poseFrom(const json& a) {
  geometry::Pose p = geometry::Pose::Identity();
  for (int i = 0; i < 16; ++i) p.matrix()(i % 4, i / 4) = a.at(static_cast<std::size_t>(i)).get<double>();
  return p;
}
json axisJson(const pantilt::AxisLimits& a) {
  return {{"min_deg", a.min_deg},
          {"max_deg", a.max_deg},
          {"max_velocity_dps", a.max_velocity_dps},
          {"acceleration_dps2", a.acceleration_dps2}};
}
pantilt::AxisLimits axisFrom(const json& j) {
  return {j.at("min_deg").get<double>(), j.at("max_deg").get<double>(), j.at("max_velocity_dps").get<double>(),
          j.at("acceleration_dps2").get<double>()};
}

cv::Mat toMat(const bag::Message& m) {
  const int type = m.encoding == "mono8" ? CV_8UC1 : CV_8UC3;
  if ((m.encoding != "bgr8" && m.encoding != "mono8") || m.width <= 0 || m.height <= 0 ||
      m.data.size() < m.step * static_cast<std::size_t>(m.height))
    return {};
  return cv::Mat(m.height, m.width, type, const_cast<std::uint8_t*>(m.data.data()), m.step).clone();
}

std::string fmt(const char* f, double a, double b, double c = 0, double d = 0, double e = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, f, a, b, c, d, e);
  return buf;
}

}  // namespace

json geometryJson(const geometry::StereoRig& rig, const geometry::PanTiltKinematics& k,
                  const pantilt::PtuLimits& limits) {
  return {{"wide",
           {{"intrinsics", intrinsicsJson(rig.intrinsics)},
            {"baseline_m", rig.baseline_m},
            {"left_in_head", poseJson(rig.left_in_head)}}},
          {"telephoto",
           {{"intrinsics", intrinsicsJson(k.telephoto)},
            {"base_in_head", poseJson(k.base_in_head)},
            {"camera_offset", {k.camera_offset.x(), k.camera_offset.y(), k.camera_offset.z()}}}},
          {"ptu_limits",
           {{"pan", axisJson(limits.pan)},
            {"tilt", axisJson(limits.tilt)},
            {"clamp", limits.policy == pantilt::LimitPolicy::Clamp},
            {"target_tolerance_deg", limits.target_tolerance_deg}}}};
}

std::string Replay::load(const std::string& path, std::shared_ptr<Replay>& out) {
  auto r = std::shared_ptr<Replay>(new Replay());
  if (auto e = r->index(path); !e.empty()) return "replay " + path + ": " + e;
  out = std::move(r);
  return "";
}

std::string Replay::index(const std::string& path) {
  // Before any device reads it; held anyway, so that every access to the recording is under it.
  MutexLock lock(mutex_);
  path_ = path;
  std::vector<bag::Message> all;
  if (auto e = bag::readAll(path, all); !e.empty()) return e;
  std::map<std::uint32_t, Pair> pairs;
  std::map<std::uint32_t, std::size_t> move_at;
  std::vector<std::uint8_t> sample;
  bool have_meta = false;
  for (auto& m : all) {
    if (m.topic == topics::kMetadata && !have_meta) {
      metadata_ = json::parse(m.text, nullptr, false);
      have_meta = !metadata_.is_discarded();
    } else if (m.topic == topics::kConfig && config_text_.empty()) {
      config_text_ = m.text;
    } else if (m.topic == topics::kSample && sample.empty()) {
      sample = m.data;
    } else if (m.topic == topics::kWideLeft) {
      pairs[m.seq].left = toMat(m);
      pairs[m.seq].t = m.t;
    } else if (m.topic == topics::kWideRight) {
      pairs[m.seq].right = toMat(m);
    } else if (m.topic == topics::kWideJoints && !m.position.empty()) {
      pairs[m.seq].heading = wrap360(m.position[0] * kRadToDeg);
    } else if (m.topic == topics::kTele) {
      tele_.push_back({m.seq, toMat(m)});
    } else if (m.topic == topics::kPtuCommand && m.position.size() >= 2) {
      move_at[m.seq] = moves_.size();
      moves_.push_back({m.seq, m.t, m.position[0] * kRadToDeg, m.position[1] * kRadToDeg, {}, {}, {}, false});
    } else if (m.topic == topics::kPtuArrived && m.position.size() >= 2) {
      if (auto it = move_at.find(m.seq); it != move_at.end()) {
        auto& mv = moves_[it->second];
        mv.arrived_t = m.t;
        mv.arrived_pan = m.position[0] * kRadToDeg;
        mv.arrived_tilt = m.position[1] * kRadToDeg;
      }
    }
  }
  if (!have_meta) return "no search in it (no " + std::string(topics::kMetadata) + " message)";
  for (auto& [seq, p] : pairs)
    if (!p.left.empty() && !p.right.empty()) wide_.push_back(std::move(p));
  if (wide_.empty()) return "no wide stereo pair in it";
  wide_used_.assign(wide_.size(), false);
  wide_size_ = wide_.front().left.size();
  if (sample.empty()) return "no sample image in it";
  try {
    const auto& req = metadata_.at("request");
    count_ = req.value("count", 1);
    strategy_ = req.value("strategy", "");
    views_ = metadata_.at("views_deg").get<std::vector<double>>();
    sample_grey_ = metadata_.value("sample_grey", false);
    const auto& g = metadata_.at("geometry");
    rig_.intrinsics = intrinsicsFrom(g.at("wide").at("intrinsics"));
    rig_.baseline_m = g.at("wide").at("baseline_m");
    rig_.left_in_head = poseFrom(g.at("wide").at("left_in_head"));
    kinematics_.telephoto = intrinsicsFrom(g.at("telephoto").at("intrinsics"));
    kinematics_.base_in_head = poseFrom(g.at("telephoto").at("base_in_head"));
    const auto& off = g.at("telephoto").at("camera_offset");
    kinematics_.camera_offset =
        Eigen::Vector3d(off.at(0).get<double>(), off.at(1).get<double>(), off.at(2).get<double>());
    const auto& l = g.at("ptu_limits");
    limits_.pan = axisFrom(l.at("pan"));
    limits_.tilt = axisFrom(l.at("tilt"));
    limits_.policy = l.value("clamp", false) ? pantilt::LimitPolicy::Clamp : pantilt::LimitPolicy::Reject;
    limits_.target_tolerance_deg = l.at("target_tolerance_deg");
  } catch (const std::exception& e) {
    return std::string("its metadata lacks the search's request or geometry: ") + e.what();
  }
  heading_ = views_.empty() ? 0.0 : views_.front();
  // The sample as an unnamed file, so that prepareSample() reads the recorded bytes as it reads
  // any sample.
  const int fd = ::memfd_create("saccade-replay-sample", MFD_CLOEXEC);
  if (fd < 0) return "memfd_create failed";
  sample_fd_.reset(fd);
  if (::write(fd, sample.data(), sample.size()) != static_cast<ssize_t>(sample.size()))
    return "cannot write the sample into memory";
  sample_path_ = "/proc/self/fd/" + std::to_string(fd);
  return "";
}

std::string Replay::nextWide(double heading_deg, cv::Mat& left, cv::Mat& right) {
  MutexLock lock(mutex_);
  std::size_t at_heading = 0;
  double nearest = 0, best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < wide_.size(); ++i) {
    const double d = std::fabs(wrap180(heading_deg - wide_[i].heading));
    if (d < best) best = d, nearest = wide_[i].heading;
    if (d > kSameDeg) continue;
    ++at_heading;
    if (wide_used_[i]) continue;
    wide_used_[i] = true;
    wide_[i].left.copyTo(left);
    wide_[i].right.copyTo(right);
    return "";
  }
  if (at_heading > 0)
    return fmt("replay: the recording has no more wide pairs at heading %.2f deg (all %.0f recorded there are used)",
               heading_deg, static_cast<double>(at_heading));
  return fmt("replay: no wide pair recorded at heading %.2f deg; the nearest recorded heading is %.2f deg", heading_deg,
             nearest);
}

std::optional<Replay::Move> Replay::move(double pan_deg, double tilt_deg) {
  MutexLock lock(mutex_);
  tele_cursor_ = 0;
  const RecordedMove* nearest = nullptr;
  double best = std::numeric_limits<double>::infinity();
  for (auto& m : moves_) {
    const double d = std::hypot(pan_deg - m.pan, tilt_deg - m.tilt);
    if (d < best) best = d, nearest = &m;
    if (m.used || std::fabs(pan_deg - m.pan) > kSameDeg || std::fabs(tilt_deg - m.tilt) > kSameDeg) continue;
    m.used = true;
    current_ = m.id;
    Move out{m.arrived_pan.value_or(m.pan), m.arrived_tilt.value_or(m.tilt),
             m.arrived_t ? std::max(0.0, *m.arrived_t - m.t) : 0.0};
    return out;
  }
  current_ = 0;
  missing_ = nearest ? fmt("replay: no telephoto frame recorded at pan %.2f tilt %.2f deg (view at heading %.1f deg): "
                           "the recording has no move there; the nearest recorded fixation is pan %.2f tilt %.2f",
                           pan_deg, tilt_deg, heading_, nearest->pan, nearest->tilt)
                     : fmt("replay: no telephoto frame recorded at pan %.2f tilt %.2f deg (view at heading %.1f deg): "
                           "the recording has no PTU move at all",
                           pan_deg, tilt_deg, heading_);
  return std::nullopt;
}

void Replay::setHeading(double heading_deg) {
  MutexLock lock(mutex_);
  heading_ = heading_deg;
}

std::string Replay::nextTele(cv::Mat& out) {
  MutexLock lock(mutex_);
  if (current_ == 0) return missing_.empty() ? "replay: no telephoto frame before the first move" : missing_;
  for (std::size_t i = tele_cursor_; i < tele_.size(); ++i) {
    if (tele_[i].move != current_) continue;
    tele_[i].image.copyTo(out);
    tele_cursor_ = i + 1;
    return "";
  }
  for (const auto& m : moves_)
    if (m.id == current_)
      return fmt("replay: the recording has no more telephoto frames after the move to pan %.2f tilt %.2f deg", m.pan,
                 m.tilt);
  return "replay: no more telephoto frames";
}

namespace {

// Strictly increasing steady-clock stamps: each replayed frame is a fresh one.
// What a replayed camera reports: the last grab's error, a fresh stamp per frame (the recorded
// stamps lie in the past of this run) and the frames given. Thread-safe.
class ReplayFrames {
 public:
  camera::GrabResult finish(std::string error, std::int64_t& stamp_ns) {
    MutexLock lock(mutex_);
    error_ = std::move(error);
    if (!error_.empty()) return camera::GrabResult::Failed;
    last_ = std::max(last_ + 1, steadyNowNs());
    stamp_ns = last_;
    ++frames_;
    return camera::GrabResult::Ok;
  }
  std::string lastError() const {
    MutexLock lock(mutex_);
    return error_;
  }
  std::uint64_t frames() const { return frames_.load(); }

 private:
  mutable saccade::Mutex mutex_;
  std::string error_ SACCADE_GUARDED_BY(mutex_);
  std::int64_t last_ SACCADE_GUARDED_BY(mutex_) = 0;
  std::atomic<std::uint64_t> frames_{0};
};

class ReplayWide final : public WideSource {
 public:
  explicit ReplayWide(std::shared_ptr<Replay> r) : r_(std::move(r)) {}
  std::string open() override { return ""; }
  cv::Size size() const override { return r_->wideSize(); }
  bool continuous() const override { return false; }
  camera::GrabResult grab(cv::Mat& left, cv::Mat& right, std::int64_t& stamp_ns, double heading_deg, Ms) override {
    return frames_.finish(r_->nextWide(heading_deg, left, right), stamp_ns);
  }
  void requestStop() override {}
  std::string lastError() const override { return frames_.lastError(); }
  json counters() const override {
    return {{"driver", "replay"}, {"frames", frames_.frames()}, {"recorded_pairs", r_->widePairs()}};
  }

 private:
  std::shared_ptr<Replay> r_;
  ReplayFrames frames_;
};

class ReplayTele final : public TeleSource {
 public:
  explicit ReplayTele(std::shared_ptr<Replay> r) : r_(std::move(r)) {}
  std::string open() override { return ""; }
  bool continuous() const override { return false; }
  camera::GrabResult grab(cv::Mat& out, std::int64_t& stamp_ns, Ms) override {
    return frames_.finish(r_->nextTele(out), stamp_ns);
  }
  void requestStop() override {}
  std::string lastError() const override { return frames_.lastError(); }
  json counters() const override {
    return {{"driver", "replay"}, {"frames", frames_.frames()}, {"recorded_frames", r_->teleFrames()}};
  }

 private:
  std::shared_ptr<Replay> r_;
  ReplayFrames frames_;
};

// Goes where the recorded move to the same target went, in the recorded time.
class ReplayPtu final : public pantilt::PtuBase {
 public:
  ReplayPtu(std::shared_ptr<Replay> r, const pantilt::Clock& clock)
      : PtuBase(r->limits()), r_(std::move(r)), clock_(clock) {}

 protected:
  pantilt::PtuStatus doConfigure() override { return pantilt::Done{}; }
  pantilt::PtuStatus doActivate() override { return pantilt::Done{}; }
  pantilt::PtuStatus doDeactivate() override { return pantilt::Done{}; }
  void doCleanup() override {}
  pantilt::PtuStatus doRecover() override { return pantilt::Done{}; }
  pantilt::PtuStatus doMoveTo(pantilt::PtuPose target) override {
    from_ = where();
    if (auto m = r_->move(target.pan_deg, target.tilt_deg)) {
      goal_ = {m->pan_deg, m->tilt_deg};
      reach_t_ = clock_.now() + m->duration_s;
    } else {
      goal_ = target;  // the PTU can go there; the telephoto has nothing to show (Replay::nextTele)
      reach_t_ = clock_.now();
    }
    return pantilt::Done{};
  }
  pantilt::PtuStatus doStop() override {
    goal_ = where();
    reach_t_ = clock_.now();
    return pantilt::Done{};
  }
  Result<pantilt::PtuPose, pantilt::PtuError> doPosition() override { return where(); }
  Result<bool, pantilt::PtuError> doTargetReached() override { return clock_.now() >= reach_t_; }
  pantilt::PtuStatus doUpdate() override { return pantilt::Done{}; }

 private:
  pantilt::PtuPose where() const { return clock_.now() >= reach_t_ ? goal_ : from_; }

  std::shared_ptr<Replay> r_;
  const pantilt::Clock& clock_;
  pantilt::PtuPose from_, goal_;
  double reach_t_ = 0;
};

// Turns at once: the recording's views are where the recorded base was.
class ReplayBase final : public pantilt::RobotBase {
 public:
  explicit ReplayBase(std::shared_ptr<Replay> r)
      : r_(std::move(r)), heading_(r_->views().empty() ? 0.0 : r_->views().front()) {}
  pantilt::PtuStatus rotateBy(double delta_deg) override {
    heading_ = wrap360(heading_ + delta_deg);
    r_->setHeading(heading_);
    return pantilt::Done{};
  }
  Result<bool, pantilt::PtuError> done() override { return true; }
  bool busy() const override { return false; }
  double headingDeg() const override { return heading_; }

 private:
  std::shared_ptr<Replay> r_;
  double heading_;
};

}  // namespace

std::unique_ptr<WideSource> makeReplayWide(std::shared_ptr<Replay> r) { return std::make_unique<ReplayWide>(r); }
std::unique_ptr<TeleSource> makeReplayTele(std::shared_ptr<Replay> r) { return std::make_unique<ReplayTele>(r); }
std::unique_ptr<pantilt::Ptu> makeReplayPtu(std::shared_ptr<Replay> r, const pantilt::Clock& clock) {
  return std::make_unique<ReplayPtu>(r, clock);
}
std::unique_ptr<pantilt::RobotBase> makeReplayBase(std::shared_ptr<Replay> r) {
  return std::make_unique<ReplayBase>(r);
}

}  // namespace saccade::daemon
