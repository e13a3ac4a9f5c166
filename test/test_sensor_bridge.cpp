// sensor_bridge: LaserScan and MRPT observations to the core Scan, including
// the malformed scans of issue 5 item 9 (rejected with a reason) and the
// legal-but-unusual ones (clockwise scans, NaN/inf readings, upside-down
// lasers) that must come out right.
#include <gtest/gtest.h>
#include <mrpt/obs/CObservation2DRangeScan.h>

#include <cmath>
#include <limits>

#include "fuzzy_slam/ros/sensor_bridge.h"

using namespace fuzzy_slam;
using namespace fuzzy_slam::ros_layer;

namespace {

// n beams from -fov/2 counter-clockwise, angle_max included; range k = 1 + 0.01 k.
sensor_msgs::LaserScan makeScan(size_t n = 181, double fov = M_PI) {
  sensor_msgs::LaserScan m;
  m.header.stamp = ros::Time(100.25);
  m.header.frame_id = "laser";
  m.angle_min = static_cast<float>(-fov / 2);
  m.angle_increment = static_cast<float>(fov / (n - 1));
  m.angle_max = static_cast<float>(fov / 2);
  m.range_min = 0.02f;
  m.range_max = 30.f;
  for (size_t k = 0; k < n; ++k) m.ranges.push_back(1.f + 0.01f * k);
  return m;
}

// Where beam k of a scan points and how far: the geometry a conversion must keep.
Point2D endpoint(const Scan& s, size_t k) {
  return {s.ranges[k] * std::cos(s.angle(k)), s.ranges[k] * std::sin(s.angle(k))};
}

}  // namespace

TEST(SensorBridge, WellFormedScanKeepsEverything) {
  const auto msg = makeScan();
  const CheckedScan c = fromLaserScan(msg);
  ASSERT_TRUE(c.ok()) << c.error;
  EXPECT_DOUBLE_EQ(c.scan.stamp, 100.25);
  ASSERT_EQ(c.scan.ranges.size(), 181u);
  EXPECT_NEAR(c.scan.angle_min, -M_PI / 2, 1e-6);
  EXPECT_NEAR(c.scan.angle(180), M_PI / 2, 1e-5);
  EXPECT_FLOAT_EQ(c.scan.ranges[10], 1.1f);
  EXPECT_NEAR(c.scan.range_max, 30.0, 1e-6);
  EXPECT_EQ(c.scan.countValid(), 181u);
}

TEST(SensorBridge, NanAndInfReadingsPassThroughAsInvalid) {
  auto msg = makeScan();
  msg.ranges[3] = std::numeric_limits<float>::quiet_NaN();
  msg.ranges[4] = std::numeric_limits<float>::infinity();
  msg.ranges[5] = -std::numeric_limits<float>::infinity();
  msg.ranges[6] = 0.f;
  msg.ranges[7] = 40.f;  // beyond range_max
  const CheckedScan c = fromLaserScan(msg);
  ASSERT_TRUE(c.ok()) << c.error;
  EXPECT_EQ(c.scan.countValid(), 181u - 5u);
  EXPECT_FALSE(c.scan.isValid(3));
  EXPECT_TRUE(c.scan.isMaxRange(4));   // +inf: no return (REP 117)
  EXPECT_FALSE(c.scan.isMaxRange(5));  // -inf: too close, not free space
  EXPECT_TRUE(c.scan.isMaxRange(7));
}

TEST(SensorBridge, AllNanScanConvertsButHasNoValidReading) {
  auto msg = makeScan();
  for (auto& r : msg.ranges) r = std::numeric_limits<float>::quiet_NaN();
  const CheckedScan c = fromLaserScan(msg);
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c.scan.countValid(), 0u);  // the mapper rejects it (min_valid_readings)
}

TEST(SensorBridge, WrongRangeCountIsRejected) {
  auto msg = makeScan();
  msg.ranges.resize(100);
  const CheckedScan c = fromLaserScan(msg);
  EXPECT_FALSE(c.ok());
  EXPECT_NE(c.error.find("wrong range count"), std::string::npos) << c.error;
  EXPECT_NE(c.error.find("100"), std::string::npos) << c.error;
}

TEST(SensorBridge, OffByOneRangeCountIsAccepted) {
  // Drivers disagree on whether angle_max is the last beam or one past it.
  auto msg = makeScan();
  msg.ranges.pop_back();
  EXPECT_TRUE(fromLaserScan(msg).ok());
  msg = makeScan();
  msg.ranges.push_back(2.f);
  EXPECT_TRUE(fromLaserScan(msg).ok());
}

TEST(SensorBridge, ZeroOrNonFiniteIncrementIsRejected) {
  auto msg = makeScan();
  msg.angle_increment = 0.f;
  CheckedScan c = fromLaserScan(msg);
  EXPECT_FALSE(c.ok());
  EXPECT_NE(c.error.find("zero"), std::string::npos) << c.error;
  msg = makeScan();
  msg.angle_increment = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(fromLaserScan(msg).ok());
  msg = makeScan();
  msg.angle_min = std::numeric_limits<float>::infinity();
  EXPECT_FALSE(fromLaserScan(msg).ok());
}

TEST(SensorBridge, NegativeIncrementAgainstTheAnglesIsRejected) {
  auto msg = makeScan();
  msg.angle_increment = -msg.angle_increment;  // angle_max > angle_min: contradicts
  const CheckedScan c = fromLaserScan(msg);
  EXPECT_FALSE(c.ok());
  EXPECT_NE(c.error.find("runs against"), std::string::npos) << c.error;
}

TEST(SensorBridge, ClockwiseScanIsReversedWithTheSameGeometry) {
  const auto ccw = makeScan();
  sensor_msgs::LaserScan cw = ccw;  // the same beams listed from the left
  std::reverse(cw.ranges.begin(), cw.ranges.end());
  cw.angle_min = ccw.angle_max;
  cw.angle_max = ccw.angle_min;
  cw.angle_increment = -ccw.angle_increment;
  const CheckedScan a = fromLaserScan(ccw), b = fromLaserScan(cw);
  ASSERT_TRUE(a.ok());
  ASSERT_TRUE(b.ok()) << b.error;
  EXPECT_GT(b.scan.angle_increment, 0.0);
  ASSERT_EQ(a.scan.ranges.size(), b.scan.ranges.size());
  for (size_t k = 0; k < a.scan.ranges.size(); k += 20) {
    const Point2D pa = endpoint(a.scan, k), pb = endpoint(b.scan, k);
    EXPECT_NEAR(pa.x, pb.x, 1e-5);
    EXPECT_NEAR(pa.y, pb.y, 1e-5);
  }
}

TEST(SensorBridge, BadRangeLimitsAreRejected) {
  auto msg = makeScan();
  msg.range_max = msg.range_min;
  EXPECT_FALSE(fromLaserScan(msg).ok());
  msg = makeScan();
  msg.range_max = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(fromLaserScan(msg).ok());
  msg = makeScan();
  msg.range_min = -1.f;
  EXPECT_FALSE(fromLaserScan(msg).ok());
}

TEST(SensorBridge, EmptyAndHugeScansAreRejected) {
  auto msg = makeScan();
  msg.ranges.clear();
  EXPECT_NE(fromLaserScan(msg).error.find("no ranges"), std::string::npos);
  msg = makeScan(181, M_PI);
  msg.angle_increment = 0.1f;  // 181 beams * 0.1 rad > 2 pi
  msg.angle_max = msg.angle_min + 180 * 0.1f;
  EXPECT_FALSE(fromLaserScan(msg).ok());
}

TEST(SensorBridge, MirroredScanNegatesTheBeamAngles) {
  const Scan s = fromLaserScan(makeScan()).scan;
  const Scan m = mirrored(s);
  EXPECT_GT(m.angle_increment, 0.0);
  ASSERT_EQ(m.ranges.size(), s.ranges.size());
  const size_t n = s.ranges.size();
  for (size_t k = 0; k < n; k += 30) {
    const Point2D p = endpoint(s, k), q = endpoint(m, n - 1 - k);
    EXPECT_NEAR(p.x, q.x, 1e-5);
    EXPECT_NEAR(p.y, -q.y, 1e-5);
  }
}

TEST(SensorBridge, MrptObservationRightToLeft) {
  mrpt::obs::CObservation2DRangeScan obs;
  const size_t n = 682;
  obs.aperture = static_cast<float>(n * 2 * M_PI / 1024);  // what CHokuyoURG sets for a URG-04LX
  obs.rightToLeft = true;
  obs.maxRange = 5.6f;
  obs.resizeScan(n);
  for (size_t k = 0; k < n; ++k) {
    obs.setScanRange(k, 1.0f + 0.001f * k);
    obs.setScanRangeValidity(k, k != 10);
  }
  const CheckedScan c = fromMrptScan(obs, 42.0, 0.02);
  ASSERT_TRUE(c.ok()) << c.error;
  EXPECT_DOUBLE_EQ(c.scan.stamp, 42.0);
  ASSERT_EQ(c.scan.ranges.size(), n);
  EXPECT_NEAR(c.scan.angle_min, -obs.aperture / 2, 1e-5);
  EXPECT_NEAR(c.scan.angle(n - 1), obs.aperture / 2, 1e-4);
  EXPECT_TRUE(std::isnan(c.scan.ranges[10]));  // MRPT-invalid -> NaN
  EXPECT_FLOAT_EQ(c.scan.ranges[11], 1.011f);
  EXPECT_NEAR(c.scan.range_max, 5.6, 1e-6);
  EXPECT_DOUBLE_EQ(c.scan.range_min, 0.02);
}

TEST(SensorBridge, MrptObservationLeftToRightIsReversed) {
  mrpt::obs::CObservation2DRangeScan obs;
  obs.aperture = static_cast<float>(M_PI);
  obs.rightToLeft = false;
  obs.maxRange = 10.f;
  obs.resizeScan(181);
  for (size_t k = 0; k < 181; ++k) {
    obs.setScanRange(k, 1.0f + 0.01f * k);
    obs.setScanRangeValidity(k, true);
  }
  const CheckedScan c = fromMrptScan(obs, 1.0, 0.02);
  ASSERT_TRUE(c.ok()) << c.error;
  EXPECT_GT(c.scan.angle_increment, 0.0);
  // MRPT beam 0 points at +90 deg when scanning left to right.
  for (size_t k : {size_t(0), size_t(45), size_t(180)}) {
    const double a = obs.getScanAngle(k);
    const double r = obs.getScanRange(k);
    const size_t j = 180 - k;
    EXPECT_NEAR(c.scan.angle(j), a, 1e-5);
    EXPECT_FLOAT_EQ(c.scan.ranges[j], static_cast<float>(r));
  }
}

TEST(SensorBridge, ToLaserScanRoundTrip) {
  const Scan s = fromLaserScan(makeScan()).scan;
  const sensor_msgs::LaserScan m = toLaserScan(s, "laser_frame", ros::Time(5));
  EXPECT_EQ(m.header.frame_id, "laser_frame");
  EXPECT_EQ(m.header.stamp, ros::Time(5));
  const CheckedScan back = fromLaserScan(m);
  ASSERT_TRUE(back.ok()) << back.error;
  EXPECT_EQ(back.scan.ranges, s.ranges);
  EXPECT_NEAR(back.scan.angle_increment, s.angle_increment, 1e-7);
}
