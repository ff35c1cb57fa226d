#include "sim/ptu_model.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace saccade::sim {
namespace {

struct Built {
  std::vector<double> dur, a;  // pieces, relative to the start state
  double final_speed = 0;      // signed
};

// Minimum-time profile from (v0) over displacement d to rest, |v| <= vmax, |a| <= amax:
// if the axis cannot stop before the target (or moves away from it), it first stops, then moves
// rest-to-rest; otherwise it accelerates (or decelerates) to the peak speed, cruises, decelerates.
void build(double d, double v0, double vmax, double amax, Built& out) {
  const double s = (d > 0 || (d == 0 && v0 < 0)) ? 1.0 : -1.0;
  const double dn = s * d, vn = s * v0;
  auto push = [&](double duration, double acc) {
    if (duration > 1e-12) {
      out.dur.push_back(duration);
      out.a.push_back(s * acc);
    }
  };
  if (std::abs(dn) < 1e-12 && std::abs(vn) < 1e-12) return;
  if (vn < 0 || vn * vn / (2 * amax) > dn + 1e-9) {
    const double t_stop = std::abs(vn) / amax;
    push(t_stop, vn > 0 ? -amax : amax);
    const double moved = 0.5 * vn * t_stop;
    build(s * (dn - moved), 0.0, vmax, amax, out);
    return;
  }
  const double vp = vn <= vmax ? std::min(vmax, std::sqrt(amax * dn + 0.5 * vn * vn)) : vmax;
  const double t1 = std::abs(vp - vn) / amax;
  const double d1 = 0.5 * (vn + vp) * t1;
  const double t3 = vp / amax;
  const double d3 = 0.5 * vp * t3;
  const double d2 = std::max(0.0, dn - d1 - d3);
  push(t1, vp >= vn ? amax : -amax);
  push(vp > 0 ? d2 / vp : 0.0, 0.0);
  push(t3, -amax);
  out.final_speed = s * vp;
}

}  // namespace

// ---------------------------------------------------------------- Axis

void PtuModel::Axis::reset(double p, double t) {
  segs_.clear();
  rings_.clear();
  rest_p_ = target_ = p;
  end_ = t;
  final_speed_ = 0;
}

void PtuModel::Axis::profile(double t, double& p, double& v) const {
  if (segs_.empty() || t >= end_) {
    p = rest_p_;
    v = 0;
    return;
  }
  if (t <= segs_.front().t0) {
    p = segs_.front().p0;
    v = segs_.front().v0;
    return;
  }
  for (const Segment& sg : segs_) {
    if (t < sg.t0 + sg.duration) {
      const double dt = t - sg.t0;
      p = sg.p0 + sg.v0 * dt + 0.5 * sg.a * dt * dt;
      v = sg.v0 + sg.a * dt;
      return;
    }
  }
  p = rest_p_;
  v = 0;
}

double PtuModel::Axis::duration(double t, double target, double vmax, double amax) const {
  double p, v;
  profile(t, p, v);
  Built b;
  build(target - p, v, vmax, amax, b);
  double sum = 0;
  for (double d : b.dur) sum += d;
  return sum;
}

void PtuModel::Axis::plan(double t, double target, double vmax, const PtuRinging& r, double amax) {
  double p, v;
  profile(t, p, v);
  // A profile that already ended has started ringing: keep that ring, it decays on its own.
  if (!segs_.empty() && end_ <= t && final_speed_ != 0)
    rings_.push_back({end_, r.amplitude_deg_per_dps * final_speed_});
  std::erase_if(rings_, [&](const Ring& g) {
    return std::abs(g.amplitude_deg) * std::exp(-r.damping_per_s * (t - g.t0)) < 1e-7;
  });
  Built b;
  build(target - p, v, vmax, amax, b);
  segs_.clear();
  double t0 = t, p0 = p, v0 = v;
  for (std::size_t i = 0; i < b.dur.size(); ++i) {
    segs_.push_back({t0, b.dur[i], p0, v0, b.a[i]});
    p0 += v0 * b.dur[i] + 0.5 * b.a[i] * b.dur[i] * b.dur[i];
    v0 += b.a[i] * b.dur[i];
    t0 += b.dur[i];
  }
  // The pieces are built to land exactly; rest at the target to avoid accumulated rounding.
  rest_p_ = segs_.empty() ? p : target;
  target_ = target;
  end_ = t0;
  final_speed_ = segs_.empty() ? 0 : b.final_speed;
}

void PtuModel::Axis::ring(double t, const PtuRinging& r, double& off, double& vel,
                          double& envelope) const {
  off = vel = envelope = 0;
  const double w = 2 * std::numbers::pi * r.frequency_hz;
  auto add = [&](double t0, double amp) {
    if (t < t0 || amp == 0) return;
    const double dt = t - t0;
    const double e = amp * std::exp(-r.damping_per_s * dt);
    off += e * std::sin(w * dt);
    vel += e * (w * std::cos(w * dt) - r.damping_per_s * std::sin(w * dt));
    envelope += std::abs(e);
  };
  for (const Ring& g : rings_) add(g.t0, g.amplitude_deg);
  if (!segs_.empty()) add(end_, r.amplitude_deg_per_dps * final_speed_);
}

double PtuModel::Axis::settledTime(const PtuRinging& r) const {
  // The summed envelope is below settled_deg once each of n rings is below settled_deg / n.
  std::vector<Ring> all = rings_;
  if (!segs_.empty() && final_speed_ != 0) all.push_back({end_, r.amplitude_deg_per_dps * final_speed_});
  double t = end_;
  const double share = r.settled_deg / std::max<std::size_t>(1, all.size());
  for (const Ring& g : all) {
    const double a = std::abs(g.amplitude_deg);
    if (a > share && r.damping_per_s > 0) t = std::max(t, g.t0 + std::log(a / share) / r.damping_per_s);
  }
  return t;
}

// ---------------------------------------------------------------- PtuModel

PtuModel::PtuModel(PtuLimits limits, PtuRinging ringing) : limits_(limits), ringing_(ringing) {
  reset(0, 0, 0);
}

void PtuModel::reset(double pan_deg, double tilt_deg, double now_s) {
  pan_.reset(std::clamp(pan_deg, limits_.pan_min_deg, limits_.pan_max_deg), now_s);
  tilt_.reset(std::clamp(tilt_deg, limits_.tilt_min_deg, limits_.tilt_max_deg), now_s);
}

std::pair<double, double> PtuModel::commandTarget(double pan_deg, double tilt_deg, double now_s) {
  // NaN would poison the profile: treat it as "stay where you are on that axis".
  if (std::isnan(pan_deg)) pan_deg = pan_.target();
  if (std::isnan(tilt_deg)) tilt_deg = tilt_.target();
  const double pan = std::clamp(pan_deg, limits_.pan_min_deg, limits_.pan_max_deg);
  const double tilt = std::clamp(tilt_deg, limits_.tilt_min_deg, limits_.tilt_max_deg);
  planBoth(pan, tilt, now_s);
  return {pan, tilt};
}

void PtuModel::planBoth(double pan, double tilt, double now_s) {
  const double vmax = limits_.max_velocity_dps, amax = limits_.max_accel_dps2;
  const double tp = pan_.duration(now_s, pan, vmax, amax);
  const double tt = tilt_.duration(now_s, tilt, vmax, amax);
  // Synchronised arrival: the faster axis gets the lower velocity limit that makes it take as
  // long as the slower one (duration falls monotonically with the limit; bisection).
  auto synced = [&](Axis& axis, double target, double t_goal) {
    double lo = 0, hi = vmax;
    for (int i = 0; i < 60; ++i) {
      const double mid = 0.5 * (lo + hi);
      if (mid <= 0) break;
      if (axis.duration(now_s, target, mid, amax) > t_goal) lo = mid;
      else hi = mid;
    }
    return hi;
  };
  double vp = vmax, vt = vmax;
  if (tp < tt && tp > 0) vp = synced(pan_, pan, tt);
  else if (tt < tp && tt > 0) vt = synced(tilt_, tilt, tp);
  pan_.plan(now_s, pan, vp, ringing_, amax);
  tilt_.plan(now_s, tilt, vt, ringing_, amax);
}

void PtuModel::stop(double now_s) {
  const double amax = limits_.max_accel_dps2;
  for (Axis* axis : {&pan_, &tilt_}) {
    double p, v;
    axis->profile(now_s, p, v);
    axis->plan(now_s, p + v * std::abs(v) / (2 * amax), limits_.max_velocity_dps, ringing_, amax);
  }
}

PtuSample PtuModel::at(double now_s) const {
  PtuSample s{};
  double p, v, off, vel, env_p, env_t;
  pan_.profile(now_s, p, v);
  pan_.ring(now_s, ringing_, off, vel, env_p);
  s.pan_deg = p + off;
  s.pan_velocity_dps = v + vel;
  tilt_.profile(now_s, p, v);
  tilt_.ring(now_s, ringing_, off, vel, env_t);
  s.tilt_deg = p + off;
  s.tilt_velocity_dps = v + vel;
  s.moving = now_s < arrivalTime();
  s.ringing = std::max(env_p, env_t) > ringing_.settled_deg;
  return s;
}

bool PtuModel::targetReached(double now_s) const { return now_s >= arrivalTime(); }
double PtuModel::arrivalTime() const { return std::max(pan_.endTime(), tilt_.endTime()); }
double PtuModel::settledTime() const {
  return std::max(pan_.settledTime(ringing_), tilt_.settledTime(ringing_));
}
const PtuLimits& PtuModel::limits() const { return limits_; }

}  // namespace saccade::sim
