// Sensor bridge: every scan that reaches the ROS layer (a LaserScan topic or
// the MRPT Hokuyo driver) becomes a fuzzy_slam::Scan here, once. Malformed
// scans are rejected with a message saying what is wrong (the checks of
// scan_checks.h, the same for every input path); readings that are merely
// invalid (NaN, inf, 0, out of range) pass through, because the core filters
// them per reading and a scan with a few bad beams is still useful.
#pragma once

#include <sensor_msgs/LaserScan.h>

#include <string>

#include "fuzzy_slam/io/laser_scan_message.h"
#include "fuzzy_slam/scan.h"
#include "fuzzy_slam/scan_checks.h"

namespace mrpt {
namespace obs {
class CObservation2DRangeScan;
}
}  // namespace mrpt

namespace fuzzy_slam {
namespace ros_layer {

// LaserScan -> Scan: the io layer's conversion, shared with the bag reader.
using io::fromLaserScan;

// MRPT driver observation -> Scan (stamp given by the caller, who knows the
// clock). Readings MRPT flags invalid become NaN. range_min comes from the
// caller (MRPT does not carry it).
CheckedScan fromMrptScan(const mrpt::obs::CObservation2DRangeScan& obs, double stamp,
                         double range_min);

// Scan -> LaserScan (what driver mode publishes on `scan`).
sensor_msgs::LaserScan toLaserScan(const Scan& scan, const std::string& frame,
                                   const ros::Time& stamp);

}  // namespace ros_layer
}  // namespace fuzzy_slam
