// msg_conversion: the ternary OccupancyGrid and the fuzzy layers from a known
// FuzzyGrid (values, unknown cells, geometry), poses, covariance and paths.
#include <gtest/gtest.h>

#include <cmath>

#include <tf2/LinearMath/Quaternion.h>
#include <tf2/LinearMath/Transform.h>

#include "fuzzy_slam/ros/msg_conversion.h"
#include "fuzzy_slam/ros/sensor_bridge.h"

using namespace fuzzy_slam;
using namespace fuzzy_slam::ros_layer;

namespace {

LocalFuzzyMap oneCell(int ix, int iy, float occ, float spc, double res, uint16_t hits = 0,
                      uint16_t passes = 0) {
  LocalFuzzyMap m;
  m.reset(res);
  m.unite(ix, iy, occ, spc);
  m.at(ix, iy).hits = hits;
  m.at(ix, iy).passes = passes;
  return m;
}

int8_t cellOf(const nav_msgs::OccupancyGrid& g, int ix, int iy) {
  // Index from the message's own geometry, as a consumer would do it.
  const double res = g.info.resolution;
  const int cx = static_cast<int>(std::floor(((ix + 0.5) * res - g.info.origin.position.x) / res));
  const int cy = static_cast<int>(std::floor(((iy + 0.5) * res - g.info.origin.position.y) / res));
  return g.data[static_cast<size_t>(cy) * g.info.width + cx];
}

// A grid with: a strong obstacle at (-3, 2) (5 hits, 1 pass), free space at
// (4, -1) (6 passes), a weak obstacle at (0, 0) (1 hit, 1 pass: undecided)
// and a cell beyond it (1, 0) with one hit but no fuzzy evidence (a reading
// too far for eq. 4); everything else unseen.
FuzzyGrid exampleGrid() {
  FuzzyGrid g(0.1, 0.3);
  g.integrate(oneCell(-3, 2, 0.9f, 0.f, 0.1, 5, 1));
  g.integrate(oneCell(4, -1, 0.f, 0.95f, 0.1, 0, 6));
  g.integrate(oneCell(0, 0, 0.4f, 0.f, 0.1, 1, 1));
  g.integrate(oneCell(1, 0, 0.f, 0.f, 0.1, 1, 0));
  return g;
}

}  // namespace

TEST(MsgConversion, TernaryMapFollowsTheOccupancyRule) {
  const FuzzyGrid g = exampleGrid();
  const ros::Time stamp(12.5);
  const nav_msgs::OccupancyGrid m =
      toOccupancyGrid(io::occupancyFrom(g, OccupancyRule()), "map", stamp);
  EXPECT_EQ(m.header.frame_id, "map");
  EXPECT_EQ(m.header.stamp, stamp);
  EXPECT_FLOAT_EQ(m.info.resolution, 0.1f);
  int min_ix, min_iy, max_ix, max_iy;
  ASSERT_TRUE(g.readingBounds(min_ix, min_iy, max_ix, max_iy));
  EXPECT_EQ(m.info.width, static_cast<uint32_t>(max_ix - min_ix + 1));
  EXPECT_EQ(m.info.height, static_cast<uint32_t>(max_iy - min_iy + 1));
  ASSERT_EQ(m.data.size(), static_cast<size_t>(m.info.width) * m.info.height);
  // Origin: the lower-left corner of the window's first cell.
  EXPECT_NEAR(m.info.origin.position.x, min_ix * 0.1, 1e-9);
  EXPECT_NEAR(m.info.origin.position.y, min_iy * 0.1, 1e-9);
  EXPECT_DOUBLE_EQ(m.info.origin.orientation.w, 1.0);

  EXPECT_EQ(cellOf(m, -3, 2), 100);          // p = 5 / 6
  EXPECT_EQ(cellOf(m, 4, -1), 0);            // p = 0
  EXPECT_EQ(cellOf(m, 0, 0), kUnknownCell);  // p = 0.5: undecided
  EXPECT_EQ(cellOf(m, 1, 0), 100);           // a hit without fuzzy evidence
  EXPECT_EQ(cellOf(m, 1, 1), kUnknownCell);  // unseen
  // Only the three decided cells are not unknown.
  int decided = 0;
  for (int8_t v : m.data) decided += v != kUnknownCell;
  EXPECT_EQ(decided, 3);
}

TEST(MsgConversion, FuzzyLayersScaleTo0To100AndUnseenIsUnknown) {
  const FuzzyGrid g = exampleGrid();
  const auto occ = toFuzzyLayerGrid(g, Layer::Occupied, "map", ros::Time(1));
  const auto spc = toFuzzyLayerGrid(g, Layer::Space, "map", ros::Time(1));
  const auto comb = toFuzzyLayerGrid(g, Layer::Combined, "map", ros::Time(1));
  EXPECT_EQ(cellOf(occ, -3, 2), 90);
  EXPECT_EQ(cellOf(occ, 0, 0), 40);
  EXPECT_EQ(cellOf(spc, 4, -1), 95);
  EXPECT_EQ(cellOf(spc, -3, 2), 0);
  EXPECT_EQ(cellOf(comb, 4, -1), 5);  // eq. 7: min(max(.3, 0), 1 - .95)
  EXPECT_EQ(cellOf(comb, 0, 0), 40);  // max(.3, .4)
  EXPECT_EQ(cellOf(occ, 1, 1), kUnknownCell);
  EXPECT_EQ(occ.info.width, comb.info.width);
  EXPECT_EQ(occ.info.origin.position.x, comb.info.origin.position.x);
}

TEST(MsgConversion, FuzzyCellClampsAndRounds) {
  EXPECT_EQ(fuzzyCell(0.f, true), 0);
  EXPECT_EQ(fuzzyCell(1.f, true), 100);
  EXPECT_EQ(fuzzyCell(1.7f, true), 100);
  EXPECT_EQ(fuzzyCell(-0.2f, true), 0);
  EXPECT_EQ(fuzzyCell(0.506f, true), 51);
  EXPECT_EQ(fuzzyCell(0.494f, true), 49);
  EXPECT_EQ(fuzzyCell(NAN, true), kUnknownCell);
  EXPECT_EQ(fuzzyCell(0.5f, false), kUnknownCell);
}

TEST(MsgConversion, EmptyGridGivesAnEmptyMessage) {
  const FuzzyGrid g(0.05);
  const auto m = toOccupancyGrid(io::occupancyFrom(g, OccupancyRule()), "map", ros::Time(1));
  EXPECT_EQ(m.info.width, 0u);
  EXPECT_EQ(m.info.height, 0u);
  EXPECT_TRUE(m.data.empty());
  const auto f = toFuzzyLayerGrid(g, Layer::Space, "map", ros::Time(1));
  EXPECT_TRUE(f.data.empty());
  EXPECT_FLOAT_EQ(f.info.resolution, 0.05f);
}

TEST(MsgConversion, PoseAndTransformRoundTrip) {
  for (double yaw : {0.0, 0.3, -2.9, M_PI - 1e-6, 1.5}) {
    const Pose2D p(1.25, -3.5, yaw);
    const geometry_msgs::Pose m = toPoseMsg(p);
    EXPECT_NEAR(m.orientation.x * m.orientation.x + m.orientation.y * m.orientation.y +
                    m.orientation.z * m.orientation.z + m.orientation.w * m.orientation.w,
                1.0, 1e-12);
    EXPECT_NEAR(yawOf(m.orientation), yaw, 1e-9);
    const Pose2D back = fromTransformMsg(toTransformMsg(p));
    EXPECT_NEAR(back.x, 1.25, 1e-12);
    EXPECT_NEAR(back.y, -3.5, 1e-12);
    EXPECT_NEAR(normalizeAngleDiff(back.theta - yaw), 0.0, 1e-9);
  }
  const auto t = toTransformStamped(Pose2D(1, 2, 0.5), "map", "odom", ros::Time(3));
  EXPECT_EQ(t.header.frame_id, "map");
  EXPECT_EQ(t.child_frame_id, "odom");
  EXPECT_EQ(t.header.stamp, ros::Time(3));
  EXPECT_DOUBLE_EQ(t.transform.translation.x, 1.0);
}

TEST(MsgConversion, YawOfARolledQuaternionIsTheHeading) {
  // A laser mounted upside down (roll = pi) and turned by 0.4 rad.
  geometry_msgs::Quaternion q;
  const double yaw = 0.4;
  // q = q_yaw * q_roll(pi)
  q.x = std::cos(yaw / 2);
  q.y = std::sin(yaw / 2);
  q.z = 0.0;
  q.w = 0.0;
  EXPECT_NEAR(yawOf(q), yaw, 1e-9);
}

TEST(MsgConversion, CovarianceGoesToXYYaw) {
  const double cov[9] = {0.01,  0.002, 0.003,  //
                         0.002, 0.02,  0.004,  //
                         0.003, 0.004, 0.05};
  const auto m = toPoseWithCovariance(Pose2D(1, 2, 0.1), cov, "map", ros::Time(2));
  const auto& c = m.pose.covariance;
  EXPECT_DOUBLE_EQ(c[0 * 6 + 0], 0.01);
  EXPECT_DOUBLE_EQ(c[1 * 6 + 1], 0.02);
  EXPECT_DOUBLE_EQ(c[5 * 6 + 5], 0.05);
  EXPECT_DOUBLE_EQ(c[0 * 6 + 1], 0.002);
  EXPECT_DOUBLE_EQ(c[1 * 6 + 0], 0.002);
  EXPECT_DOUBLE_EQ(c[0 * 6 + 5], 0.003);
  EXPECT_DOUBLE_EQ(c[5 * 6 + 1], 0.004);
  // z, roll, pitch: tiny positive variance, no coupling.
  for (int k = 2; k <= 4; ++k) EXPECT_GT(c[k * 6 + k], 0.0);
  EXPECT_DOUBLE_EQ(c[2 * 6 + 0], 0.0);
  EXPECT_EQ(m.header.frame_id, "map");
}

TEST(MsgConversion, PathKeepsOrderAndStamps) {
  std::vector<TrajectoryEntry> traj = {{10.0, Pose2D(), Pose2D(0, 0, 0), 0.5},
                                       {10.5, Pose2D(), Pose2D(1, 0, 0.2), 0.6},
                                       {11.0, Pose2D(), Pose2D(2, 1, 0.4), 0.7}};
  const auto path = toPath(traj, "map", ros::Time(11));
  ASSERT_EQ(path.poses.size(), 3u);
  EXPECT_EQ(path.header.frame_id, "map");
  EXPECT_DOUBLE_EQ(path.poses[1].header.stamp.toSec(), 10.5);
  EXPECT_DOUBLE_EQ(path.poses[2].pose.position.x, 2.0);
  EXPECT_NEAR(yawOf(path.poses[2].pose.orientation), 0.4, 1e-9);
}

namespace {

geometry_msgs::Transform mountTransform(double x, double y, double z, double roll, double pitch,
                                        double yaw) {
  tf2::Quaternion q;
  q.setRPY(roll, pitch, yaw);
  geometry_msgs::Transform t;
  t.translation.x = x;
  t.translation.y = y;
  t.translation.z = z;
  t.rotation.x = q.x();
  t.rotation.y = q.y();
  t.rotation.z = q.z();
  t.rotation.w = q.w();
  return t;
}

// Beam endpoints of `scan` in the base frame, the full 3D way (projected on the plane).
std::vector<Point2D> endpoints3d(const Scan& scan, const geometry_msgs::Transform& t) {
  tf2::Transform tf(tf2::Quaternion(t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w),
                    tf2::Vector3(t.translation.x, t.translation.y, t.translation.z));
  std::vector<Point2D> out;
  for (size_t k = 0; k < scan.ranges.size(); ++k) {
    const double a = scan.angle(k), r = scan.ranges[k];
    const tf2::Vector3 p = tf * tf2::Vector3(r * std::cos(a), r * std::sin(a), 0.0);
    out.push_back({p.x(), p.y()});
  }
  return out;
}

Scan testScan() {
  Scan s;
  s.angle_min = -2.0;
  s.angle_increment = 0.05;
  for (int k = 0; k < 81; ++k) s.ranges.push_back(1.0f + 0.03f * k);
  return s;
}

}  // namespace

TEST(MsgConversion, LaserMountUprightAndUpsideDownGiveTheSameEndpoints) {
  const Scan scan = testScan();
  for (double roll : {0.0, M_PI}) {
    const auto t = mountTransform(0.2, -0.1, 0.3, roll, 0.0, 0.4);
    const LaserMount m = laserMountFrom(t);
    EXPECT_EQ(m.upside_down, roll != 0.0);
    EXPECT_NEAR(m.pose.x, 0.2, 1e-12);
    EXPECT_NEAR(m.pose.y, -0.1, 1e-12);
    EXPECT_NEAR(m.pose.theta, 0.4, 1e-9);
    // What the nodelet does: mirror an upside-down scan, then place it at the 2D mount.
    const Scan used = m.upside_down ? mirrored(scan) : scan;
    const auto expected = endpoints3d(scan, t);
    const size_t n = scan.ranges.size();
    for (size_t k = 0; k < n; ++k) {
      const size_t j = m.upside_down ? n - 1 - k : k;  // mirrored() reverses the order
      const double a = used.angle(j), r = used.ranges[j];
      const Point2D p = m.pose.transform({r * std::cos(a), r * std::sin(a)});
      EXPECT_NEAR(p.x, expected[k].x, 1e-5) << "beam " << k << " roll " << roll;
      EXPECT_NEAR(p.y, expected[k].y, 1e-5) << "beam " << k << " roll " << roll;
    }
  }
}
