// The search state machine of the whole loop (DESIGN.md, steps 1-7): pure. It takes events (maps
// ready, PTU arrived and settled, verdict, base rotated, command, timeout, fault) and returns
// actions (request maps, move or stop the PTU, verify, rotate the base, notify). It owns no
// thread, clock or device, so the daemon and saccade-bench drive the very same code.
// Thread-bound: one owner calls handle(); the results are plain values.
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

#include "attention/params.h"
#include "attention/strategy.h"
#include "geometry/camera.h"
#include "geometry/pan_tilt.h"
#include "saliency/saliency.h"
#include "saliency/weights.h"
#include "search/coverage.h"
#include "search/params.h"

namespace saccade::search {

enum class State { Idle, Predicting, Saccading, Stabilising, Verifying, Adapting, Rotating, Paused, Done, Fault };
const char* toString(State s);

// ViewsExhausted: every pass over the views is done and the search was not asked to be complete
// (SearchParams::complete false). RoomCovered: the candidate passes and the coverage pass are done:
// every direction of every view was inside a telephoto frame (docs/model.md, "Complete search").
// BudgetSpent: the fixation budget ran out first. TimeBudget: the robot-time budget
// (SearchParams::max_time_s, on SearchStats::modeledTimeS) ran out first.
enum class EndReason { None, AllFound, ViewsExhausted, RoomCovered, BudgetSpent, TimeBudget, Stopped, Fault };
const char* toString(EndReason r);

// The passes over the views, in order (docs/model.md, "Search"): a pass a strategy does not use,
// or that has no view left to visit, is skipped.
enum class Pass { Evidence = 1, WeakEvidence, Cues, Candidates, Coverage };
const char* toString(Pass p);

// One search, as a client asks for it.
struct SearchRequest {
  int count = 1;  // M: targets to find
  attention::Strategy strategy = attention::kDefaultStrategy;
  std::vector<double> views{0, 90, 180, 270};  // robot headings, degrees, in order
  int max_fixations = -1;                      // -1: SearchParams::max_fixations
};

// ---- Events ----
struct Start {
  SearchRequest request;
};
struct MapsReady {
  // The saliency maps of the left wide image (computed with the weights of the RequestMaps).
  std::shared_ptr<saliency::SaliencyMaps> maps;
  cv::Mat left_grey, right_grey;  // rectified wide pair, CV_8UC1, for disparity matching
  double heading_deg = 0;
  double compute_ms = 0;  // measured, for the time model (saliency and evidence)
  // RequestMaps::evidence: verify::Locator's votes, CV_32F at the saliency map's size; empty when
  // not asked for or not available (the view is then searched on saliency alone).
  cv::Mat evidence;
  // The sample's appearance score (verify::Evidence::appearance, 0..1), same size; may be empty.
  cv::Mat appearance;
};
struct PtuArrived {
  geometry::PanTilt reached;
  double saccade_s = 0;
};
struct PtuSettled {
  double waited_s = 0;
};
struct VerdictReady {
  bool is_target = false;
  // Not the target, but a consistent geometry short of the threshold (verify::Verdict::near_miss):
  // quad holds that outline, and the search may give it a second look (SearchParams::second_look).
  bool near_miss = false;
  int inliers = 0;
  int attempts = 0;                   // SIFT runs made (n3 for this candidate)
  std::array<cv::Point2f, 4> quad{};  // outline in telephoto pixels (when is_target or near_miss)
  double compute_ms = 0;              // measured
};
struct BaseRotated {
  double heading_deg = 0;
  double rotate_s = 0;
};
struct Pause {};
struct Resume {};
struct Stop {};
enum class Device { Cameras, Ptu, Verifier, Base };
const char* toString(Device d);
struct Timeout {
  Device device = Device::Ptu;
};
struct Fault {
  Device device = Device::Ptu;
  std::string message;
  bool recoverable = false;
};

using Event = std::variant<Start, MapsReady, PtuArrived, PtuSettled, VerdictReady, BaseRotated, Pause, Resume, Stop,
                           Timeout, Fault>;

// ---- Actions ----
// Grab a stereo pair, compute its saliency maps with these weights and, when evidence is set, the
// sample evidence map (MapsReady::evidence).
struct RequestMaps {
  double heading_deg = 0;
  saliency::Weights weights;
  bool evidence = false;
};
struct MovePtu {
  geometry::PanTilt target;
  double stabilisation_s = 1.0;
};
struct StopPtu {};
struct Verify {
  int attempts = 10;
  std::optional<cv::Rect> hint;
  // The second look at a near miss (the telephoto re-centred on its outline): affine-simulated
  // verification (verify::Verifier::verifyAffine) of the hinted region.
  bool affine = false;
};  // on fresh telephoto frames
struct RotateBase {
  double heading_deg = 0;
};

struct Fixation {
  int number = 0;  // 1-based within the search
  int view = 0;    // index into the request's views
  double heading_deg = 0;
  Pass pass = Pass::Candidates;
  int band = -1;  // -1 for cue peaks and coverage tiles
  int rank = 0;   // candidate rank in its band (raster index of a coverage tile)
  geometry::PanTilt pan_tilt;
  geometry::AzEl direction;          // world direction fixated
  cv::Point2d wide_px;               // candidate point in the left wide image
  std::optional<double> distance_m;  // from stereo, when matched
  bool is_target = false;
  bool duplicate = false;  // verified, but the same target as an earlier detection
  int inliers = 0;
  int attempts = 0;
  std::array<cv::Point2f, 4> quad{};          // verified outline in telephoto pixels (when is_target)
  std::array<double, 3> cm_weights{1, 1, 1};  // w_CM-I, w_CM-C, w_CM-O when fixated
  // A near miss looked at again: the telephoto re-centred on its outline (pan_tilt is then the
  // second pose) and verified with affine simulation; first_inliers is the first look's count.
  bool second_look = false;
  int first_inliers = 0;
  cv::Point2f quadCentre() const { return (quad[0] + quad[1] + quad[2] + quad[3]) * 0.25f; }
};

struct Detection {
  int fixation = 0;          // Fixation::number
  geometry::AzEl direction;  // world direction of the target's centre
  double heading_deg = 0;
  geometry::PanTilt pan_tilt;
  int inliers = 0;
  std::array<cv::Point2f, 4> quad{};
};

// What the outside hears about (the daemon logs and streams these; the bench prints them).
struct Notice {
  enum class Kind { StateChanged, Fixation, Verdict, Detection, WeightsUpdated, ViewStarted, Done, Fault };
  Kind kind = Kind::StateChanged;
  State state = State::Idle;
  std::optional<Fixation> fixation;
  std::optional<Detection> detection;
  std::string message;
};
const char* toString(Notice::Kind k);

using Action = std::variant<RequestMaps, MovePtu, StopPtu, Verify, RotateBase, Notice>;

// Counters of one search; the time model of Tab. 2 is built from them.
struct SearchStats {
  int fixations = 0;  // n2: candidates fixated (tiles for B0T0K0)
  int found = 0;      // distinct verified targets
  int duplicates = 0;
  int saliency_full = 0;   // full saliency computations (one per view)
  int recombinations = 0;  // n1: re-combinations after weight updates
  int sift_runs = 0;       // sum of n3 over candidates
  int views_searched = 0;  // views begun and finished, over both passes
  int passes = 0;          // passes begun over the views: the lap, then the return and coverage (up to 3)
  int tiles = 0;           // fixations of the coverage pass
  int cue_fixations = 0;   // fixations of the cue pass
  int exemplars = 0;       // in-room exemplars taken from verified targets
  int rotations = 0;
  int returns = 0;        // view visits after the first lap (planned returns: deferred candidates, tiles)
  int second_looks = 0;   // near misses re-centred and verified again
  int tiles_planned = 0;  // the coverage plan's tiles (made once, when the coverage pass begins)
  int faults = 0;
  double compute_s = 0;    // measured computation (saliency + verification)
  double saccade_s = 0;    // PTU motion
  double stabilise_s = 0;  // stabilisation waits
  double rotate_s = 0;     // base rotations
  double modeledTimeS() const { return compute_s + saccade_s + stabilise_s + rotate_s; }
};

class SearchMachine {
 public:
  // params must be valid. rig and kinematics: the head's calibration.
  SearchMachine(SearchParams params, geometry::StereoRig rig, geometry::PanTiltKinematics kinematics);
  ~SearchMachine();
  SearchMachine(SearchMachine&&) noexcept;
  SearchMachine& operator=(SearchMachine&&) noexcept;

  std::vector<Action> handle(const Event& event);

  State state() const;
  EndReason endReason() const;
  const SearchStats& stats() const;
  const std::vector<Fixation>& fixations() const;
  const std::vector<Detection>& detections() const;
  const saliency::Weights& weights() const;
  const SearchRequest& request() const;
  const SearchParams& params() const;  // as constructed (the request's strategy aside)
  int view() const;                    // index of the current view
  // The current view's maps and object map (0..255, CV_32F) for snapshots; may be empty.
  std::shared_ptr<const saliency::SaliencyMaps> maps() const;
  cv::Mat objectMap() const;
  std::string lastFault() const;
  // What the telephoto has seen so far (directions covered, for reports and tests).
  const CoverageMap& coverage() const;
  // Per view: the share of its tile cells the telephoto has seen whole (0..1), for the result's
  // report of what was covered and what was not.
  std::vector<double> coveredShares() const;
  // The coverage plan's tiles not fixated (yet), over all views.
  int tilesLeft() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace saccade::search
