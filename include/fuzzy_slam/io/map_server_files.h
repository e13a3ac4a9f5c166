// map_server's map files: an 8-bit PGM (0 occupied, 254 free, 205 unknown,
// image top = highest y) and a YAML with resolution, origin, negate and the
// thresholds, loadable by `rosrun map_server map_server map.yaml`.
#pragma once

#include <string>

#include "fuzzy_slam/io/occupancy_raster.h"

namespace fuzzy_slam {
namespace io {

// Writes `yaml_path` and, next to it, the PGM named like it (map.yaml ->
// map.pgm). The YAML's occupied_thresh / free_thresh are map_server's 0.65 /
// 0.196, which decode the three pixel values back to the raster's cells (the
// occupancy rule decided them before). Throws std::runtime_error naming the
// file on failure.
void writeMapServer(const std::string& yaml_path, const OccupancyRaster& raster);
// Reads such a pair back with map_server's trinary rule (negate = 0 only).
OccupancyRaster readMapServer(const std::string& yaml_path);

}  // namespace io
}  // namespace fuzzy_slam
