// The ternary occupancy rule of the OccupancyGrid (`/map`, `save_map`, the
// offline runner's map.pgm): a cell's state follows the laser evidence it
// received, how often a reading ended in it (hits) against how often a beam
// crossed it (passes), not the fuzzy confidence of eq. (7): a wall seen only
// from afar, where K(rho) of eq. (4) is small, is still a wall to a planner.
// The fuzzy layers keep eqs. (5)-(7) (fuzzy_grid.h).
#pragma once

#include <cstdint>

namespace fuzzy_slam {

// Per cell, counted per beam; stored in 8 bits each, halved together when
// either would overflow, so their ratio is kept.
struct ReadingCounts {
  unsigned hits = 0, passes = 0;
};

// p = hits / (hits + passes), the cell's hit rate; the names and comparisons
// are map_server's (p > occupied_thresh -> occupied, p < free_thresh ->
// free), everything else unknown. Occupied needs no second reading: a
// default costmap reads unknown as free, so a wall seen once must not wait
// for the next scan; a stray reading is cleared by the beams that later pass
// through its cell. Free needs min_readings.
struct OccupancyRule {
  double occupied_thresh = 0.5;  // occupied where p > this and hits >= min_hits
  double free_thresh = 0.196;    // free where p < this and hits + passes >= min_readings
  unsigned min_hits = 1;
  unsigned min_readings = 2;
};

constexpr int8_t kOccupiedCell = 100, kFreeCell = 0, kUnknownCell = -1;

// 100 occupied, 0 free, -1 unknown (the OccupancyGrid values).
int8_t classify(const OccupancyRule& rule, const ReadingCounts& c);
// Throws std::invalid_argument naming the bad parameter.
void validate(const OccupancyRule& rule);

}  // namespace fuzzy_slam
