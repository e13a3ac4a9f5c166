#include "fuzzy_slam/odometry_error.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "fuzzy_slam/parameter_table.h"

namespace fuzzy_slam {

void validate(const OdometryErrorModel& m) {
  checkRanges(odometryErrorParameters(), m);
}

void MotionSince::add(const Pose2D& step) {
  path += step.norm();
  turned += std::abs(step.theta);
}

DriftBound plausibleDrift(const OdometryErrorModel& model, const MotionSince& m) {
  // A heading error growing to `theta` along the path moves the end point
  // sideways by about theta x path / 2 as well.
  const double theta = model.theta_per_rad * m.turned + model.theta_per_m * m.path;
  return {model.xy_per_m * m.path + 0.5 * std::min(theta, 1.0) * m.path, theta};
}

DriftBound plausibleCorrection(const OdometryErrorModel& model, const MotionSince& m) {
  const DriftBound d = plausibleDrift(model, m);
  return {d.xy + model.slack_xy, d.theta + model.slack_theta};
}

bool within(const Pose2D& correction, const DriftBound& bound) {
  return correction.norm() <= bound.xy && std::abs(correction.theta) <= bound.theta;
}

void OdometryStretch::add(const MotionSince& so_far, const Pose2D& estimate, const Pose2D& odom) {
  placed_.push_back({so_far, estimate, odom});
  // Keep the newest scan at least `stretch` behind (the stretch's start).
  while (placed_.size() > 2 && so_far.path - placed_[1].so_far.path >= stretch_)
    placed_.pop_front();
}

std::optional<OdometryStretch::Check> OdometryStretch::check(const MotionSince& so_far,
                                                             const Pose2D& estimate,
                                                             const Pose2D& odom) const {
  if (placed_.empty()) return std::nullopt;
  const Placed& start = placed_.front();
  Check c;
  c.disagreement = start.odom.between(odom).between(start.estimate.between(estimate));
  c.motion.path = so_far.path - start.so_far.path;
  c.motion.turned = so_far.turned - start.so_far.turned;
  return c;
}

std::optional<Pose2D> OdometryStretch::carried(const Pose2D& odom) const {
  if (placed_.empty()) return std::nullopt;
  const Placed& start = placed_.front();
  return start.estimate.compose(start.odom.between(odom));
}

}  // namespace fuzzy_slam
