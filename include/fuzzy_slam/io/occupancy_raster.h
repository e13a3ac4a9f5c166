// The ternary occupancy view of the map, the one code path behind the ROS
// `/map` and `dynamic_map`, the `save_map` files and the offline runner's
// map.pgm: each cell classified by the mapper's OccupancyRule on the laser
// evidence it received (occupancy_rule.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "fuzzy_slam/fuzzy_grid.h"
#include "fuzzy_slam/mapper.h"
#include "fuzzy_slam/occupancy_rule.h"

namespace fuzzy_slam {
namespace io {

// OccupancyGrid layout: row-major, row 0 = lowest y; values 100 / 0 / -1.
struct OccupancyRaster {
  int width = 0, height = 0;
  double resolution = 0.05;
  double origin_x = 0.0, origin_y = 0.0;  // map-frame corner of cell (0, 0)
  std::vector<int8_t> data;
  int8_t at(int cx, int cy) const { return data[static_cast<size_t>(cy) * width + cx]; }
};

// Every cell with readings (empty raster for an empty grid). With `step` > 1
// a raster cell covers step x step grid cells (resolution times step):
// occupied if any of them is, else free if any is, else unknown (a coarse map
// keeps every wall).
OccupancyRaster occupancyFrom(const FuzzyGrid& grid, const OccupancyRule& rule, int step = 1);
// The mapper's map under its own rule (MapperOptions::occupancy).
OccupancyRaster occupancyFrom(const Mapper& mapper, int step = 1);
// The smallest step at which the grid's cells with readings fit in
// `max_cells` raster cells (1 for max_cells 0: no bound).
int occupancyStep(const FuzzyGrid& grid, size_t max_cells);

}  // namespace io
}  // namespace fuzzy_slam
