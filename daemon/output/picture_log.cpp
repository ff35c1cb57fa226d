// Pictures of a search in search.output_dir.
#include "output/picture_log.h"

#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <memory>
#include <system_error>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <spdlog/spdlog.h>

#include "output/output_dir.h"
#include "output/pictures.h"
#include "runtime/threads.h"
#include "runtime/workers.h"

namespace saccade::daemon {

PictureLog::~PictureLog() {
  {
    MutexLock lock(mutex_);
    stopping_ = true;  // the queued pictures (at most kMaxQueued) are still written
  }
  wake_.notify_all();
  if (writer_) threads().finish(*writer_);
}

ThreadGroup& PictureLog::threads() {
  if (!threads_) {
    own_threads_ = std::make_unique<ThreadGroup>(ThreadGroup::Options{});
    threads_ = own_threads_.get();
  }
  return *threads_;
}

void PictureLog::begin() {
  drain();
  last_fixation_tele_.release();
  fd_.reset();
  folder_.clear();
  opened_ = false;
  off_ = dir_.empty();
  visits_ = 0;
  view_ = -1;
  maps_at_visit_ = nullptr;
}

void PictureLog::end() {
  drain();
  off_ = true;
  fd_.reset();
}

void PictureLog::failed(const std::string& detail, bool injected) {
  if (hooks_.reporter && hooks_.sink)
    hooks_.reporter->report(*hooks_.sink, {"disk", injected ? "snapshot_enospc" : "snapshot_write",
                                           detail + "; the search goes on", "continue"});
}

// The search's own folder under the output folder, made on the first picture.
bool PictureLog::open() {
  if (off_) return false;
  if (opened_) return true;
  char stamp[32];
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  ::gmtime_r(&now, &tm);
  std::strftime(stamp, sizeof(stamp), "%Y%m%d-%H%M%S", &tm);
  std::string name = std::string("search-") + stamp;
  std::error_code ec;
  for (int i = 2; std::filesystem::exists(std::filesystem::path(dir_) / name, ec) && i < 1000; ++i)
    name = std::string("search-") + stamp + "-" + std::to_string(i);
  const std::string path = (std::filesystem::path(dir_) / name).string();
  auto fd = std::make_shared<UniqueFd>();
  if (Status opened = openOwnDir(path, *fd); !opened) {
    off_ = true;
    failed("search.output_dir: " + opened.error().message + "; no pictures for this search", false);
    return false;
  }
  fd_ = std::move(fd);
  folder_ = path;
  opened_ = true;
  return true;
}

// Queued for the writer thread; a full queue (a disk slower than the search) drops the picture.
void PictureLog::write(const std::string& name, const cv::Mat& img) {
  if (img.empty() || !open()) return;
  Job job{folder_, name, fd_, img, hooks_.inject && hooks_.inject()};
  {
    MutexLock lock(mutex_);
    if (jobs_.size() >= kMaxQueued) {
      failures_.emplace_back("cannot write " + (std::filesystem::path(folder_) / name).string() +
                                 ": the pictures queue is full (the disk is slower than the search); dropped",
                             false);
    } else {
      jobs_.push_back(std::move(job));
    }
    if (!writer_) {
      try {
        writer_ = &threads().start("pictures", threadSpec("pictures").priority, [this](Worker& w) { writerLoop(w); });
      } catch (const std::system_error& e) {  // no thread to be had (TasksMax, RLIMIT_NPROC)
        jobs_.clear();
        failures_.emplace_back(std::string("cannot start the pictures thread: ") + e.what() + "; picture dropped",
                               false);
      }
    }
  }
  wake_.notify_one();
  drain();
}

void PictureLog::drain() {
  std::vector<std::pair<std::string, bool>> failures;
  {
    MutexLock lock(mutex_);
    failures.swap(failures_);
  }
  for (const auto& [detail, injected] : failures) failed(detail, injected);
}

void PictureLog::writerLoop(Worker& w) {
  for (;;) {
    w.beat();
    Job job;
    {
      // Woken for a picture, or every 100 ms for its heartbeat (taken outside the lock: a
      // heartbeat the debug knob hangs must not hold the controller's writes); what is queued is
      // still written at the end (at most kMaxQueued pictures).
      MutexLock lock(mutex_);
      if (!stopping_ && !w.stopping() && jobs_.empty()) wake_.wait_for(lock.native(), std::chrono::milliseconds(100));
      if (jobs_.empty() && !stopping_ && !w.stopping()) continue;
      if (jobs_.empty()) return;  // stopping
      job = std::move(jobs_.front());
      jobs_.pop_front();
    }
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<unsigned char> png;
    std::string err;
    try {
      if (!cv::imencode(".png", job.image, png, {cv::IMWRITE_PNG_COMPRESSION, 1})) err = "PNG encoding failed";
    } catch (const cv::Exception& e) {
      err = std::string("PNG encoding failed: ") + e.what();
    }
    if (err.empty())
      err = writeFileAt(OutputDir{job.dir->get(), job.folder, Peer::self(), {}}, job.name, png, job.inject);
    if (!err.empty()) {
      MutexLock lock(mutex_);
      failures_.emplace_back("cannot write " + (std::filesystem::path(job.folder) / job.name).string() + ": " + err,
                             job.inject);
      continue;
    }
    spdlog::debug("picture {}/{}: {} bytes in {:.1f} ms", job.folder, job.name, png.size(),
                  std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
}

// The wide overlay of the visit that ends, if maps came during it (B0T0K0's tiles have none).
void PictureLog::viewEnded(const search::SearchMachine& machine, const cv::Mat& wide) {
  if (view_ < 0) return;
  const auto maps = machine.maps();
  if (!maps || maps.get() == maps_at_visit_ || wide.empty()) return;
  const cv::Mat om = machine.objectMap();
  const auto& params = machine.params().attention;
  const cv::Mat overlay = pictures::wideOverlay(wide, om, params.bands, pictures::candidatesOf(om, wide.size(), params),
                                                pictures::fixationsOfView(machine.fixations(), view_));
  char name[48];
  std::snprintf(name, sizeof(name), "view_%03d_v%d.png", visits_, view_ + 1);
  write(name, overlay);
}

void PictureLog::notice(const search::Notice& n, const search::SearchMachine& machine, const cv::Mat& wide) {
  drain();
  using K = search::Notice::Kind;
  if (n.kind == K::Fixation && n.fixation && hooks_.tele && hooks_.tele_mutex) {
    // The frame the verdict came from (the verifier takes no other before the next Verify), kept
    // for the outline of snapshots and `view` whether or not search.output_dir is set.
    MutexLock lock(*hooks_.tele_mutex);
    last_fixation_tele_ = hooks_.tele->clone();
  }
  if (off_) return;
  switch (n.kind) {
    case K::ViewStarted: {
      viewEnded(machine, wide);
      ++visits_;
      view_ = machine.view();
      const auto maps = machine.maps();
      maps_at_visit_ = maps.get();
      return;
    }
    case K::Fixation: {
      if (!n.fixation) return;
      char name[32];
      std::snprintf(name, sizeof(name), "fixation_%04d.png", n.fixation->number);
      write(name, pictures::telephotoOutline(last_fixation_tele_, *n.fixation));
      return;
    }
    case K::Done:
    case K::Fault:
      viewEnded(machine, wide);
      view_ = -1;
      return;
    default:
      return;
  }
}

}  // namespace saccade::daemon
