#include "fuzzy_slam/scan_deskew.h"

namespace fuzzy_slam {

void deskewScan(Scan& scan, double turn_rate) {
  if (scan.time_increment == 0.0) return;
  // angle(k) + turn_rate * beamTime(k), written as a fan.
  const double w = turn_rate * scan.time_increment;
  scan.angle_min -= w * scan.stamp_beam;
  scan.angle_increment += w;
  scan.time_increment = 0.0;
  scan.stamp_beam = 0.0;
}

}  // namespace fuzzy_slam
