// What loop closure did, for people: loops.csv (every candidate tried, one
// line each) and loops.png (the occupied layer with the trajectory, the pose
// graph's nodes and its loop edges drawn on it).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "fuzzy_slam/mapper.h"

namespace fuzzy_slam {
namespace io {

// Throws std::runtime_error naming the file when it cannot be written.
void writeLoopsCsv(const std::string& path, const Mapper& mapper);
// What loops.png draws on the map: light copies of the mapper's path and pose
// graph, so that the image can be drawn once the mapper (its kept scans and
// matching layers) is gone and the image does not add to their memory.
struct LoopDrawing {
  std::vector<Pose2D> path;                         // the trajectory's base poses
  std::vector<Pose2D> nodes;                        // the pose graph's
  std::vector<std::pair<size_t, size_t>> rejected;  // nodes of each rejected candidate's submaps
  std::vector<PoseGraphEdge> edges;
};
LoopDrawing loopDrawing(const Mapper& mapper);
// The occupied layer of `map` with accepted loop edges green, rejected
// candidates thin red, sequential edges blue, the trajectory grey.
void writeLoopsPng(const std::string& path, const FuzzyGrid& map, const LoopDrawing& drawing);

// One line per submap: index, the stamps of its anchor (first) and last
// scan, and its scan count; so loop edges can be judged against a
// reference by the submaps' whole content, not by the anchor scan alone.
void writeSubmapsCsv(const std::string& path, const Mapper& mapper);

}  // namespace io
}  // namespace fuzzy_slam
