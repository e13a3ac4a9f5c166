// RegistrationSpread: the scan-to-map registrations' covariances
// (RegistrationResult::cov) over the scans of one submap, for its sequential
// edge: in a corridor each registration is uncertain along the corridor, so
// the path between two anchors is too, and an edge weighted by it lets a loop
// correction stretch the corridor instead of bending it.
#pragma once

#include <Eigen/Core>
#include <cstddef>

#include "fuzzy_slam/pose2d.h"

namespace fuzzy_slam {

// How a submap's per-scan covariances make the edge's: their sum (each scan
// adds its own error, a random walk), their mean (the scans share the map's
// freedom: one scan's worth), or the last scan's (the new anchor's own).
enum class RegistrationAccumulation { Sum, Mean, Last };

struct RegistrationSpread {
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();   // map frame, base pose
  Eigen::Matrix3d last = Eigen::Matrix3d::Zero();  // map frame, base pose
  size_t count = 0;

  // A registered scan: `laser_cov` (x, y, theta, row-major) of the laser pose
  // in the map frame, the base at `base` with the laser at `sensor` on it.
  void add(const double laser_cov[9], const Pose2D& base, const Pose2D& sensor);
  void clear() { *this = RegistrationSpread(); }
  // The accumulated covariance in the frame of a pose with heading `theta`
  // (map frame); zero without scans.
  Eigen::Matrix3d covariance(RegistrationAccumulation how, double theta) const;
};

}  // namespace fuzzy_slam
