// The recorder thread and its bounded queue (recorder.h).
#include "recording/recorder.h"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string_view>
#include <system_error>

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <spdlog/spdlog.h>

#include "recording/bag_io.h"
#include "runtime/threads.h"
#include "runtime/workers.h"

namespace saccade::daemon {

namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
constexpr int kRecorderNice = 10;  // threads.compute_nice is 5 by default

std::string errnoText(const std::string& what) { return what + ": " + std::strerror(errno); }

// The whole spool file into the client's descriptor, from offset 0, then cut there.
std::string copyInto(int from, int to) {
  if (::ftruncate(to, 0) != 0) return errnoText("truncating the client's file");
  off_t in = 0, out = 0;
  for (;;) {
    const ssize_t n = ::copy_file_range(from, &in, to, &out, 1 << 24, 0);
    if (n == 0) return "";
    if (n > 0) continue;
    if (errno == EINTR) continue;
    if (errno != EXDEV && errno != EINVAL && errno != ENOSYS && errno != EOPNOTSUPP)
      return errnoText("writing the client's file");
    break;  // another file system or kind: plain reads and writes from where it stopped
  }
  std::vector<char> buf(1 << 20);
  for (;;) {
    const ssize_t n = ::pread(from, buf.data(), buf.size(), in);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return errnoText("reading the spool file");
    if (n == 0) return "";
    in += n;
    for (ssize_t done = 0; done < n;) {
      const ssize_t w = ::pwrite(to, buf.data() + done, static_cast<std::size_t>(n - done), out);
      if (w < 0 && errno == EINTR) continue;
      if (w < 0) return errnoText("writing the client's file");
      done += w;
      out += w;
    }
  }
}

}  // namespace

Status makeSpool(const std::string& dir, RecordTarget& t) {
  const int fd = ::open(dir.c_str(), O_TMPFILE | O_RDWR | O_CLOEXEC, 0600);
  if (fd < 0) return fail(ErrorCode::IoError, errnoText("cannot make a spool file in " + dir));
  t.spool.reset(fd);
  t.path = "/proc/self/fd/" + std::to_string(fd);
  return Ok{};
}

std::string recordSpoolDir(const std::string& configured) {
  if (!configured.empty()) return configured;
  if (const char* s = std::getenv("STATE_DIRECTORY"); s && *s) {
    std::string first(s);
    return first.substr(0, first.find(':'));
  }
  if (const char* t = std::getenv("TMPDIR"); t && *t) return t;
  return "/tmp";
}

Status recordDescriptorProblem(int fd, const std::string& name) {
  struct stat st {};
  if (::fstat(fd, &st) != 0) return fail(ErrorCode::BadRequest, errnoText("record " + name + ": the descriptor"));
  if (!S_ISREG(st.st_mode)) return fail(ErrorCode::BadRequest, "record " + name + ": not a regular file");
  const int fl = ::fcntl(fd, F_GETFL);
  if (fl < 0) return fail(ErrorCode::BadRequest, errnoText("record " + name + ": the descriptor"));
  if ((fl & O_ACCMODE) != O_WRONLY && (fl & O_ACCMODE) != O_RDWR)
    return fail(ErrorCode::BadRequest, "record " + name + ": the descriptor is not open for writing");
  if (fl & O_APPEND)
    return fail(ErrorCode::BadRequest,
                "record " + name + ": the descriptor is open for appending (a bag is written whole)");
  return Ok{};
}

nlohmann::json RecordStats::toJson() const {
  return {{"active", active},     {"file", file},
          {"messages", messages}, {"bytes", bytes},
          {"dropped", dropped},   {"error", error.empty() ? nlohmann::json(nullptr) : nlohmann::json(error)}};
}

namespace {

// src copied into store (grown when too small, never shrunk), view made a header over it.
void copyInto(const cv::Mat& src, std::vector<unsigned char>& store, cv::Mat& view) {
  const std::size_t bytes = src.total() * src.elemSize();
  if (store.size() < bytes) store.resize(bytes);
  view = cv::Mat(src.size(), src.type(), store.data());
  src.copyTo(view);
}

}  // namespace

Recorder::Recorder(int image_slots, unsigned queue_depth)
    : image_slots_(image_slots),
      items_(queue_depth),
      slots_(static_cast<std::size_t>(image_slots)),
      free_(queue_depth),
      ready_(queue_depth),
      free_slots_(static_cast<unsigned>(image_slots)) {
  for (std::uint32_t i = 0; i < queue_depth; ++i) {
    std::uint32_t v = i;
    free_.push(std::move(v));
  }
  for (std::uint32_t i = 0; i < static_cast<std::uint32_t>(image_slots); ++i) {
    std::uint32_t v = i;
    free_slots_.push(std::move(v));
  }
}

Recorder::~Recorder() {
  if (worker_) stop();
}

ThreadGroup& Recorder::threads() {
  if (!threads_) {
    own_threads_ = std::make_unique<ThreadGroup>(ThreadGroup::Options{});
    threads_ = own_threads_.get();
  }
  return *threads_;
}

void Recorder::reserve(cv::Size wide, cv::Size tele) {
  if (on() || worker_) return;
  const auto bytes = [](cv::Size s) { return static_cast<std::size_t>(std::max(0, s.area())) * 3; };
  for (auto& s : slots_) {
    if (s.store_a.size() < std::max(bytes(wide), bytes(tele))) s.store_a.resize(std::max(bytes(wide), bytes(tele)));
    if (s.store_b.size() < bytes(wide)) s.store_b.resize(bytes(wide));
  }
}

std::string Recorder::start(RecordTarget target, bool lossless) {
  if (on() || worker_) return "a recording is running (" + target_.shown + ")";
  // Leftovers of a producer that raced the last stop() go back to the free list.
  for (std::uint32_t i = 0; ready_.pop(i, std::chrono::milliseconds(0));) release(i);
  auto writer = std::make_unique<bag::Writer>();
  if (auto e = writer->open(target.path, target.max_bytes); !e.empty())
    return "cannot create the recording " + target.shown + ": " + e;
  target_ = std::move(target);
  {
    MutexLock lock(mutex_);
    error_.clear();
    bytes_ = 0;
  }
  messages_ = 0;
  dropped_ = 0;
  writing_ = true;
  lossless_ = lossless;
  stopping_ = false;
  writer_ = std::move(writer);
  try {
    worker_ = &threads().start("recorder", threadSpec("recorder").priority, [this](Worker& w) { run(w); });
  } catch (const std::system_error& e) {  // no thread to be had (TasksMax, RLIMIT_NPROC)
    writer_.reset();
    return std::string("cannot start the recorder thread: ") + e.what();
  }
  on_.store(true, std::memory_order_release);
  spdlog::info("recording into {}", target_.shown);
  return "";
}

void Recorder::run(Worker& w) {
  // Below the pipeline's threads: the recorder takes what CPU they leave, and drops (counted)
  // when that is not enough, rather than delaying a frame of the search.
  if (::setpriority(PRIO_PROCESS, static_cast<id_t>(::gettid()), kRecorderNice) != 0)
    spdlog::debug("recorder: nice {} refused: {}", kRecorderNice, std::strerror(errno));
  // Until stop() (or the daemon's shutdown) and the queue is drained: the producers have left by
  // then, so what is queued is finite.
  while ((!stopping_.load(std::memory_order_acquire) && !w.stopping()) || ready_.sizeApprox() > 0) {
    w.beat();
    std::uint32_t i = 0;
    if (!ready_.pop(i, std::chrono::milliseconds(50))) continue;
    if (writing_) {
      const std::string e = write(items_[i]);
      if (!e.empty()) {
        MutexLock lock(mutex_);
        error_ = e;
        writing_ = false;
        spdlog::error("recording {}: {}; it stops writing, the search goes on", target_.shown, e);
      }
    } else {
      dropped_.fetch_add(1, std::memory_order_relaxed);
      dropped_total_.fetch_add(1, std::memory_order_relaxed);
    }
    release(i);
  }
}

RecordStats Recorder::stop() {
  RecordStats s = status();
  if (!worker_) return s;
  on_.store(false, std::memory_order_release);
  while (producers_.load(std::memory_order_acquire) > 0) std::this_thread::yield();
  stopping_.store(true, std::memory_order_release);
  threads().finish(*worker_);
  worker_ = nullptr;
  std::string err;
  if (writer_) {
    {
      MutexLock lock(mutex_);
      bytes_ = writer_->size();
    }
    err = writer_->close();
    writer_.reset();
  }
  if (err.empty() && target_.copy_to && target_.spool) err = copyInto(target_.spool.get(), target_.copy_to->get());
  if (!err.empty()) {
    MutexLock lock(mutex_);
    if (error_.empty()) error_ = err;
  }
  if (target_.spool) {
    struct stat st {};
    if (::fstat(target_.spool.get(), &st) == 0) {
      MutexLock lock(mutex_);
      bytes_ = static_cast<std::uint64_t>(st.st_size);
    }
  } else {
    std::error_code ec;
    const auto n = std::filesystem::file_size(target_.path, ec);
    MutexLock lock(mutex_);
    if (!ec) bytes_ = n;
  }
  s = status();
  s.active = false;
  spdlog::info("recording {} stopped: {} messages, {} bytes, {} dropped{}", s.file, s.messages, s.bytes, s.dropped,
               s.error.empty() ? "" : " (" + s.error + ")");
  target_ = RecordTarget{};
  return s;
}

RecordStats Recorder::status() const {
  RecordStats s;
  s.active = on();
  s.file = target_.shown;
  s.messages = messages_.load(std::memory_order_relaxed);
  s.dropped = dropped_.load(std::memory_order_relaxed);
  MutexLock lock(mutex_);
  s.error = error_;
  s.bytes = bytes_;
  return s;
}

bool Recorder::acquire(std::uint32_t& index, bool image) {
  producers_.fetch_add(1, std::memory_order_acq_rel);
  if (!on()) {
    producers_.fetch_sub(1, std::memory_order_acq_rel);
    return false;
  }
  const bool wait = lossless_.load(std::memory_order_relaxed);
  const auto patience = std::chrono::milliseconds(wait ? 10 : 0);
  std::uint32_t slot = 0;
  if (image) {
    while (!free_slots_.pop(slot, patience)) {
      if (!wait) {
        drop(false, 0);
        return false;
      }
    }
  }
  while (!free_.pop(index, patience)) {
    if (!wait) {
      drop(image, slot);
      return false;
    }
  }
  items_[index].slot = image ? static_cast<int>(slot) : -1;
  return true;
}

void Recorder::drop(bool image, std::uint32_t slot) {
  if (image) free_slots_.push(std::move(slot));
  dropped_.fetch_add(1, std::memory_order_relaxed);
  dropped_total_.fetch_add(1, std::memory_order_relaxed);
  producers_.fetch_sub(1, std::memory_order_acq_rel);
}

void Recorder::submit(std::uint32_t index) {
  // ready_ has room for every item, so this push cannot fail.
  ready_.push(std::move(index));
  producers_.fetch_sub(1, std::memory_order_acq_rel);
}

void Recorder::release(std::uint32_t index) {
  Item& it = items_[index];
  if (it.slot >= 0) {
    auto slot = static_cast<std::uint32_t>(it.slot);
    it.slot = -1;
    free_slots_.push(std::move(slot));
  }
  it.s.clear();
  it.bytes.clear();
  free_.push(std::move(index));
}

void Recorder::wide(const cv::Mat& left, const cv::Mat& right, double t, std::uint32_t seq, double heading_deg) {
  std::uint32_t i = 0;
  if (!acquire(i, true)) return;
  Item& it = items_[i];
  it.kind = Kind::Wide;
  it.t = t;
  it.seq = seq;
  it.v[0] = heading_deg;
  auto& s = slots_[static_cast<std::size_t>(it.slot)];
  copyInto(left, s.store_a, s.a);
  copyInto(right, s.store_b, s.b);
  submit(i);
}

void Recorder::tele(const cv::Mat& frame, double t, std::uint32_t move, double pan_deg, double tilt_deg) {
  std::uint32_t i = 0;
  if (!acquire(i, true)) return;
  Item& it = items_[i];
  it.kind = Kind::Tele;
  it.t = t;
  it.seq = move;
  it.v[0] = pan_deg;
  it.v[1] = tilt_deg;
  auto& s = slots_[static_cast<std::size_t>(it.slot)];
  copyInto(frame, s.store_a, s.a);
  submit(i);
}

void Recorder::panTilt(const char* topic, double t, std::uint32_t seq, double pan_deg, double tilt_deg, double pan_dps,
                       double tilt_dps) {
  std::uint32_t i = 0;
  if (!acquire(i, false)) return;
  Item& it = items_[i];
  it.kind = Kind::PanTilt;
  it.topic = topic;
  it.t = t;
  it.seq = seq;
  it.v[0] = pan_deg;
  it.v[1] = tilt_deg;
  it.v[2] = pan_dps;
  it.v[3] = tilt_dps;
  submit(i);
}

void Recorder::baseYaw(const char* topic, double t, std::uint32_t seq, double heading_deg) {
  std::uint32_t i = 0;
  if (!acquire(i, false)) return;
  Item& it = items_[i];
  it.kind = Kind::Yaw;
  it.topic = topic;
  it.t = t;
  it.seq = seq;
  it.v[0] = heading_deg;
  submit(i);
}

void Recorder::text(const char* topic, double t, std::string data) {
  std::uint32_t i = 0;
  if (!acquire(i, false)) return;
  Item& it = items_[i];
  it.kind = Kind::Text;
  it.topic = topic;
  it.t = t;
  it.s = std::move(data);
  submit(i);
}

void Recorder::compressed(const char* topic, double t, std::string format, std::vector<std::uint8_t> bytes) {
  std::uint32_t i = 0;
  if (!acquire(i, false)) return;
  Item& it = items_[i];
  it.kind = Kind::Compressed;
  it.topic = topic;
  it.t = t;
  it.s = std::move(format);
  it.bytes = std::move(bytes);
  submit(i);
}

// The bytes an item's messages carry (image data, strings; 64 a message for their headers and
// other fields) and how many messages it writes: what Writer::sizeBoundAfter needs.
std::pair<std::uint64_t, int> Recorder::payloadOf(const Item& it) const {
  auto bytes = [](const cv::Mat& m) { return static_cast<std::uint64_t>(m.total() * m.elemSize()); };
  switch (it.kind) {
    case Kind::Wide: {
      const Slot& s = slots_[static_cast<std::size_t>(it.slot)];
      return {bytes(s.a) + bytes(s.b) + 3 * 64, 3};
    }
    case Kind::Tele:
      return {bytes(slots_[static_cast<std::size_t>(it.slot)].a) + 2 * 64, 2};
    case Kind::Text:
    case Kind::Compressed:
      return {it.s.size() + it.bytes.size() + std::string_view(it.topic).size() + 64, 1};
    case Kind::PanTilt:
    case Kind::Yaw:
      break;
  }
  return {64, 1};
}

std::string Recorder::write(Item& it) {
  auto& w = *writer_;
  // The cap is checked before an item is written, against a bound of the closed file's size:
  // the bag never grows past it, and an item is in it whole or not at all.
  if (target_.max_bytes > 0) {
    const auto [payload, messages] = payloadOf(it);
    if (w.sizeBoundAfter(payload, messages) > target_.max_bytes)
      return "the recording reached its size cap of " + std::to_string(target_.max_bytes) + " bytes";
  }
  std::string e;
  std::uint64_t n = 1;
  auto img = [&](const char* topic, const cv::Mat& m, const char* frame) {
    return w.image(topic, it.t, it.seq, frame, m.cols, m.rows, m.channels(), m.data, m.step[0]);
  };
  switch (it.kind) {
    case Kind::Wide:
      e = img(topics::kWideLeft, slots_[static_cast<std::size_t>(it.slot)].a, "wide_left");
      if (e.empty()) e = img(topics::kWideRight, slots_[static_cast<std::size_t>(it.slot)].b, "wide_right");
      if (e.empty()) e = w.joints(topics::kWideJoints, it.t, it.seq, {"base_yaw"}, {it.v[0] * kDegToRad});
      n = 3;
      break;
    case Kind::Tele:
      e = img(topics::kTele, slots_[static_cast<std::size_t>(it.slot)].a, "tele");
      if (e.empty())
        e = w.joints(topics::kTeleJoints, it.t, it.seq, {"pan", "tilt"}, {it.v[0] * kDegToRad, it.v[1] * kDegToRad});
      n = 2;
      break;
    case Kind::PanTilt: {
      std::vector<double> vel;
      if (std::isfinite(it.v[2]) && std::isfinite(it.v[3])) vel = {it.v[2] * kDegToRad, it.v[3] * kDegToRad};
      e = w.joints(it.topic, it.t, it.seq, {"pan", "tilt"}, {it.v[0] * kDegToRad, it.v[1] * kDegToRad}, vel);
      break;
    }
    case Kind::Yaw:
      e = w.joints(it.topic, it.t, it.seq, {"base_yaw"}, {it.v[0] * kDegToRad});
      break;
    case Kind::Text:
      e = w.text(it.topic, it.t, it.s);
      break;
    case Kind::Compressed:
      e = w.compressed(it.topic, it.t, 0, "sample", it.s, it.bytes);
      break;
  }
  if (!e.empty()) return e;
  messages_.fetch_add(n, std::memory_order_relaxed);
  const std::uint64_t size = w.size();
  MutexLock lock(mutex_);
  bytes_ = size;
  return "";
}

std::vector<std::string> pruneRecordings(const std::string& dir, std::uint64_t max_bytes, const std::string& keep) {
  namespace fs = std::filesystem;
  struct Entry {
    fs::path path;
    fs::file_time_type mtime;
    std::uint64_t size;
  };
  std::vector<Entry> all;
  std::uint64_t total = 0;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (!e.is_regular_file(ec) || e.path().extension() != ".bag") continue;
    Entry x{e.path(), e.last_write_time(ec), e.file_size(ec)};
    if (ec) continue;
    total += x.size;
    all.push_back(std::move(x));
  }
  std::sort(all.begin(), all.end(), [](const Entry& a, const Entry& b) {
    return a.mtime != b.mtime ? a.mtime < b.mtime : a.path.filename() < b.path.filename();
  });
  std::vector<std::string> removed;
  for (const auto& x : all) {
    if (total <= max_bytes) break;
    if (x.path == fs::path(keep)) continue;
    if (fs::remove(x.path, ec)) {
      total -= x.size;
      removed.push_back(x.path.string());
    }
  }
  return removed;
}

}  // namespace saccade::daemon
