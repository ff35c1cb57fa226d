// What the search engine (engine.cpp) builds from the daemon configuration besides the core
// parameter structs the configuration already holds (config.h): the sample's verifier and
// locator, and the snapshot's pictures. Free functions of a Config; thread-safe.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core/mat.hpp>

#include "config/config.h"
#include "output/output_dir.h"
#include "search/search.h"
#include "verify/locator.h"
#include "verify/verifier.h"

namespace saccade::daemon {

// The sample-evidence locator for a search, or null when search.sample_evidence is off or the
// sample cannot be located (too few SIFT keypoints): then the search runs on saliency alone,
// which is logged as a warning.
std::shared_ptr<const verify::Locator> makeLocator(const Config& c, const cv::Mat& sample,
                                                   const std::string& sample_path);

// Everything a search needs from its sample image: the verifier's SIFT features and the
// locator's. Takes from tens of milliseconds to seconds (it grows with the image), so the
// controller runs it on a thread of its own and hands the result to SearchEngine::start().
struct PreparedSample {
  std::string path;
  std::string error;  // not empty: the sample cannot be used (it says why, naming the file)
  std::shared_ptr<verify::Verifier> verifier;
  std::shared_ptr<const verify::Locator> locator;  // null: the search runs on saliency alone
  int width = 0, height = 0;                       // the image the features came from (after
                                                   // verify.max_sample_side)
  double ms = 0;                                   // how long preparing it took
  // The file as read (what a recording keeps of the sample) and whether it was searched for by
  // its luminance.
  std::shared_ptr<const std::vector<unsigned char>> bytes;
  bool grey = false;
};
// Reads the sample once, downscales it to verify.max_sample_side and builds both from it. With
// fd (the descriptor a client passed), the file is read through it and sample_path only names it;
// without, the daemon opens sample_path itself.
// grey: the search is for the image's luminance (a scene's sample_grey), kept as 3 channels.
PreparedSample prepareSample(const Config& c, const std::string& sample_path, int fd = -1, bool grey = false);

// The pictures of a snapshot, by file name (pictures.h, snapshotPictures): the saliency map and
// the object map of the search (machine may be null), the last wide view with its overlay, the
// last telephoto frame, and the last fixation's outline over the frame its verdict came from
// (any image may be empty).
std::vector<std::pair<std::string, cv::Mat>> snapshotImages(const search::SearchMachine* machine, const cv::Mat& view,
                                                            const cv::Mat& tele, const cv::Mat& fixation_tele = {});
// Encodes each as PNG and writes it into dir (writeFileAt); files gets name -> the path as the
// client named it. inject() asks fault injection before each file; failed(name, error, injected)
// hears of each file that could not be written. "" (files empty: there was nothing to write) or
// what was not written.
std::string writeSnapshot(
    const OutputDir& dir, const std::vector<std::pair<std::string, cv::Mat>>& images, nlohmann::json& files,
    const std::function<bool()>& inject,
    const std::function<void(const std::string& name, const std::string& error, bool injected)>& failed);

}  // namespace saccade::daemon
