// save_map's work: the ternary map as map_server PGM + YAML and the fuzzy
// layers as PNG, all under one path prefix, through the io writers.
#pragma once

#include <string>
#include <vector>

#include "fuzzy_slam/mapper.h"
#include "fuzzy_slam/ros/msg_conversion.h"

namespace fuzzy_slam {
namespace ros_layer {

// Writes <prefix>.pgm, <prefix>.yaml, <prefix>_occupied.png, <prefix>_space.png
// and <prefix>_combined.png; returns the paths written. Throws
// std::runtime_error naming the file on any failure (unwritable directory,
// empty map).
std::vector<std::string> saveMapFiles(const Mapper& mapper, const std::string& prefix);
// The same from a copy of the map and the mapper's occupancy rule (written
// away from the mapper lock).
std::vector<std::string> saveMapFiles(const FuzzyGrid& grid, const OccupancyRule& rule,
                                      const std::string& prefix);

}  // namespace ros_layer
}  // namespace fuzzy_slam
