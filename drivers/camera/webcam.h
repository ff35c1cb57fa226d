// A first step without a head (issue 17): drivers.camera: webcam runs the search on one V4L2
// camera (a USB webcam, say). The wide pair is that camera's frame twice (no stereo: every
// candidate is pointed at assuming search.default_distance_m, which does not matter here), and the
// "telephoto" is a virtual camera at the webcam's optical centre, with head.telephoto.hfov_deg,
// that a simulated PTU (drivers.ptu: sim) turns: its frame is the webcam frame warped to the view
// the virtual camera has at the PTU's pose. Saliency, sample evidence and SIFT verification run
// as on a head, on one view (drivers.base: none). docs/webcam.md. The wiring is daemon/devices
// (makeWebcam); these are the adapters and the geometry.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>

#include <opencv2/core.hpp>

#include "common/mutex.h"
#include "geometry/camera.h"
#include "geometry/pan_tilt.h"
#include "hal/head_model.h"
#include "hal/pose_slot.h"
#include "hal/tele_source.h"
#include "hal/wide_source.h"

namespace saccade::camera {

// The head: section's optics as the webcam uses them (head.wide.hfov_deg, head.wide.baseline_m,
// head.telephoto.hfov_deg).
struct WebcamOptics {
  double wide_hfov_deg = 90;
  double baseline_m = 0.12;
  double tele_hfov_deg = 12;
};

// The webcam's geometry, for the engine and the virtual telephoto alike: the wide camera from
// wide_hfov_deg at the webcam's size (baseline baseline_m, unused without a right camera), the
// PTU's axes through the left camera's optical centre, no offset, the virtual telephoto from
// tele_hfov_deg at the webcam's size.
struct WebcamGeometry {
  geometry::StereoRig rig;
  geometry::PanTiltKinematics kinematics;
};
WebcamGeometry webcamGeometry(const WebcamOptics& optics, cv::Size size);
// The same, for the head model (hal/head_model.h), at the size the webcam negotiated.
hal::HeadGeometry webcamHeadGeometry(const WebcamOptics& optics);

// Homography from virtual telephoto pixels to webcam pixels at PTU pose pt (a pure rotation:
// K_wide R_left^T R_tele(pt) K_tele^-1).
cv::Matx33d teleToWide(const WebcamGeometry& g, const geometry::PanTilt& pt);

// The webcam's latest frame, shared by the wide source (writer) and the virtual telephoto.
struct WebcamFrame {
  saccade::Mutex mutex;
  std::condition_variable fresh;
  cv::Mat bgr SACCADE_GUARDED_BY(mutex);
  std::int64_t stamp_ns SACCADE_GUARDED_BY(mutex) = 0;
  bool stopped SACCADE_GUARDED_BY(mutex) = false;
};

// The wide pair from one camera (camera: a hal::TeleSource over camera.left, e.g. makeV4L2Tele): left and right are its
// frame; each frame is also handed to shared.
std::unique_ptr<hal::WideSource> makeWebcamWide(std::unique_ptr<hal::TeleSource> camera, cv::Size size,
                                                std::shared_ptr<WebcamFrame> shared);
// The virtual telephoto: waits for a webcam frame newer than the last it used (up to the grab's
// timeout), and warps it to the view at the PTU pose in pose.
std::unique_ptr<hal::TeleSource> makeWebcamTele(WebcamGeometry geometry, std::shared_ptr<WebcamFrame> shared,
                                                const hal::PoseSlot& pose);

}  // namespace saccade::camera
