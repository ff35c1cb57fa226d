// A pure, time-driven model of the pan-tilt unit's dynamics: per-axis trapezoidal (or triangular)
// velocity profiles with synchronised arrival, limits, and a damped ringing after each stop.
// Thread-compatible: no clock, no thread, no device; time is seconds from any monotonic origin and
// must not go backwards between calls. Concurrent const calls are safe; guard mutation externally.
#pragma once

#include <utility>
#include <vector>

namespace saccade::sim {

struct PtuLimits {
  double pan_min_deg = -170, pan_max_deg = 170;
  double tilt_min_deg = -45, tilt_max_deg = 60;
  double max_velocity_dps = 180;  // per axis
  double max_accel_dps2 = 900;    // per axis, acceleration and deceleration
};

// After each stop an axis rings as a damped sinusoid
//   offset(t) = A exp(-damping (t - t_stop)) sin(2 pi f (t - t_stop)),
// A = amplitude_deg_per_dps * (the axis' speed when its final deceleration began).
struct PtuRinging {
  double amplitude_deg_per_dps = 0.004;
  double frequency_hz = 6;
  double damping_per_s = 5;
  double settled_deg = 0.002;  // `ringing` is reported while the envelope exceeds this
};

struct PtuSample {
  double pan_deg, tilt_deg;                    // pose including the ringing
  double pan_velocity_dps, tilt_velocity_dps;  // d/dt of the pose (profile + ringing velocity)
  bool moving;                                 // the motion profile has not finished
  bool ringing;                                // the ringing envelope exceeds settled_deg
};

class PtuModel {
 public:
  explicit PtuModel(PtuLimits limits = {}, PtuRinging ringing = {});

  // Commands a new target (clamped to the limits), starting from the state at now_s (a command
  // during motion continues smoothly from the current velocity); returns the clamped target.
  std::pair<double, double> commandTarget(double pan_deg, double tilt_deg, double now_s);
  // Decelerates each axis to rest as fast as allowed; the rest point becomes the target.
  void stop(double now_s);
  // Pose including the damped ringing after a stop.
  PtuSample at(double now_s) const;
  // The motion profile has finished (the ringing may continue).
  bool targetReached(double now_s) const;
  // When the current profile ends (its start if it has no motion).
  double arrivalTime() const;
  const PtuLimits& limits() const;
  const PtuRinging& ringing() const { return ringing_; }
  std::pair<double, double> target() const { return {pan_.target(), tilt_.target()}; }
  // When the ringing envelope of both axes falls below settled_deg (arrivalTime() if none).
  double settledTime() const;
  // Puts the head at rest at a pose (clamped) at time now_s, with no ringing: for initialisation.
  void reset(double pan_deg, double tilt_deg, double now_s);

 private:
  // One constant-acceleration piece of an axis profile.
  struct Segment {
    double t0, duration, p0, v0, a;
  };
  struct Ring {
    double t0, amplitude_deg;
  };
  class Axis {
   public:
    void reset(double p, double t);
    double target() const { return target_; }
    // State of the motion profile (without ringing) at t.
    void profile(double t, double& p, double& v) const;
    // Plans from the state at t to `target` (at rest) under the given velocity limit.
    void plan(double t, double target, double vmax, double amax);
    double endTime() const { return end_; }
    double peakDecelSpeed() const { return decel_speed_; }
    // Duration of the plan from the state at t to target under vmax, without committing it.
    double planDuration(double t, double target, double vmax, double amax) const;
    std::vector<Ring> rings;

   private:
    static std::vector<Segment> build(double t, double p, double v, double target, double vmax,
                                      double amax, double* decel_speed);
    std::vector<Segment> segs_;
    double target_ = 0, end_ = 0, decel_speed_ = 0;
    double rest_p_ = 0;
  };
  void planBoth(double pan, double tilt, double now_s, bool shortest);
  static void ringAt(const Axis& axis, const PtuRinging& r, double t, double& off, double& vel,
                     double& envelope);

  PtuLimits limits_;
  PtuRinging ringing_;
  Axis pan_, tilt_;
  double start_ = 0;
};

}  // namespace saccade::sim
