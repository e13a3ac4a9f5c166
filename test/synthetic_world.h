// Test helper: a 2-D world of line segments and a ray-cast laser, so tests
// can make scans whose true sensor pose is known exactly.
#pragma once

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "fuzzy_slam/pose2d.h"
#include "fuzzy_slam/scan.h"

namespace fuzzy_slam::testing {

struct Segment {
  double x0, y0, x1, y1;
};

struct World {
  std::vector<Segment> segments;

  void addBox(double x0, double y0, double x1, double y1) {
    segments.push_back({x0, y0, x1, y0});
    segments.push_back({x1, y0, x1, y1});
    segments.push_back({x1, y1, x0, y1});
    segments.push_back({x0, y1, x0, y0});
  }

  // Distance along the ray from (px, py) in direction a to the nearest
  // segment, or +inf.
  double cast(double px, double py, double a) const {
    const double dx = std::cos(a), dy = std::sin(a);
    double best = std::numeric_limits<double>::infinity();
    for (const auto& s : segments) {
      const double ex = s.x1 - s.x0, ey = s.y1 - s.y0;
      const double den = dx * ey - dy * ex;
      if (std::abs(den) < 1e-12) continue;
      const double wx = s.x0 - px, wy = s.y0 - py;
      const double t = (wx * ey - wy * ex) / den;  // along the ray
      const double u = (wx * dy - wy * dx) / den;  // along the segment
      if (t > 1e-9 && u >= 0 && u <= 1) best = std::min(best, t);
    }
    return best;
  }
};

// Laps round the office's inner loop: 3 m, 1 m, 3 m, 1 m, turning left (0.1 m
// and 10 deg steps).
inline std::vector<Pose2D> officeLaps(int laps) {
  std::vector<Pose2D> route{Pose2D(-1.5, -0.5, 0.0)};
  for (int lap = 0; lap < laps; ++lap)
    for (int side = 0; side < 4; ++side) {
      const int steps = side % 2 == 0 ? 30 : 10;
      for (int i = 0; i < steps; ++i) route.push_back(route.back().compose({0.1, 0, 0}));
      for (int i = 0; i < 9; ++i) route.push_back(route.back().compose({0, 0, 10.0 * M_PI / 180}));
    }
  return route;
}

// A rectangular room with a few boxes: enough structure for registration.
inline World officeWorld() {
  World w;
  w.addBox(-3, -2.5, 5, 2.5);
  w.addBox(1.0, 0.8, 1.6, 1.4);
  w.addBox(-1.5, -1.8, -1.0, -1.2);
  w.addBox(3.2, -1.5, 3.5, -0.4);
  w.segments.push_back({-2.0, 1.2, -0.5, 2.5});
  return w;
}

struct LaserSpec {
  int beams = 682;
  double angle_min = -120.0 * M_PI / 180.0 + 0.5 * 360.0 / 1024.0 * M_PI / 180.0;
  double increment = 360.0 / 1024.0 * M_PI / 180.0;
  double range_min = 0.02, range_max = 4.095;
};

// A URG-04LX-like scan of `world` from the sensor at `pose`, with Gaussian
// range noise of `noise` (fraction of the range, at least 1 cm below 1 m).
inline Scan makeScan(const World& world, const Pose2D& pose, const LaserSpec& spec = LaserSpec(),
                     double noise = 0.0, uint32_t seed = 1, double stamp = 0.0) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  Scan s;
  s.stamp = stamp;
  s.angle_min = spec.angle_min;
  s.angle_increment = spec.increment;
  s.range_min = spec.range_min;
  s.range_max = spec.range_max;
  s.ranges.resize(spec.beams);
  for (int k = 0; k < spec.beams; ++k) {
    double r = world.cast(pose.x, pose.y, pose.theta + s.angle(k));
    if (noise > 0 && std::isfinite(r)) r += n01(rng) * std::max(0.01 / 3, noise * r / 3);
    s.ranges[k] = (std::isfinite(r) && r < spec.range_max) ? static_cast<float>(r) : 0.f;
  }
  return s;
}

// The scan's ranges in whole millimetres, as a log records them and the kept
// scans (CompactScan) give them back.
inline Scan inMillimetres(Scan s) {
  for (float& r : s.ranges)
    if (std::isfinite(r)) r = static_cast<float>(std::round(r * 1000.0) / 1000.0);
  return s;
}

}  // namespace fuzzy_slam::testing
