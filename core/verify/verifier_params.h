// The verifier's parameters (core/verify/verifier.h), alone so that a configuration can hold them
// without OpenCV's headers. A plain value; thread-compatible.
#pragma once

#include <string>

#include "common/error.h"

namespace saccade::verify {

struct VerifierParams {
  int min_inliers = 15;            // RANSAC inliers needed to call it the target
  int max_attempts = 10;           // frames per candidate (sec. 4.1 of the paper uses up to 10)
  double ratio = 0.75;             // Lowe's ratio test: best / second-best descriptor distance
  double ransac_reproj_px = 3.0;   // RANSAC inlier distance, in pixels of the analysed image
  int work_long_side = 320;        // frame (or hinted crop) is downscaled to this long side
  double hint_margin = 0.25;       // a region hint grows by this fraction on each side
  int max_frame_features = 1500;   // strongest SIFT features kept per frame (0: all)
  int max_sample_features = 1500;  // strongest SIFT features kept from the sample (0: all)
  int min_sample_features = 30;    // fewer in the sample: refused when the verifier is built
  int octave_layers = 3;           // SIFT layers per octave
  bool exact_matching = true;      // brute-force L2 (exact, deterministic), else FLANN KD-tree
  int flann_checks = 32;           // KD-tree leaves visited per query (exact_matching = false)
  bool refine_homography = true;   // re-locate inliers at full frame resolution (verified only)
  int refine_max_points = 80;      // inliers used by the refinement
  bool stretch_contrast = true;    // stretch the analysed image's 1..99 % grey range to 0..255
  double min_scale = 0.05;         // plausible target scale in the frame vs the sample (linear)
  double max_scale = 20.0;
  double max_aspect_change = 4.0;  // quad side ratios vs the sample's, either way
  // A second, closer look at a promising negative: a sane homography with at least
  // second_look_min_inliers (but fewer than min_inliers) inliers is verified again on the region
  // its outline covers, at second_look_long_side. A small target (a fifth of the frame) has too
  // few features at work_long_side; this costs time only on such frames. 0 switches it off.
  int second_look_min_inliers = 6;
  int second_look_long_side = 640;
  // Near miss and the affine look (issue 26): a verdict short of min_inliers whose homography is
  // sane (kTooFewInliers) with at least near_miss_min_inliers inliers and an outline centred in
  // the frame is a near miss (Verdict::near_miss); the search then looks again with
  // Verifier::verifyAffine(): plain SIFT of the region at affine_long_side against the sample's
  // features under simulated tilts (cv::AffineFeature over SIFT on the sample, at most
  // affine_sample_side, tilts sqrt(2)^1..affine_max_tilt_index, rolls 72/t degrees apart, the
  // affine_view_features strongest features of each view).
  int near_miss_min_inliers = 5;    // 0: never a near miss
  bool affine_look = true;          // false: verifyAffine() answers no target at once
  int affine_min_inliers = 20;      // inliers the affine look needs to call it the target
  int affine_long_side = 640;       // the region is downscaled to this long side
  int affine_sample_side = 512;     // the sample's long side for its simulated views
  int affine_max_tilt_index = 3;    // simulated tilts sqrt(2)^k, k = 1..this (3: up to 2.83, 69 deg)
  int affine_view_features = 500;   // strongest SIFT features kept per simulated view of the sample
  double affine_min_spread = 0.10;  // inliers' convex hull / sample area (sample pixels), at least

  // verifyAttempts: stop after a frame with fewer ratio-test matches than this, a clear negative
  // (attempts follow the stabilisation wait, so the next frame differs only by sensor noise);
  // 0 tries every attempt, as the paper does.
  int early_negative_matches = 0;

  // Ok, else invalid_argument: "verify.<field>: <why>".
  Status validate() const;
};

}  // namespace saccade::verify
