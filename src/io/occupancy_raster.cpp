#include "fuzzy_slam/io/occupancy_raster.h"

#include <algorithm>
#include <cmath>

namespace fuzzy_slam {
namespace io {

OccupancyRaster occupancyFrom(const FuzzyGrid& grid, const OccupancyRule& rule, int step) {
  OccupancyRaster r;
  step = std::max(1, step);
  r.resolution = grid.resolution() * step;
  int x0, y0, x1, y1;
  if (!grid.readingBounds(x0, y0, x1, y1)) return r;
  r.width = (x1 - x0) / step + 1;
  r.height = (y1 - y0) / step + 1;
  // Corner of cell x0 (cells cover [i*res, (i+1)*res)).
  r.origin_x = x0 * grid.resolution();
  r.origin_y = y0 * grid.resolution();
  r.data.assign(static_cast<size_t>(r.width) * r.height, kUnknownCell);
  for (int iy = y0; iy <= y1; ++iy)
    for (int ix = x0; ix <= x1; ++ix) {
      int8_t& out = r.data[static_cast<size_t>((iy - y0) / step) * r.width + (ix - x0) / step];
      const int8_t v = classify(rule, grid.readings(ix, iy));
      if (v == kOccupiedCell || out == kUnknownCell) out = v;  // occupied over free over unknown
    }
  return r;
}

OccupancyRaster occupancyFrom(const Mapper& mapper, int step) {
  return occupancyFrom(mapper.map(), mapper.options().occupancy, step);
}

int occupancyStep(const FuzzyGrid& grid, size_t max_cells) {
  int x0, y0, x1, y1;
  if (max_cells == 0 || !grid.readingBounds(x0, y0, x1, y1)) return 1;
  const double w = x1 - x0 + 1, h = y1 - y0 + 1;
  int step = std::max(1, static_cast<int>(std::floor(std::sqrt(w * h / max_cells))));
  while (std::ceil(w / step) * std::ceil(h / step) > static_cast<double>(max_cells)) ++step;
  return step;
}

}  // namespace io
}  // namespace fuzzy_slam
