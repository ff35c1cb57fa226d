// What a search tells its watchers: the machine's notices as watch events and journal lines
// (state, fixation, detection, verdict, weights, view, done, fault), the detections for status,
// and, where the world is simulated, each fixation judged against its ground truth. Controller
// thread only.
#pragma once

#include <set>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/search_engine.h"
#include "search/search.h"

namespace saccade::sim {
class World;
}

namespace saccade::daemon {

// A fixation and, where the world is simulated, what its telephoto frame held: the target under a
// verified outline's centre, else the target on the axis or mostly in frame (-1: none), and the
// distractor on the axis (-1: none).
struct JudgedFixation {
  search::Fixation fixation;
  int truth_target = -1;
  int truth_distractor = -1;
};

class SearchLog {
 public:
  explicit SearchLog(const sim::World* truth) : truth_(truth) {}
  // A new search with this request (sample, count, strategy, views).
  void begin(nlohmann::json request);
  void notice(const search::Notice& n, const search::SearchMachine& machine, const EngineSink& sink);

  const nlohmann::json& request() const { return request_; }
  const nlohmann::json& detections() const { return detections_; }
  int foundTrue() const { return static_cast<int>(found_truth_.size()); }
  int falsePositives() const { return false_positives_; }
  const std::vector<JudgedFixation>& fixations() const { return fixations_; }
  // The robot time of a search split as Tab. 2 does (turn, saccade, stabilise, compute, total),
  // and what the telephoto covered: per view the share seen whole, the coverage plan's tiles
  // (planned, fixated, left). Both go into status and the journal's `done` line.
  static nlohmann::json timeSplit(const search::SearchMachine& machine);
  static nlohmann::json coverageReport(const search::SearchMachine& machine);

 private:
  void fixation(const search::Fixation& f, const EngineSink& sink);

  const sim::World* truth_;  // null: real cameras, no ground truth
  nlohmann::json request_;
  nlohmann::json detections_ = nlohmann::json::array();
  std::set<int> found_truth_;
  int false_positives_ = 0;
  std::vector<JudgedFixation> fixations_;
};

}  // namespace saccade::daemon
