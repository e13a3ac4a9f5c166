#include "fuzzy_slam/occupancy_rule.h"

#include <stdexcept>
#include <string>

namespace fuzzy_slam {

int8_t classify(const OccupancyRule& rule, const ReadingCounts& c) {
  const unsigned n = c.hits + c.passes;
  if (n == 0) return kUnknownCell;
  const double p = static_cast<double>(c.hits) / n;
  if (p > rule.occupied_thresh && c.hits >= rule.min_hits) return kOccupiedCell;
  if (p < rule.free_thresh && n >= rule.min_readings) return kFreeCell;
  return kUnknownCell;
}

void validate(const OccupancyRule& r) {
  if (!(r.free_thresh >= 0 && r.free_thresh <= r.occupied_thresh && r.occupied_thresh < 1))
    throw std::invalid_argument(
        "parameters occupancy/free_thresh and occupancy/occupied_thresh must satisfy 0 <= "
        "free_thresh <= occupied_thresh < 1 (hit rates; got " +
        std::to_string(r.free_thresh) + ", " + std::to_string(r.occupied_thresh) + ")");
  if (r.min_hits < 1) throw std::invalid_argument("parameter occupancy/min_hits must be >= 1");
  if (r.min_readings < 1)
    throw std::invalid_argument("parameter occupancy/min_readings must be >= 1");
}

}  // namespace fuzzy_slam
