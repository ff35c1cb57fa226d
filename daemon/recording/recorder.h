// The recorder (docs/recording.md): what a search used, written as a ROS 1 bag (bag_io.h) on a
// thread of its own behind a bounded queue. The pipeline threads hand it copies into preallocated
// items and never wait for it: when the queue or the image slots are full the message is dropped
// and counted (status: record.dropped). Only a lossless recorder (the lockstep bench, which has
// no real time to keep) waits for room instead.
//
// Thread-safety: start(), stop() and status() from one thread (the controller); the producers
// (wide, tele, joints, text, compressed) from any thread, at any time: they do nothing while no
// recording runs.
#pragma once

#include <atomic>
#include <cmath>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "common/error.h"
#include "common/mutex.h"
#include "control/unique_fd.h"
#include "runtime/queues.h"

namespace saccade::bag {
class Writer;
}

namespace saccade::daemon {

// The topics (docs/recording.md lists their types and fields).
namespace topics {
inline constexpr const char* kWideLeft = "/wide/left/image_raw";
inline constexpr const char* kWideRight = "/wide/right/image_raw";
inline constexpr const char* kWideJoints = "/wide/joint_states";  // base_yaw of each pair (seq = pair)
inline constexpr const char* kTele = "/tele/image_raw";           // seq = the move it was taken after
inline constexpr const char* kTeleJoints = "/tele/joint_states";  // pan, tilt measured at the frame
inline constexpr const char* kPtuJoints = "/ptu/joint_states";    // pan, tilt measured (all samples)
inline constexpr const char* kPtuCommand = "/ptu/command";        // each move's target (seq = move)
inline constexpr const char* kPtuArrived = "/ptu/arrived";        // where each move arrived (seq = move)
inline constexpr const char* kBaseJoints = "/base/joint_states";  // base_yaw after each turn
inline constexpr const char* kEvents = "/saccade/events";
inline constexpr const char* kConfig = "/saccade/config";
inline constexpr const char* kMetadata = "/saccade/metadata";
inline constexpr const char* kSample = "/saccade/sample";
}  // namespace topics

// Where a recording goes. The bag is written at path (rosbag opens files by name); with copy_to
// set, path is the daemon's own unnamed spool file (spool keeps it) and the bag is copied into
// copy_to, the client's descriptor, when the recording stops.
struct RecordTarget {
  std::string path;
  std::string shown;  // the name as the client or the configuration gave it
  UniqueFd spool;
  std::shared_ptr<const UniqueFd> copy_to;
  std::uint64_t max_bytes = 0;  // the bag stops growing past this (0: no cap)
};

// An unnamed spool file in dir (O_TMPFILE: nothing is left behind), for a recording into a client's
// descriptor; Ok, or io_error: what failed.
Status makeSpool(const std::string& dir, RecordTarget& t);
// record.spool_dir, else systemd's $STATE_DIRECTORY, else $TMPDIR, else /tmp.
std::string recordSpoolDir(const std::string& configured);
// Ok when a client's descriptor can take a bag (a regular file open for writing), else
// bad_request: why not.
Status recordDescriptorProblem(int fd, const std::string& name);

struct RecordStats {
  bool active = false;
  std::string file;
  std::uint64_t messages = 0, bytes = 0, dropped = 0;
  std::string error;  // why the recording stopped writing (a full disk, the size cap), or ""
  nlohmann::json toJson() const;
};

class ThreadGroup;
class Worker;

class Recorder {
 public:
  explicit Recorder(int image_slots = 16, unsigned queue_depth = 512);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  // Grows every slot to hold a wide pair of `wide` and a telephoto frame of `tele` (8-bit BGR)
  // now, pages touched, so that a recording allocates nothing while it runs and the memory is a
  // step at the first recording, not a slow rise: slots x (max(wide, tele) + wide) x 3 bytes.
  // Call before start(), never while on().
  void reserve(cv::Size wide, cv::Size tele);
  // The group its `recorder` thread (threads.h) is started in, so that the supervisor watches it;
  // without one (the lockstep bench, tests) a group of its own. Call before start(); the group
  // must outlive the Recorder.
  void useThreads(ThreadGroup& threads) { threads_ = &threads; }
  // "" or why not (a recording runs, the bag cannot be created, no thread can be had).
  std::string start(RecordTarget target, bool lossless = false);
  // Drains the queue, closes the bag (and copies it into the client's descriptor); its numbers.
  RecordStats stop();
  bool on() const { return on_.load(std::memory_order_acquire); }
  RecordStats status() const;
  std::uint64_t droppedTotal() const { return dropped_total_.load(std::memory_order_relaxed); }

  void wide(const cv::Mat& left, const cv::Mat& right, double t, std::uint32_t seq, double heading_deg);
  void tele(const cv::Mat& frame, double t, std::uint32_t move, double pan_deg, double tilt_deg);
  // A pan/tilt JointState (degrees in, radians written); velocities when given (NaN: none).
  void panTilt(const char* topic, double t, std::uint32_t seq, double pan_deg, double tilt_deg, double pan_dps = NAN,
               double tilt_dps = NAN);
  void baseYaw(const char* topic, double t, std::uint32_t seq, double heading_deg);
  void text(const char* topic, double t, std::string data);
  void compressed(const char* topic, double t, std::string format, std::vector<std::uint8_t> bytes);

 private:
  enum class Kind : std::uint8_t { Wide, Tele, PanTilt, Yaw, Text, Compressed };
  struct Item {
    Kind kind = Kind::Text;
    const char* topic = "";
    double t = 0;
    std::uint32_t seq = 0;
    double v[4] = {0, 0, 0, 0};
    int slot = -1;  // the image slot holding its images, or -1
    std::string s;
    std::vector<std::uint8_t> bytes;
  };
  // A free item (an image slot too, when image); false: drop. Counts the producer in.
  bool acquire(std::uint32_t& index, bool image);
  void submit(std::uint32_t index);
  void drop(bool image, std::uint32_t slot);
  std::pair<std::uint64_t, int> payloadOf(const Item& it) const;
  std::string write(Item& it);
  void release(std::uint32_t index);
  void run(Worker& w);  // the recorder thread
  ThreadGroup& threads();

  const int image_slots_;
  struct Slot {
    // a and b are views of the slot's own storage, which only ever grows: a slot that held a
    // telephoto frame keeps room for one, so wide pairs and telephoto frames taking turns in it
    // cause no allocation (at most one per slot for each larger size seen).
    std::vector<unsigned char> store_a, store_b;
    cv::Mat a, b;
  };
  std::vector<Item> items_;
  std::vector<Slot> slots_;
  MpscInbox<std::uint32_t> free_, ready_, free_slots_;
  std::atomic<bool> on_{false};
  std::atomic<bool> lossless_{false};
  std::atomic<bool> stopping_{false};
  std::atomic<int> producers_{0};
  std::atomic<std::uint64_t> messages_{0}, dropped_{0}, dropped_total_{0};
  std::unique_ptr<bag::Writer> writer_;  // the recorder thread's while it runs
  ThreadGroup* threads_ = nullptr;
  std::unique_ptr<ThreadGroup> own_threads_;
  Worker* worker_ = nullptr;  // the recorder thread while a recording runs (start()/stop() only)
  RecordTarget target_;       // start()/stop() only
  mutable saccade::Mutex mutex_;
  std::string error_ SACCADE_GUARDED_BY(mutex_);
  std::uint64_t bytes_ SACCADE_GUARDED_BY(mutex_) = 0;
  bool writing_ = false;  // recorder thread: the bag still takes messages
};

// record.dir: the daemon's own recordings, one per search. Removes the oldest *.bag files of dir
// (never keep) until they total at most max_bytes; the names removed.
std::vector<std::string> pruneRecordings(const std::string& dir, std::uint64_t max_bytes, const std::string& keep);

}  // namespace saccade::daemon
