#include "fuzzy_slam/registration_spread.h"

#include <cmath>

namespace fuzzy_slam {

void RegistrationSpread::add(const double laser_cov[9], const Pose2D& base, const Pose2D& sensor) {
  Eigen::Matrix3d c;
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) c(i, k) = laser_cov[i * 3 + k];
  // base = laser * sensor^-1: its position is the laser's minus the lever arm
  // q = R(base.theta) sensor.p, which turns with the heading.
  const double cs = std::cos(base.theta), sn = std::sin(base.theta);
  const double qx = cs * sensor.x - sn * sensor.y, qy = sn * sensor.x + cs * sensor.y;
  Eigen::Matrix3d J = Eigen::Matrix3d::Identity();
  J(0, 2) = qy;
  J(1, 2) = -qx;
  last = J * c * J.transpose();
  sum += last;
  ++count;
}

Eigen::Matrix3d RegistrationSpread::covariance(RegistrationAccumulation how, double theta) const {
  if (count == 0) return Eigen::Matrix3d::Zero();
  const Eigen::Matrix3d c = how == RegistrationAccumulation::Sum    ? sum
                            : how == RegistrationAccumulation::Mean ? Eigen::Matrix3d(sum / count)
                                                                    : last;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // map frame -> the pose's frame
  R(0, 0) = R(1, 1) = std::cos(theta);
  R(0, 1) = std::sin(theta);
  R(1, 0) = -std::sin(theta);
  return R * c * R.transpose();
}

}  // namespace fuzzy_slam
