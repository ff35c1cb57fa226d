#include "engine/engine_params.h"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstddef>
#include <filesystem>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include "output/pictures.h"
#include "saliency/weights.h"
#include "verify/image_decode.h"

namespace saccade::daemon {

std::shared_ptr<const verify::Locator> makeLocator(const Config& c, const cv::Mat& sample,
                                                   const std::string& sample_path) {
  if (!c.search.params.sample_evidence) return nullptr;
  auto made = verify::Locator::create(sample, verify::LocatorParams{});
  if (!made) {
    spdlog::warn("sample {}: no sample evidence ({}); the search runs on saliency alone", sample_path, made.error());
    return nullptr;
  }
  return std::make_shared<const verify::Locator>(std::move(made).value());
}

namespace {

constexpr off_t kMaxSampleBytes = off_t{256} << 20;

// The sample's bytes, read so that no file can block or flood the reader (issue 18): the open does
// not wait (O_NONBLOCK: a FIFO without a writer, a device), only a regular file of at most
// kMaxSampleBytes is read, from offset 0 whatever the descriptor's position. "" when read, else
// why not, in words that do not tell a missing file from one the daemon may not open.
std::string readSampleFd(int fd, std::vector<uchar>& bytes) {
  // A descriptor opened O_PATH or write-only cannot be read (issue 27): say so, not "no image".
  const int flags = ::fcntl(fd, F_GETFL);
  if (flags >= 0 && (flags & O_PATH) != 0) return "the descriptor is not open for reading (O_PATH)";
  if (flags >= 0 && (flags & O_ACCMODE) == O_WRONLY) return "the descriptor is not open for reading (write-only)";
  struct stat st {};
  if (::fstat(fd, &st) != 0) return "cannot read it as an image";
  if (!S_ISREG(st.st_mode)) return "not a regular file";
  if (st.st_size > kMaxSampleBytes) return "larger than 256 MiB";
  bytes.resize(static_cast<std::size_t>(st.st_size));
  std::size_t got = 0;
  while (got < bytes.size()) {
    const ssize_t n = ::pread(fd, bytes.data() + got, bytes.size() - got, static_cast<off_t>(got));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    got += static_cast<std::size_t>(n);
  }
  bytes.resize(got);
  return "";
}

std::string readSampleFile(const std::string& path, std::vector<uchar>& bytes) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) return "cannot read it as an image";
  std::string err = readSampleFd(fd, bytes);
  ::close(fd);
  return err;
}

}  // namespace

PreparedSample prepareSample(const Config& c, const std::string& sample_path, int fd, bool grey) {
  const auto t0 = std::chrono::steady_clock::now();
  PreparedSample p;
  p.path = sample_path;
  std::vector<uchar> bytes;
  if (std::string err = fd >= 0 ? readSampleFd(fd, bytes) : readSampleFile(sample_path, bytes); !err.empty()) {
    p.error = "sample " + sample_path + ": " + err;
    return p;
  }
  // From memory, an allowed format only, its header's pixels checked before it is decoded (issue 27).
  auto decoded = verify::decodeImage(bytes, c.verify.max_sample_pixels);
  if (!decoded) {
    p.error = "sample " + sample_path + ": cannot read it as an image: " + decoded.error();
    return p;
  }
  cv::Mat img = std::move(decoded).value();
  p.bytes = std::make_shared<const std::vector<uchar>>(std::move(bytes));
  p.grey = grey;
  if (grey) {
    cv::Mat g;
    cv::cvtColor(img, g, cv::COLOR_BGR2GRAY);
    cv::cvtColor(g, img, cv::COLOR_GRAY2BGR);
  }
  // The verifier looks at frames of at most 640 px (the second look); sample features finer than
  // that never match, and SIFT time grows with the pixels (9 s for 3072 x 2304 here).
  const int side = std::max(img.cols, img.rows);
  if (c.verify.max_sample_side > 0 && side > c.verify.max_sample_side) {
    const double f = static_cast<double>(c.verify.max_sample_side) / side;
    cv::Mat small;
    cv::resize(img, small, cv::Size(), f, f, cv::INTER_AREA);
    spdlog::info("sample {}: {} x {} downscaled to {} x {} (verify.max_sample_side)", sample_path, img.cols, img.rows,
                 small.cols, small.rows);
    img = small;
  }
  p.width = img.cols;
  p.height = img.rows;
  auto made = verify::Verifier::create(img, c.verify.params);
  if (!made) {
    p.error = "sample " + sample_path + ": " + made.error();
  } else {
    p.verifier = std::make_shared<verify::Verifier>(std::move(made).value());
    // The second look's simulated views of the sample, made here rather than on the first near
    // miss, where they would cost a fixation's worth of compute.
    if (c.search.params.second_look && c.verify.params.affine_look) p.verifier->prepareAffine();
    p.locator = makeLocator(c, img, sample_path);
  }
  p.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return p;
}

std::vector<std::pair<std::string, cv::Mat>> snapshotImages(const search::SearchMachine* machine, const cv::Mat& view,
                                                            const cv::Mat& tele, const cv::Mat& fixation_tele) {
  return pictures::snapshotPictures(machine, machine ? machine->params().attention : attention::AttentionParams{}, view,
                                    tele, fixation_tele);
}

std::string writeSnapshot(
    const OutputDir& dir, const std::vector<std::pair<std::string, cv::Mat>>& images, nlohmann::json& files,
    const std::function<bool()>& inject,
    const std::function<void(const std::string& name, const std::string& error, bool injected)>& failed) {
  std::string problems;
  for (const auto& [name, img] : images) {
    if (!dir.only.empty() && std::find(dir.only.begin(), dir.only.end(), name) == dir.only.end()) continue;
    std::vector<unsigned char> png;
    std::string err;
    bool injected = false;
    try {
      if (!cv::imencode(".png", img, png)) err = "PNG encoding failed";
    } catch (const cv::Exception& e) {
      err = std::string("PNG encoding failed: ") + e.what();
    }
    if (err.empty()) {
      injected = inject && inject();
      err = writeFileAt(dir, name, png, injected);
    }
    if (err.empty()) {
      files[name] = (std::filesystem::path(dir.shown) / name).string();
      continue;
    }
    problems += (problems.empty() ? "" : "; ") + name + ": " + err;
    if (failed) failed(name, err, injected);
  }
  if (!problems.empty()) return "snapshot incomplete: " + problems;
  return "";  // files empty: nothing to write yet (the controller says so)
}

}  // namespace saccade::daemon
