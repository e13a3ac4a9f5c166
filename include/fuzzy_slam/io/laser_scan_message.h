// sensor_msgs/LaserScan -> the core's Scan, checked: the one conversion of a
// LaserScan, whether it comes from a topic (the nodelet's sensor bridge) or
// from a bag (RosbagReader), so that both accept and reject the same scans
// for the same reasons (scanGeometryError in scan_checks.h).
#pragma once

#include <sensor_msgs/LaserScan.h>

#include "fuzzy_slam/scan_checks.h"

namespace fuzzy_slam {
namespace io {

// Stamp from the header (the first beam's time), time_increment when finite;
// readings that are merely invalid (NaN, inf, 0, out of range) pass, because
// the core filters them per reading. A clockwise scan is reversed.
CheckedScan fromLaserScan(const sensor_msgs::LaserScan& msg);

}  // namespace io
}  // namespace fuzzy_slam
