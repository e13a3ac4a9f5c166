#include "fuzzy_slam/scan.h"

#include <algorithm>
#include <cmath>

namespace fuzzy_slam {

bool Scan::isValid(size_t k) const {
  const float r = ranges[k];
  // Compared in float: a reading of exactly range_max stored as float is
  // still a max-range reading.
  return std::isfinite(r) && r > 0.f && r >= static_cast<float>(range_min) &&
         r < static_cast<float>(range_max);
}

bool Scan::isMaxRange(size_t k) const {
  const float r = ranges[k];
  return (std::isinf(r) && r > 0) ||
         (std::isfinite(r) && range_max > 0 && r >= static_cast<float>(range_max));
}

size_t Scan::countValid() const {
  size_t n = 0;
  for (size_t k = 0; k < ranges.size(); ++k) n += isValid(k);
  return n;
}

Scan reversed(const Scan& scan) {
  Scan out = scan;
  const size_t n = scan.ranges.size();
  if (n == 0) return out;
  std::reverse(out.ranges.begin(), out.ranges.end());
  out.angle_min = scan.angle(n - 1);
  out.angle_increment = -scan.angle_increment;
  // Beam k is now beam n-1-k: its time stays the same.
  out.stamp_beam = static_cast<double>(n - 1) - scan.stamp_beam;
  out.time_increment = -scan.time_increment;
  return out;
}

Scan mirrored(const Scan& scan) {
  // Beam k at angle a becomes beam at -a; reversing restores increasing order.
  Scan flipped = scan;
  flipped.angle_min = -scan.angle_min;
  flipped.angle_increment = -scan.angle_increment;
  return reversed(flipped);
}

}  // namespace fuzzy_slam
