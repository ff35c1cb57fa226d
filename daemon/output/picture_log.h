// The pictures of a search written into search.output_dir as it runs (issue 16): one folder per
// search, `search-YYYYmmdd-HHMMSS[-N]`, with `fixation_NNNN.png` (the telephoto frame the
// verdict came from, with its verified outline) per fixation and `view_NNN_vK.png` (the wide
// overlay: bands, candidates, fixations and verdicts) each time a visit of view K ends, and when
// the search ends. Files go through writeFileAt (output_dir.h: beside the name, then renamed) with
// the daemon's own rights. A failed write is reported (never fatal) and the search goes on; a
// folder that cannot be made turns the pictures off for that search, reported once.
// Driven by the engine's notices on the controller thread: thread-bound to it. Drawing is done
// there (milliseconds); PNG encoding and writing (a 1280 x 960 frame takes 100-250 ms) on a
// thread of its own, `pictures`, started with the first picture, fed through a bounded queue
// (a picture that finds it full is dropped and reported); its failures are reported by the
// controller at the next notice.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "common/mutex.h"
#include "control/unique_fd.h"
#include "engine/faults.h"
#include "engine/search_engine.h"
#include "search/search.h"

namespace saccade::daemon {

class ThreadGroup;
class Worker;

class PictureLog {
 public:
  PictureLog() = default;
  ~PictureLog();  // writes what is queued (at most kMaxQueued pictures), then joins
  PictureLog(const PictureLog&) = delete;
  PictureLog& operator=(const PictureLog&) = delete;

  // Where the last telephoto frame is (copied under its mutex), fault injection's say on one file
  // write, and where a failed write is reported (device disk, kind snapshot_write or
  // snapshot_enospc, action continue).
  struct Hooks {
    saccade::Mutex* tele_mutex = nullptr;
    const cv::Mat* tele = nullptr;
    FaultReporter* reporter = nullptr;
    const EngineSink* sink = nullptr;
    std::function<bool()> inject;
  };

  // dir: search.output_dir; "" turns the pictures off (from the next search on).
  void attach(std::string dir, Hooks hooks) {
    dir_ = std::move(dir);
    hooks_ = std::move(hooks);
  }
  void setDir(std::string dir) { dir_ = std::move(dir); }
  // The group its `pictures` thread (threads.h) is started in, so that the supervisor watches it;
  // without one (the lockstep bench, tests) a group of its own. The group must outlive this.
  void useThreads(ThreadGroup& threads) { threads_ = &threads; }
  // A new search: its folder is made on its first picture.
  void begin();
  // The search ended (found, stopped or failed): no more pictures for it, and its folder's
  // descriptor is let go (the writer thread keeps its own for what is still queued), so that an
  // idle daemon holds nothing open under search.output_dir. folder() still names it.
  void end();
  // Every notice of the machine, with the last left wide image (empty: none yet).
  void notice(const search::Notice& n, const search::SearchMachine& machine, const cv::Mat& wide);

  // The current search's folder ("" before its first picture or when off).
  const std::string& folder() const { return folder_; }
  // The telephoto frame the last fixation's verdict came from (empty before the first).
  const cv::Mat& lastFixationFrame() const { return last_fixation_tele_; }

 private:
  bool open();
  void failed(const std::string& detail, bool injected);
  void write(const std::string& name, const cv::Mat& img);
  void drain();  // reports what the writer thread could not write
  void writerLoop(Worker& w);
  ThreadGroup& threads();

  struct Job {
    std::string folder, name;
    std::shared_ptr<UniqueFd> dir;  // the search's folder, alive while its jobs are
    cv::Mat image;
    bool inject = false;
  };
  static constexpr std::size_t kMaxQueued = 8;
  void viewEnded(const search::SearchMachine& machine, const cv::Mat& wide);

  Hooks hooks_;
  std::string dir_;
  std::string folder_;
  std::shared_ptr<UniqueFd> fd_;
  bool off_ = true;  // no search, no folder, or the folder could not be made
  bool opened_ = false;
  int visits_ = 0;
  int view_ = -1;                        // the view being visited
  const void* maps_at_visit_ = nullptr;  // the machine's maps when the visit began
  cv::Mat last_fixation_tele_;
  // The writer thread and what passes between it and the controller.
  saccade::Mutex mutex_;
  std::condition_variable wake_;
  std::deque<Job> jobs_ SACCADE_GUARDED_BY(mutex_);
  std::vector<std::pair<std::string, bool>> failures_ SACCADE_GUARDED_BY(mutex_);  // detail, injected
  bool stopping_ SACCADE_GUARDED_BY(mutex_) = false;
  ThreadGroup* threads_ = nullptr;
  std::unique_ptr<ThreadGroup> own_threads_;
  Worker* writer_ = nullptr;  // the pictures thread, from the first picture on
};

}  // namespace saccade::daemon
