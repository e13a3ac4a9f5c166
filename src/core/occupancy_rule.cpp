#include "fuzzy_slam/occupancy_rule.h"

#include "fuzzy_slam/parameter_table.h"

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
  checkRanges(occupancyParameters(), r);
  if (r.free_thresh > r.occupied_thresh)
    throwParameterError("occupancy/free_thresh", parameterNumber(r.free_thresh) +
                                                     " is above occupancy/occupied_thresh (" +
                                                     parameterNumber(r.occupied_thresh) + ")");
}

}  // namespace fuzzy_slam
