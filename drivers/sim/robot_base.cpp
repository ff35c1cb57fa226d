#include "sim/robot_base.h"

#include <algorithm>
#include <cmath>

#include "common/angles.h"

namespace saccade::sim {
RobotBase::RobotBase(double rate_dps, double settle_s, double heading_deg)
    : rate_dps_(rate_dps > 0 ? rate_dps : 18),
      settle_s_(std::max(0.0, settle_s)),
      from_deg_(wrap360(heading_deg)),
      to_deg_(from_deg_) {}

double RobotBase::rotateTo(double heading_deg, double now_s, bool clockwise_only) {
  from_deg_ = headingAt(now_s);
  to_deg_ = wrap360(heading_deg);
  double delta = wrap360(to_deg_ - from_deg_);  // [0, 360): clockwise
  if (!clockwise_only && delta > 180) delta -= 360;
  delta_deg_ = delta;
  start_s_ = now_s;
  turn_end_s_ = now_s + std::abs(delta) / rate_dps_;
  arrive_s_ = delta == 0 ? now_s : turn_end_s_ + settle_s_;
  return arrive_s_;
}

double RobotBase::headingAt(double now_s) const {
  if (now_s >= turn_end_s_ || turn_end_s_ <= start_s_) return to_deg_;
  if (now_s <= start_s_) return from_deg_;
  return wrap360(from_deg_ + delta_deg_ * (now_s - start_s_) / (turn_end_s_ - start_s_));
}

bool RobotBase::moving(double now_s) const { return now_s < arrive_s_; }

}  // namespace saccade::sim
