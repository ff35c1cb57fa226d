// The pictures of a search written into search.output_dir as it runs (issue 16): one folder per
// search, `search-YYYYmmdd-HHMMSS[-N]`, with `fixation_NNNN.png` (the telephoto frame the
// verdict came from, with its verified outline) per fixation and `view_NNN_vK.png` (the wide
// overlay: bands, candidates, fixations and verdicts) each time a visit of view K ends, and when
// the search ends. Files go through writeFileAt (output_dir.h: beside the name, then renamed) with
// the daemon's own rights. A failed write is reported (never fatal) and the search goes on; a
// folder that cannot be made turns the pictures off for that search, reported once.
// Driven by the engine's notices on the controller thread: thread-bound to it.
#pragma once

#include <cstdint>
#include <functional>
#include <mutex>
#include <string>

#include <opencv2/core.hpp>

#include "faults.h"
#include "search/search.h"
#include "search_engine.h"
#include "unique_fd.h"

namespace saccade::daemon {

class PictureLog {
 public:
  // Where the last telephoto frame is (copied under its mutex), fault injection's say on one file
  // write, and where a failed write is reported (device disk, kind snapshot_write or
  // snapshot_enospc, action continue).
  struct Hooks {
    std::mutex* tele_mutex = nullptr;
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
  // A new search: its folder is made on its first picture.
  void begin();
  // Every notice of the machine, with the last left wide image (empty: none yet).
  void notice(const search::Notice& n, const search::SearchMachine& machine, const cv::Mat& wide);

  // The current search's folder ("" before its first picture or when off), and how many files
  // went into it.
  const std::string& folder() const { return folder_; }
  int written() const { return written_; }

 private:
  bool open();
  void failed(const std::string& detail, bool injected);
  void write(const std::string& name, const cv::Mat& img);
  void viewEnded(const search::SearchMachine& machine, const cv::Mat& wide);

  Hooks hooks_;
  std::string dir_;
  std::string folder_;
  UniqueFd fd_;
  bool off_ = true;  // no search, no folder, or the folder could not be made
  bool opened_ = false;
  int written_ = 0;
  int visits_ = 0;
  int view_ = -1;                        // the view being visited
  const void* maps_at_visit_ = nullptr;  // the machine's maps when the visit began
};

}  // namespace saccade::daemon
