// deskewScan: a scan taken while the robot turns, beam by beam from a turning
// sensor, is put back where the sensor pointed at the stamp.
#include <gtest/gtest.h>

#include <cmath>

#include "fuzzy_slam/local_map_builder.h"
#include "fuzzy_slam/scan_deskew.h"
#include "synthetic_world.h"

using namespace fuzzy_slam;
using namespace fuzzy_slam::testing;

namespace {

const double kTurnRate = 60.0 * M_PI / 180;  // rad/s, a fast turn of the URG-04LX log

// A URG-04LX-like scan (beam k at (k - 341) * 0.1/1024 s from the stamp) of
// the office world by a laser `sensor_on_base` on a base turning on the spot.
Scan turningScan(const World& w, const Pose2D& base_at_stamp, const Pose2D& sensor_on_base) {
  LaserSpec spec;
  Scan s = makeScan(w, Pose2D(), spec);
  s.time_increment = 0.1 / 1024;
  s.stamp_beam = 341;
  s.sensor_pose = sensor_on_base;
  for (size_t k = 0; k < s.ranges.size(); ++k) {
    const double t = s.beamTime(k);
    const Pose2D laser = base_at_stamp.compose(Pose2D(0, 0, kTurnRate * t)).compose(sensor_on_base);
    const double r = w.cast(laser.x, laser.y, laser.theta + s.angle(k));
    s.ranges[k] = std::isfinite(r) && r < spec.range_max ? static_cast<float>(r) : 0.f;
  }
  return s;
}

// Mean distance, along the ray from the laser at the stamp, from the scan's
// points (placed at the stamp pose) to the world.
double wallDistance(const World& w, const Scan& s, const Pose2D& laser_at_stamp) {
  const ConfidenceModel model(sensorProfile("urg04lx"));
  const LocalMapBuilder b(model, LocalMapOptions());
  const std::vector<WeightedPoint> pts = b.hitPoints(s);
  EXPECT_GT(pts.size(), 300u);
  double sum = 0;
  for (const auto& wp : pts) {
    const Point2D q = laser_at_stamp.transform(wp.p);
    const double a = std::atan2(q.y - laser_at_stamp.y, q.x - laser_at_stamp.x);
    sum += std::abs(w.cast(laser_at_stamp.x, laser_at_stamp.y, a) -
                    std::hypot(q.x - laser_at_stamp.x, q.y - laser_at_stamp.y));
  }
  return sum / pts.size();
}

}  // namespace

TEST(ScanDeskew, UndoesTheTurnDuringTheSweep) {
  const World w = officeWorld();
  const Pose2D base_at_stamp(0.3, -0.2, 0.4), on_axis;
  Scan s = turningScan(w, base_at_stamp, on_axis);
  const double skewed = wallDistance(w, s, base_at_stamp);
  deskewScan(s, kTurnRate);
  const double fixed = wallDistance(w, s, base_at_stamp);
  std::printf("laser on the turn axis: %.4f m skewed, %.4f m deskewed\n", skewed, fixed);
  EXPECT_GT(skewed, 0.02);  // +-2 deg at the ends of the sweep: centimetres on the walls
  EXPECT_LT(fixed, 0.001);  // the turn is all there is: the points lie on the walls
  EXPECT_EQ(s.time_increment, 0.0);
  EXPECT_EQ(s.beamTime(0), 0.0);
}

TEST(ScanDeskew, LeavesOnlyTheLaserOffsetsSwingWhenMountedAhead) {
  // 0.145 m ahead of the turn axis the laser also moves sideways, by
  // 0.145 m * 60 deg/s * 33 ms = 5 mm at the ends of the sweep: that is left.
  const World w = officeWorld();
  const Pose2D base_at_stamp(0.3, -0.2, 0.4), ahead(0.145, 0.0, 0.0);
  Scan s = turningScan(w, base_at_stamp, ahead);
  const double skewed = wallDistance(w, s, base_at_stamp.compose(ahead));
  deskewScan(s, kTurnRate);
  const double fixed = wallDistance(w, s, base_at_stamp.compose(ahead));
  std::printf("laser 0.145 m ahead: %.4f m skewed, %.4f m deskewed\n", skewed, fixed);
  EXPECT_LT(fixed, 0.005);
  EXPECT_LT(fixed, 0.25 * skewed);
}

TEST(ScanDeskew, NoTurnOrNoSweepTimeChangesNothingButTheTiming) {
  const World w = officeWorld();
  Scan s = turningScan(w, Pose2D(), Pose2D());
  const Scan copy = s;
  deskewScan(s, 0.0);
  EXPECT_EQ(s.angle_min, copy.angle_min);
  EXPECT_EQ(s.angle_increment, copy.angle_increment);
  EXPECT_EQ(s.ranges, copy.ranges);
  Scan instant = copy;
  instant.time_increment = 0.0;
  deskewScan(instant, kTurnRate);  // every beam at the stamp: nothing to undo
  EXPECT_EQ(instant.angle_min, copy.angle_min);
  EXPECT_EQ(instant.angle_increment, copy.angle_increment);
}
