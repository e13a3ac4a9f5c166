// log_to_rosbag: the bag it writes from a CARMEN log carries the scans, the
// odometry and the laser mount, the mount on a latched /tf_static connection
// (so that `rosbag play` hands it to a nodelet that subscribes late).
#include <gtest/gtest.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/LaserScan.h>
#include <tf2_msgs/TFMessage.h>

#include <cstdlib>
#include <sstream>
#include <string>

#include "io_test_support.h"

using fuzzy_slam::test::ScratchDir;
using fuzzy_slam::test::toolBinary;

namespace {

// Three 181-beam FLASER lines of a robot driving 0.1 m per scan along x.
std::string carmenLog() {
  std::ostringstream log;
  for (int i = 0; i < 3; ++i) {
    log << "FLASER 181";
    for (int k = 0; k < 181; ++k) log << " 2.0";
    const double x = 0.1 * i;
    log << " " << x << " 0 0 " << x << " 0 0 " << 10.0 + i << " host " << 10.0 + i << "\n";
  }
  return log.str();
}

}  // namespace

TEST(LogToRosbag, LaserMountIsOnALatchedTfStaticConnection) {
  ScratchDir dir;
  const std::string log = dir.write("three.log", carmenLog());
  const std::string bag_path = dir.file("three.bag");
  ASSERT_EQ(
      std::system(
          (toolBinary("log_to_rosbag") + " '" + log + "' '" + bag_path + "' > /dev/null").c_str()),
      0);
  rosbag::Bag bag(bag_path, rosbag::bagmode::Read);

  rosbag::View mount(bag, rosbag::TopicQuery("/tf_static"));
  ASSERT_EQ(mount.size(), 1u);
  ASSERT_EQ(mount.getConnections().size(), 1u);
  const auto& header = *mount.getConnections().front()->header;
  ASSERT_TRUE(header.count("latching"));
  EXPECT_EQ(header.at("latching"), "1");
  const auto tf = mount.begin()->instantiate<tf2_msgs::TFMessage>();
  ASSERT_TRUE(tf);
  ASSERT_EQ(tf->transforms.size(), 1u);
  EXPECT_EQ(tf->transforms[0].header.frame_id, "base_link");
  EXPECT_EQ(tf->transforms[0].child_frame_id, "laser");

  // The scans and the odometry are ordinary, unlatched streams.
  rosbag::View scans(bag, rosbag::TopicQuery("/scan"));
  EXPECT_EQ(scans.size(), 3u);
  for (const rosbag::ConnectionInfo* c : scans.getConnections())
    EXPECT_FALSE(c->header && c->header->count("latching") && c->header->at("latching") == "1");
  const auto first = scans.begin()->instantiate<sensor_msgs::LaserScan>();
  ASSERT_TRUE(first);
  EXPECT_EQ(first->ranges.size(), 181u);
  EXPECT_EQ(first->header.frame_id, "laser");
  EXPECT_EQ(rosbag::View(bag, rosbag::TopicQuery("/tf")).size(), 3u);
}
