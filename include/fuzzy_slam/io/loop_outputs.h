// What loop closure did, for people: loops.csv (every candidate tried, one
// line each) and loops.png (the occupied layer with the trajectory, the pose
// graph's nodes and its loop edges drawn on it).
#pragma once

#include <string>

#include "fuzzy_slam/mapper.h"

namespace fuzzy_slam {
namespace io {

// Throws std::runtime_error naming the file when it cannot be written.
void writeLoopsCsv(const std::string& path, const Mapper& mapper);
// Accepted loop edges green, rejected candidates thin red, sequential edges
// blue, the trajectory grey.
void writeLoopsPng(const std::string& path, const Mapper& mapper);

// One line per submap: index, the stamps of its anchor (first) and last
// scan, and its scan count; so loop edges can be judged against a
// reference by the submaps' whole content, not by the anchor scan alone.
void writeSubmapsCsv(const std::string& path, const Mapper& mapper);

}  // namespace io
}  // namespace fuzzy_slam
