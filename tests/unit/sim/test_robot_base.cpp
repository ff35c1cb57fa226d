#include <gtest/gtest.h>

#include "sim/robot_base.h"

namespace saccade::sim {
namespace {

TEST(RobotBase, TurnsAtTheConfiguredRate) {
  RobotBase base(18, 0.5);  // the paper: 4 x 90 deg in 20 s
  EXPECT_NEAR(base.rotateTo(90, 100), 105.5, 1e-9);
  EXPECT_NEAR(base.headingAt(102.5), 45, 1e-9);
  EXPECT_TRUE(base.moving(105.2));  // settling
  EXPECT_FALSE(base.moving(105.5));
  EXPECT_NEAR(base.headingAt(200), 90, 1e-9);
}

TEST(RobotBase, ShortestWayUnlessClockwiseOnly) {
  RobotBase base;
  base.rotateTo(270, 0);  // -90: 5 s
  EXPECT_NEAR(base.arrivalTime(), 5, 1e-9);
  EXPECT_NEAR(base.headingAt(2.5), 315, 1e-9);
  RobotBase cw;
  cw.rotateTo(270, 0, true);
  EXPECT_NEAR(cw.arrivalTime(), 15, 1e-9);
  EXPECT_NEAR(cw.headingAt(7.5), 135, 1e-9);
  // Four 90 deg turns take the paper's 20 s.
  RobotBase tour;
  double t = 0;
  for (double h : {90.0, 180.0, 270.0, 0.0}) t = tour.rotateTo(h, t);
  EXPECT_NEAR(t, 20, 1e-9);
}

}  // namespace
}  // namespace saccade::sim
