// TfBridge's wait rule: a lookup waits only while tf may still answer; a stamp
// older than the data tf holds fails at once (waiting would make the scans
// queued behind it older still).
#include <gtest/gtest.h>

#include <tf2/buffer_core.h>

#include "fuzzy_slam/ros/tf_bridge.h"

using namespace fuzzy_slam::ros_layer;

namespace {

geometry_msgs::TransformStamped transformAt(const std::string& parent, const std::string& child,
                                            double t, double x) {
  geometry_msgs::TransformStamped m;
  m.header.frame_id = parent;
  m.header.stamp = ros::Time(t);
  m.child_frame_id = child;
  m.transform.translation.x = x;
  m.transform.rotation.w = 1.0;
  return m;
}

// odom -> base every 0.1 s over [100, 110] in a 5 s cache: the buffer keeps
// only the last 5 s of it.
void fillOdometry(tf2::BufferCore& b) {
  for (int i = 0; i <= 100; ++i)
    b.setTransform(transformAt("odom", "base", 100.0 + 0.1 * i, 0.01 * i), "test");
}

}  // namespace

TEST(TfAvailability, CoveredStampIsAnsweredNow) {
  tf2::BufferCore b(ros::Duration(5.0));
  fillOdometry(b);
  EXPECT_EQ(tfAvailability(b, "odom", "base", ros::Time(107.05)), TfAvailability::Now);
  EXPECT_EQ(tfAvailability(b, "odom", "base", ros::Time(110.0)), TfAvailability::Now);
}

TEST(TfAvailability, StampAheadOfTheDataMayBeAnsweredLater) {
  tf2::BufferCore b(ros::Duration(5.0));
  fillOdometry(b);
  EXPECT_EQ(tfAvailability(b, "odom", "base", ros::Time(110.05)), TfAvailability::Later);
}

TEST(TfAvailability, StampOlderThanTheBufferNeverIs) {
  tf2::BufferCore b(ros::Duration(5.0));
  fillOdometry(b);
  // 100-104.9 s fell out of the 5 s cache: no later transform brings it back.
  EXPECT_EQ(tfAvailability(b, "odom", "base", ros::Time(102.0)), TfAvailability::Never);
  // A stamp before the first transform the robot ever sent: the same.
  tf2::BufferCore fresh(ros::Duration(30.0));
  fillOdometry(fresh);
  EXPECT_EQ(tfAvailability(fresh, "odom", "base", ros::Time(99.0)), TfAvailability::Never);
}

TEST(TfAvailability, UnknownOrUnconnectedFramesMayAppearLater) {
  tf2::BufferCore b(ros::Duration(5.0));
  EXPECT_EQ(tfAvailability(b, "odom", "base", ros::Time(100.0)), TfAvailability::Later);
  fillOdometry(b);
  b.setTransform(transformAt("laser_parent", "laser", 105.0, 0.0), "test");
  EXPECT_EQ(tfAvailability(b, "base", "laser", ros::Time(100.0)), TfAvailability::Later);
}

TEST(TfAvailability, StaticChainAnswersAnyStamp) {
  tf2::BufferCore b(ros::Duration(5.0));
  b.setTransform(transformAt("base", "laser", 0.0, 0.2), "test", true);
  EXPECT_EQ(tfAvailability(b, "base", "laser", ros::Time(1.0)), TfAvailability::Now);
  EXPECT_EQ(tfAvailability(b, "base", "laser", ros::Time(1e6)), TfAvailability::Now);
}

TEST(TfAvailability, ChainNeverWhenOneLinkDoesNotCoverTheStamp) {
  // odom -> base covers [105, 110] after the cache's cut; a moving joint
  // base -> mount was first sent at 107 s: the chain covers [107, 110].
  tf2::BufferCore b(ros::Duration(5.0));
  fillOdometry(b);
  for (int i = 70; i <= 100; ++i)
    b.setTransform(transformAt("base", "mount", 100.0 + 0.1 * i, 0.0), "test");
  EXPECT_EQ(tfAvailability(b, "odom", "base", ros::Time(106.0)), TfAvailability::Now);
  EXPECT_EQ(tfAvailability(b, "odom", "mount", ros::Time(108.0)), TfAvailability::Now);
  EXPECT_EQ(tfAvailability(b, "odom", "mount", ros::Time(106.0)), TfAvailability::Never);
  EXPECT_EQ(tfAvailability(b, "odom", "mount", ros::Time(110.05)), TfAvailability::Later);
}
