#include "fuzzy_slam/io/laser_scan_message.h"

#include <cmath>

namespace fuzzy_slam {
namespace io {

CheckedScan fromLaserScan(const sensor_msgs::LaserScan& msg) {
  Scan s;
  s.stamp = msg.header.stamp.toSec();
  s.ranges = msg.ranges;
  s.angle_min = msg.angle_min;
  s.angle_increment = msg.angle_increment;
  s.range_min = msg.range_min;
  s.range_max = msg.range_max;
  // sensor_msgs/LaserScan: the stamp is the first beam's time.
  if (std::isfinite(msg.time_increment)) s.time_increment = msg.time_increment;
  s.stamp_beam = 0.0;
  return checkScan(std::move(s), msg.angle_max);
}

}  // namespace io
}  // namespace fuzzy_slam
