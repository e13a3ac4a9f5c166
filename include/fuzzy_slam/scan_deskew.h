// Scan deskewing: a laser that sweeps its beams over ~0.1 s (a URG-04LX
// takes 67 ms for its 240 deg) while the robot turns sees the world skewed by
// the turn during the sweep. The turn is folded into the scan itself, so the
// local fuzzy map drawn from it (eqs. 5-6) and the registration points, both
// made from the same scan, agree.
#pragma once

#include "fuzzy_slam/scan.h"

namespace fuzzy_slam {

// Beam k, measured (k - stamp_beam) * time_increment after the stamp, points
// turn_rate (rad/s, the base's and so the laser's) times that further round
// than its nominal angle. The beams stay a regular fan: angle_min and
// angle_increment change, the ranges do not, and time_increment becomes 0
// (every beam as if measured at the stamp).
//
// The translation during the sweep is left alone: on the URG-04LX log,
// folding it in as well took the runs' total heading away from the odometry's
// (Decisions: deskewing, in bench/RESULTS.md).
void deskewScan(Scan& scan, double turn_rate);

}  // namespace fuzzy_slam
