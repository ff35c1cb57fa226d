// Replay (drivers.camera: replay, saccade-bench search --replay): a recording (recorder.h) behind
// the device interfaces of devices.h, so that the one engine runs a search on it. The wide camera
// gives the pairs recorded at the heading asked for, in their order; the PTU goes where a recorded
// move with the same target went, in the time it took; the telephoto camera gives the frames
// recorded after that move. Where the search asks for what the recording does not have (a view,
// a move to a target never recorded, more frames than were taken) the device fails with a message
// naming what was asked and the nearest recorded one: nothing is invented.
//
// Thread-safety: Replay is thread-safe (the grab, tele-grab and ptu threads share it); the devices
// are bound to their threads as every device is.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "common/mutex.h"
#include "control/unique_fd.h"
#include "devices/devices.h"
#include "geometry/camera.h"
#include "geometry/pan_tilt.h"
#include "pantilt/ptu.h"

namespace saccade::daemon {

// The head's geometry and the PTU's limits as the recorded search used them (the metadata's
// "geometry"), so that the replay triangulates and aims exactly as the recorded search did.
nlohmann::json geometryJson(const geometry::StereoRig& rig, const geometry::PanTiltKinematics& k,
                            const pantilt::PtuLimits& limits);

class Replay {
 public:
  // Reads the whole recording; "" or what is wrong with it (not a bag, no search in it).
  static std::string load(const std::string& path, std::shared_ptr<Replay>& out);

  const std::string& path() const { return path_; }
  // The recorded search's request and sample (a memfd with the recorded bytes).
  const std::string& samplePath() const { return sample_path_; }
  bool sampleGrey() const { return sample_grey_; }
  int count() const { return count_; }
  const std::string& strategy() const { return strategy_; }
  const std::vector<double>& views() const { return views_; }
  const std::string& configText() const { return config_text_; }
  const nlohmann::json& metadata() const { return metadata_; }
  cv::Size wideSize() const { return wide_size_; }
  const geometry::StereoRig& rig() const { return rig_; }
  const geometry::PanTiltKinematics& kinematics() const { return kinematics_; }
  const pantilt::PtuLimits& limits() const { return limits_; }
  std::size_t widePairs() const {
    MutexLock lock(mutex_);
    return wide_.size();
  }
  std::size_t teleFrames() const {
    MutexLock lock(mutex_);
    return tele_.size();
  }

  // The next pair recorded at heading_deg; "" or why there is none.
  std::string nextWide(double heading_deg, cv::Mat& left, cv::Mat& right);
  // A move to target: where the recorded move to the same target arrived and how long it took,
  // and the telephoto frames that follow are that move's. nullopt: no such move was recorded
  // (the telephoto then fails, naming the target and the nearest recorded one).
  struct Move {
    double pan_deg = 0, tilt_deg = 0, duration_s = 0;
  };
  std::optional<Move> move(double pan_deg, double tilt_deg);
  void setHeading(double heading_deg);  // the replayed base turned (for messages)
  // The next telephoto frame of the current move; "" or why there is none.
  std::string nextTele(cv::Mat& out);

 private:
  struct Pair {
    double t = 0, heading = 0;
    cv::Mat left, right;
  };
  struct Tele {
    std::uint32_t move = 0;
    cv::Mat image;
  };
  struct RecordedMove {
    std::uint32_t id = 0;
    double t = 0, pan = 0, tilt = 0;
    std::optional<double> arrived_t, arrived_pan, arrived_tilt;
    bool used = false;
  };
  std::string index(const std::string& path);

  std::string path_, sample_path_, strategy_, config_text_;
  UniqueFd sample_fd_;
  bool sample_grey_ = false;
  int count_ = 1;
  std::vector<double> views_;
  nlohmann::json metadata_;
  cv::Size wide_size_;
  geometry::StereoRig rig_;
  geometry::PanTiltKinematics kinematics_;
  pantilt::PtuLimits limits_;

  mutable saccade::Mutex mutex_;
  std::vector<Pair> wide_ SACCADE_GUARDED_BY(mutex_);
  std::vector<bool> wide_used_ SACCADE_GUARDED_BY(mutex_);
  std::vector<Tele> tele_ SACCADE_GUARDED_BY(mutex_);
  std::vector<RecordedMove> moves_ SACCADE_GUARDED_BY(mutex_);
  // The current move: its id (0: none recorded) and what was asked, for messages.
  std::uint32_t current_ SACCADE_GUARDED_BY(mutex_) = 0;
  std::size_t tele_cursor_ SACCADE_GUARDED_BY(mutex_) = 0;
  double heading_ SACCADE_GUARDED_BY(mutex_) = 0;
  std::string missing_ SACCADE_GUARDED_BY(mutex_);
};

// The replay devices over one Replay (devices.cpp makeDevices, drivers.camera: replay).
std::unique_ptr<WideSource> makeReplayWide(std::shared_ptr<Replay> r);
std::unique_ptr<TeleSource> makeReplayTele(std::shared_ptr<Replay> r);
std::unique_ptr<pantilt::Ptu> makeReplayPtu(std::shared_ptr<Replay> r, const pantilt::Clock& clock);
std::unique_ptr<pantilt::RobotBase> makeReplayBase(std::shared_ptr<Replay> r);

}  // namespace saccade::daemon
