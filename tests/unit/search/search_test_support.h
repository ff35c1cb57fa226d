// Helpers shared by the SearchMachine tests (test_search*.cpp): hand-made events, a harness that
// drives the machine through a fixation, and the scenes' squares and sample evidence.
#pragma once

#include <cmath>
#include <memory>
#include <variant>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "search/search.h"

namespace saccade::search::test_support {

template <typename T>
inline const T* find(const std::vector<Action>& actions) {
  for (const auto& a : actions) {
    if (const T* p = std::get_if<T>(&a)) return p;
  }
  return nullptr;
}

inline int count(const std::vector<Action>& actions, Notice::Kind kind) {
  int n = 0;
  for (const auto& a : actions) {
    if (const auto* p = std::get_if<Notice>(&a); p && p->kind == kind) ++n;
  }
  return n;
}

// A view with five bright squares of decreasing contrast on a dark background: five candidates.
inline MapsReady makeMaps(double heading, int variant = 0) {
  cv::Mat img(480, 640, CV_8UC3, cv::Scalar(30, 30, 30));
  const cv::Scalar colours[] = {{0, 0, 255}, {0, 255, 0}, {255, 0, 0}, {0, 200, 200}, {180, 180, 180}};
  for (int i = 0; i < 5; ++i) {
    const cv::Point c(80 + i * 120, 120 + ((i + variant) % 3) * 110);
    cv::rectangle(img, cv::Rect(c - cv::Point(24, 24), cv::Size(48, 48)), colours[i] * (1.0 - 0.12 * i), cv::FILLED);
  }
  saliency::SaliencyEngine engine;
  MapsReady m;
  m.maps = std::make_shared<saliency::SaliencyMaps>();
  EXPECT_TRUE(engine.compute(img, saliency::Weights{}, *m.maps));
  cv::cvtColor(img, m.left_grey, cv::COLOR_BGR2GRAY);
  m.right_grey = m.left_grey.clone();
  m.heading_deg = heading;
  m.compute_ms = 1.0;
  return m;
}

inline VerdictReady miss() {
  VerdictReady v;
  v.attempts = 10;
  v.compute_ms = 5;
  return v;
}

inline VerdictReady hit() {
  VerdictReady v;
  v.is_target = true;
  v.inliers = 80;
  v.attempts = 1;
  v.compute_ms = 5;
  // A target filling the middle of the telephoto frame.
  v.quad = {cv::Point2f(340, 240), cv::Point2f(940, 240), cv::Point2f(940, 720), cv::Point2f(340, 720)};
  return v;
}

// The candidate passes alone (complete = false); the coverage pass has tests of its own below.
inline SearchParams params() {
  SearchParams p;
  p.stabilisation_s = 1.0;
  p.verify_attempts = 10;
  p.complete = false;
  return p;
}

struct Harness {
  SearchMachine m{params(), geometry::StereoRig{}, geometry::PanTiltKinematics{}};
  std::vector<Action> last;
  std::vector<Action> send(const Event& e) {
    last = m.handle(e);
    return last;
  }
  // Start and get through the first rotation and maps: the machine is then saccading.
  void startTo(SearchRequest r, int variant = 0) {
    auto a = send(Start{r});
    ASSERT_EQ(m.state(), State::Rotating);
    const auto* rot = find<RotateBase>(a);
    ASSERT_NE(rot, nullptr);
    EXPECT_DOUBLE_EQ(rot->heading_deg, r.views[0]);
    a = send(BaseRotated{r.views[0], 0});
    ASSERT_EQ(m.state(), State::Predicting);
    ASSERT_NE(find<RequestMaps>(a), nullptr);
    send(makeMaps(r.views[0], variant));
  }
  // From Saccading, complete one fixation with the given verdict.
  std::vector<Action> fixate(const VerdictReady& v) {
    EXPECT_EQ(m.state(), State::Saccading);
    const auto* move = find<MovePtu>(last);
    EXPECT_NE(move, nullptr);
    send(PtuArrived{move ? move->target : geometry::PanTilt{}, 0.3});
    EXPECT_EQ(m.state(), State::Stabilising);
    auto a = send(PtuSettled{1.0});
    EXPECT_EQ(m.state(), State::Verifying);
    const auto* ver = find<Verify>(a);
    EXPECT_NE(ver, nullptr);
    if (ver) {
      // A candidate's attempts (sec. 4.1), or a coverage tile's.
      EXPECT_TRUE(ver->attempts == m.params().verify_attempts || ver->attempts == m.params().coverage.verify_attempts)
          << ver->attempts;
    }
    return send(v);
  }
};

inline SearchRequest request(int count, attention::Strategy s = attention::Strategy::B1T1K1,
                             std::vector<double> views = {0, 90, 180, 270}) {
  SearchRequest r;
  r.count = count;
  r.strategy = s;
  r.views = std::move(views);
  return r;
}

// ---- Sample evidence (SearchParams::sample_evidence, docs/model.md) ----

// Square i of makeMaps(variant) in wide pixels.
inline cv::Point squareCentre(int i, int variant = 0) { return {80 + i * 120, 120 + ((i + variant) % 3) * 110}; }

// makeMaps with votes around the given squares (strongest first: 12, 9, 6 votes...).
inline MapsReady withEvidence(MapsReady m, std::vector<int> squares, int variant = 0) {
  m.evidence = cv::Mat::zeros(m.maps->saliency.size(), CV_32F);
  float votes = 12;
  for (int i : squares) {
    const cv::Point c = squareCentre(i, variant);
    const cv::Point cell(static_cast<int>(c.x / m.maps->scaleX()), static_cast<int>(c.y / m.maps->scaleY()));
    m.evidence(cv::Rect(cell - cv::Point(1, 1), cv::Size(3, 3)) & cv::Rect({0, 0}, m.evidence.size())).setTo(votes);
    votes -= 3;
  }
  return m;
}

inline bool near(cv::Point2d px, cv::Point c, double tol) { return std::hypot(px.x - c.x, px.y - c.y) < tol; }

// ---- Complete search, appearance cues and in-room exemplars (issue 14) ----

// Sends BaseRotated and the maps when the machine asks for a rotation; returns false otherwise.
inline bool turnAndSend(Harness& h, const MapsReady& m) {
  if (h.m.state() != State::Rotating) return false;
  const auto* rot = find<RotateBase>(h.last);
  if (!rot) return false;
  const double heading = rot->heading_deg;  // h.last is replaced by the next send
  h.send(BaseRotated{heading, 5});
  if (h.m.state() != State::Predicting) return true;
  MapsReady copy = m;
  copy.heading_deg = heading;
  h.send(copy);
  return true;
}

}  // namespace saccade::search::test_support
