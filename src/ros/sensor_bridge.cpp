#include "fuzzy_slam/ros/sensor_bridge.h"

#include <mrpt/obs/CObservation2DRangeScan.h>

#include <limits>

namespace fuzzy_slam {
namespace ros_layer {

CheckedScan fromMrptScan(const mrpt::obs::CObservation2DRangeScan& obs, double stamp,
                         double range_min) {
  Scan s;
  s.stamp = stamp;
  const size_t n = obs.getScanSize();
  s.ranges.resize(n);
  for (size_t k = 0; k < n; ++k)
    s.ranges[k] =
        obs.getScanRangeValidity(k) ? obs.getScanRange(k) : std::numeric_limits<float>::quiet_NaN();
  if (n >= 2) {
    s.angle_min = obs.getScanAngle(0);
    s.angle_increment = obs.getScanAngle(1) - obs.getScanAngle(0);
  }
  s.range_min = range_min;
  s.range_max = obs.maxRange;
  if (n == 1) return {Scan(), "scan has a single range"};
  return checkScan(std::move(s));
}

sensor_msgs::LaserScan toLaserScan(const Scan& scan, const std::string& frame,
                                   const ros::Time& stamp) {
  sensor_msgs::LaserScan m;
  m.header.frame_id = frame;
  m.header.stamp = stamp;
  m.angle_min = static_cast<float>(scan.angle_min);
  m.angle_increment = static_cast<float>(scan.angle_increment);
  m.angle_max =
      static_cast<float>(scan.ranges.empty() ? scan.angle_min : scan.angle(scan.ranges.size() - 1));
  m.range_min = static_cast<float>(scan.range_min);
  m.range_max = static_cast<float>(scan.range_max);
  m.ranges = scan.ranges;
  return m;
}

}  // namespace ros_layer
}  // namespace fuzzy_slam
