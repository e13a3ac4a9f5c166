// The trinary occupancy view of the fuzzy map, shared by the map_server files
// and the ROS OccupancyGrid: thresholds on the combined map of eq. (7).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "fuzzy_slam/fuzzy_grid.h"

namespace fuzzy_slam {
namespace io {

struct OccupancyThresholds {
  // combined > occupied -> occupied (100); combined < free -> free (0);
  // otherwise, or never seen, unknown (-1). The defaults are map_server's.
  double occupied = 0.65;
  double free = 0.196;
};

// OccupancyGrid layout: row-major, row 0 = lowest y; values 100 / 0 / -1.
struct OccupancyRaster {
  int width = 0, height = 0;
  double resolution = 0.05;
  double origin_x = 0.0, origin_y = 0.0;  // map-frame corner of cell (0, 0)
  std::vector<int8_t> data;
  int8_t at(int cx, int cy) const { return data[static_cast<size_t>(cy) * width + cx]; }
};

int8_t classify(double combined, const OccupancyThresholds& t);
// The whole seen area of the grid (empty raster for an empty grid). With
// `step` > 1 a raster cell covers step x step grid cells (resolution times
// step): occupied if any of them is, else free if any is, else unknown (a
// coarse map keeps every wall).
OccupancyRaster occupancyFrom(const FuzzyGrid& grid,
                              const OccupancyThresholds& t = OccupancyThresholds(), int step = 1);
// The smallest step at which the grid's seen area fits in `max_cells` raster
// cells (1 for max_cells 0: no bound).
int occupancyStep(const FuzzyGrid& grid, size_t max_cells);

}  // namespace io
}  // namespace fuzzy_slam
