// The core's one scan type. Every input (MRPT driver, LaserScan topic, log
// readers) is converted to this once, at the edge.
#pragma once

#include <cstdint>
#include <vector>

#include "fuzzy_slam/pose2d.h"

namespace fuzzy_slam {

struct Scan {
  double stamp = 0.0;  // seconds
  // Beam k is at angle angle_min + k * angle_increment (radians, sensor frame,
  // counter-clockwise). Ranges in metres; invalid readings (0, NaN, inf, out of
  // [range_min, range_max]) are allowed here and filtered by the consumers.
  std::vector<float> ranges;
  double angle_min = 0.0;
  double angle_increment = 0.0;
  double range_min = 0.0;
  double range_max = 0.0;
  // Laser pose in the robot base frame (base_link -> laser).
  Pose2D sensor_pose;
  // Beam k was measured at stamp + (k - stamp_beam) * time_increment (s;
  // sensor_msgs/LaserScan's time_increment, with stamp_beam = 0). A scanner
  // that sweeps while the robot turns sees a skewed scan; the mapper uses
  // this to move each point to where the sensor was at `stamp`.
  // time_increment = 0: all beams at `stamp`.
  double time_increment = 0.0;
  double stamp_beam = 0.0;
  double beamTime(size_t k) const { return (static_cast<double>(k) - stamp_beam) * time_increment; }

  double angle(size_t k) const { return angle_min + static_cast<double>(k) * angle_increment; }
  bool isValid(size_t k) const;
  // A reading at or beyond the maximum range: no obstacle, maybe free space.
  bool isMaxRange(size_t k) const;
  size_t countValid() const;
};

// The same beams in the opposite order: the increment changes sign (used to
// put a clockwise scan in counter-clockwise order).
Scan reversed(const Scan& scan);
// A scan seen from a laser flipped about its x axis (mounted upside down):
// beam angles negate, and the order is reversed to keep them increasing.
Scan mirrored(const Scan& scan);

}  // namespace fuzzy_slam
