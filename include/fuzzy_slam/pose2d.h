// SE(2) pose used everywhere in the core. Composition order is written once
// here: a.compose(b) is "b expressed in a's frame, taken to a's parent frame"
// (a (+) b), so T_map_laser = T_map_base.compose(T_base_laser).
#pragma once

#include <cmath>

namespace fuzzy_slam {

inline double normalizeAngle(double a) {
  a = std::fmod(a + M_PI, 2.0 * M_PI);
  if (a < 0) a += 2.0 * M_PI;
  return a - M_PI;
}

// Difference of two angles, wrapped to (-pi, pi].
inline double normalizeAngleDiff(double d) {
  return (d > M_PI || d <= -M_PI) ? normalizeAngle(d) : d;
}

struct Point2D {
  double x = 0.0;
  double y = 0.0;
};

struct Pose2D {
  double x = 0.0;
  double y = 0.0;
  double theta = 0.0;  // radians, kept in (-pi, pi]

  Pose2D() = default;
  Pose2D(double x_, double y_, double theta_) : x(x_), y(y_), theta(normalizeAngle(theta_)) {}

  // this (+) other
  Pose2D compose(const Pose2D& o) const {
    const double c = std::cos(theta), s = std::sin(theta);
    return {x + c * o.x - s * o.y, y + s * o.x + c * o.y, theta + o.theta};
  }
  Pose2D inverse() const {
    const double c = std::cos(theta), s = std::sin(theta);
    return {-c * x - s * y, s * x - c * y, -theta};
  }
  // The motion from this pose to `to`, in this pose's frame: this (+) between(to) == to.
  Pose2D between(const Pose2D& to) const { return inverse().compose(to); }

  Point2D transform(const Point2D& p) const {
    const double c = std::cos(theta), s = std::sin(theta);
    return {x + c * p.x - s * p.y, y + s * p.x + c * p.y};
  }
  double norm() const { return std::hypot(x, y); }
};

// The pose a fraction f of the way from p to q: position linear, heading
// along the shorter way round (odometry between two samples).
inline Pose2D interpolate(const Pose2D& p, const Pose2D& q, double f) {
  return Pose2D(p.x + f * (q.x - p.x), p.y + f * (q.y - p.y),
                p.theta + f * normalizeAngleDiff(q.theta - p.theta));
}

}  // namespace fuzzy_slam
