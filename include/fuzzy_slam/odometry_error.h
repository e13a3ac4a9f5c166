// How far measured odometry can plausibly drift over a stretch of motion, and
// whether a registration's correction of the odometry prediction fits in it.
// The mapper uses this to notice a gap (the drift since the last registered
// scan no longer fits in the registration window: re-acquire with the wide
// search) and to question a registration that moves the pose further from the
// prediction than the odometry could have drifted (issue 18).
#pragma once

#include <deque>
#include <optional>

#include "fuzzy_slam/pose2d.h"

namespace fuzzy_slam {

// Upper bounds (not standard deviations) of wheel odometry's error, growing
// linearly with the motion, plus the slack the last registered pose itself
// may be off by (the prediction starts there). Defaults: Decisions: odometry
// error model, in bench/RESULTS.md.
struct OdometryErrorModel {
  double xy_per_m = 0.1;                  // m of position error per m travelled
  double theta_per_rad = 0.05;            // rad of heading error per rad turned
  double theta_per_m = 1.0 * M_PI / 180;  // rad of heading error per m travelled
  double slack_xy = 0.1;                  // m: the last registered pose's own error
  double slack_theta = 2.5 * M_PI / 180;  // rad
  // The estimate is held against the odometry over this much path (m): a
  // registration that is a little off every scan adds up there.
  double stretch = 5.0;
};
// Throws std::invalid_argument naming the bad field.
void validate(const OdometryErrorModel& m);

// The odometry's motion since a reference scan: path length and the sum of
// the absolute turns, scan to scan.
struct MotionSince {
  double path = 0.0;    // m
  double turned = 0.0;  // rad
  void add(const Pose2D& step);
  void clear() { *this = MotionSince(); }
};

struct DriftBound {
  double xy = 0.0;     // m
  double theta = 0.0;  // rad
};

// The most the odometry can have drifted over `m` (slack not included).
DriftBound plausibleDrift(const OdometryErrorModel& model, const MotionSince& m);
// The drift plus the slack: a correction of the prediction within it is
// plausible.
DriftBound plausibleCorrection(const OdometryErrorModel& model, const MotionSince& m);
// Whether `correction` (prediction -> registered pose, base frame) stays
// within `bound` in position and heading.
bool within(const Pose2D& correction, const DriftBound& bound);

// The estimated motion against the odometry's over the last
// OdometryErrorModel::stretch metres of path: fed the placed scans (estimate
// and odometry, both base poses, with the odometry's path and turn so far).
class OdometryStretch {
 public:
  explicit OdometryStretch(double stretch) : stretch_(stretch) {}
  void add(const MotionSince& so_far, const Pose2D& estimate, const Pose2D& odom);
  void clear() { placed_.clear(); }
  struct Check {
    Pose2D disagreement;  // the odometry's motion -> the estimate's, in the base frame
    MotionSince motion;   // the odometry's motion over the stretch
  };
  // `estimate` at `odom` against the oldest placed scan of the stretch;
  // nullopt before there is one.
  std::optional<Check> check(const MotionSince& so_far, const Pose2D& estimate,
                             const Pose2D& odom) const;
  // The estimate at `odom` carried from the oldest placed scan of the
  // stretch by the odometry alone; nullopt before there is one.
  std::optional<Pose2D> carried(const Pose2D& odom) const;

  struct Placed {
    MotionSince so_far;
    Pose2D estimate, odom;
  };
  // The placed scans it checks against, for a state file.
  const std::deque<Placed>& placed() const { return placed_; }
  void restore(std::deque<Placed> placed) { placed_ = std::move(placed); }

 private:
  double stretch_;
  std::deque<Placed> placed_;
};

}  // namespace fuzzy_slam
