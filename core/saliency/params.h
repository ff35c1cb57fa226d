// The saliency engine's parameters (core/saliency/saliency.h), alone so that a configuration can
// hold them without the maps' headers. A plain value; thread-compatible.
#pragma once

namespace saccade::saliency {

struct SaliencyParams {
  int output_level = 4;         // pyramid level of the FMs, CMs and the saliency map (1/16 size)
  double gabor_wavelength = 4;  // pixels at each pyramid level
  double gabor_sigma = 1.5;     // Gaussian envelope, pixels
  int gabor_size = 5;           // kernel side, odd
  // The orientation CM: false, Itti's CM-O = N(sum_theta N(sum_k w FM_theta,k)); true, the paper's
  // eq. 1 read literally, CM-O = N(sum_theta,k w FM_theta,k), one N(.) over all 24 weighted maps, so
  // that weights across orientations (eq. 3 normalises them jointly) are not cancelled.
  bool joint_orientation = false;
};

}  // namespace saccade::saliency
