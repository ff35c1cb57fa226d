// The simulated robot base: turns the head between view headings at a constant angular rate
// (the paper's T4: 20 s for 4 x 90 degrees = 18 deg/s) plus an optional settle time.
// Thread-compatible; time in seconds from any monotonic origin.
#pragma once

namespace saccade::sim {

class RobotBase {
 public:
  explicit RobotBase(double rate_dps = 18, double settle_s = 0, double heading_deg = 0);
  // Starts turning to heading_deg (the short way round unless `clockwise_only`) at now_s;
  // returns when it will be there (settled).
  double rotateTo(double heading_deg, double now_s, bool clockwise_only = false);
  double headingAt(double now_s) const;  // degrees, in [0, 360)
  bool moving(double now_s) const;       // turning or settling
  double arrivalTime() const { return arrive_s_; }
  double targetHeading() const { return to_deg_; }
  double rateDps() const { return rate_dps_; }

 private:
  double rate_dps_, settle_s_;
  double from_deg_, to_deg_, delta_deg_ = 0;
  double start_s_ = 0, turn_end_s_ = 0, arrive_s_ = 0;
};

}  // namespace saccade::sim
