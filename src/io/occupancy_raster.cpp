#include "fuzzy_slam/io/occupancy_raster.h"

namespace fuzzy_slam {
namespace io {

OccupancyRaster occupancyFrom(const FuzzyGrid& grid, const OccupancyRule& rule) {
  OccupancyRaster r;
  r.resolution = grid.resolution();
  int x0, y0, x1, y1;
  if (!grid.readingBounds(x0, y0, x1, y1)) return r;
  r.width = x1 - x0 + 1;
  r.height = y1 - y0 + 1;
  r.origin_x = x0 * r.resolution;  // corner of cell x0 (cells cover [i*res, (i+1)*res))
  r.origin_y = y0 * r.resolution;
  r.data.assign(static_cast<size_t>(r.width) * r.height, kUnknownCell);
  for (int cy = 0; cy < r.height; ++cy)
    for (int cx = 0; cx < r.width; ++cx)
      r.data[static_cast<size_t>(cy) * r.width + cx] =
          classify(rule, grid.readings(x0 + cx, y0 + cy));
  return r;
}

OccupancyRaster occupancyFrom(const Mapper& mapper) {
  return occupancyFrom(mapper.map(), mapper.options().occupancy);
}

}  // namespace io
}  // namespace fuzzy_slam
