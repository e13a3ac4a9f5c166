// Submap: the fuzzy map of a stretch of the path, anchored at a pose-graph
// node. Its grid holds the scans integrated while it was the current submap,
// in the map frame as it was then (the "grid frame"); an optimization moves
// the whole submap rigidly by `correction` (grid frame -> map frame), and the
// global map is the fuzzy union of the submaps placed by their corrections.
#pragma once

#include <cstddef>
#include <vector>

#include "fuzzy_slam/fuzzy_grid.h"
#include "fuzzy_slam/local_map_builder.h"
#include "fuzzy_slam/pose2d.h"

namespace fuzzy_slam {

struct Submap {
  Submap(double resolution, double unknown_level, HitPositions hits)
      : grid(resolution, unknown_level, hits) {}

  size_t node = 0;          // pose graph node of the anchor
  Pose2D origin;            // anchor base pose in the grid frame
  Pose2D correction;        // grid frame -> map frame (identity until optimized)
  Pose2D fused_correction;  // the correction the global map was last built with
  FuzzyGrid grid;
  // Hit points of the integrated scans in the anchor frame: the submap's
  // "local map" when it is matched against older submaps.
  std::vector<WeightedPoint> points;
  size_t first_scan = 0;  // trajectory index of its first scan
  size_t scans = 0;
  double path_start = 0.0;  // m of path travelled when it was started
  double path_end = 0.0;    // ... when it was last extended
  double turned = 0.0;      // rad of turning inside it

  Pose2D anchor() const { return correction.compose(origin); }
};

}  // namespace fuzzy_slam
