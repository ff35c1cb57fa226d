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
  bool ringing;                                // the summed ringing envelope exceeds settled_deg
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
  struct Segment {  // one constant-acceleration piece of an axis profile
    double t0, duration, p0, v0, a;
  };
  struct Ring {  // one damped ringing, started when a profile ended
    double t0, amplitude_deg;
  };
  class Axis {
   public:
    void reset(double p, double t);
    // Profile state (without ringing) at t.
    void profile(double t, double& p, double& v) const;
    // Replaces the profile by one from the state at t to `target` (at rest) under vmax; a
    // previous profile that already ended leaves its ringing behind.
    void plan(double t, double target, double vmax, const PtuRinging& r, double amax);
    double duration(double t, double target, double vmax, double amax) const;
    // Ringing offset, velocity and envelope at t (all rings, including the current profile's).
    void ring(double t, const PtuRinging& r, double& off, double& vel, double& envelope) const;
    double settledTime(const PtuRinging& r) const;
    double target() const { return target_; }
    double endTime() const { return end_; }

   private:
    std::vector<Segment> segs_;
    std::vector<Ring> rings_;
    double rest_p_ = 0, target_ = 0, end_ = 0;
    double final_speed_ = 0;  // signed speed when the final deceleration began
  };
  void planBoth(double pan, double tilt, double now_s);

  PtuLimits limits_;
  PtuRinging ringing_;
  Axis pan_, tilt_;
};

}  // namespace saccade::sim
