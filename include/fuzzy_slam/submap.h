// Submap: a stretch of the path, anchored at a pose-graph node (submap_graph.h
// for the frames). It keeps its integrated scans, to draw the map again where
// the graph moves it, and once closed a compact matching layer, what loop
// detection matches newer submaps against.
#pragma once

#include <cstddef>
#include <vector>

#include "fuzzy_slam/compact_scan.h"
#include "fuzzy_slam/matching_layer.h"
#include "fuzzy_slam/pose2d.h"

namespace fuzzy_slam {

struct Submap {
  size_t node = 0;                 // pose graph node of the anchor
  Pose2D origin;                   // anchor base pose in the grid frame
  Pose2D correction;               // grid frame -> map frame (identity until optimized)
  Pose2D rendered_correction;      // the correction the global map was last drawn with
  std::vector<CompactScan> scans;  // laser poses in the grid frame
  MatchingLayer layer;             // empty while open, and when older ones cover it
  double layer_reach = 0.0;        // m: the farthest tile centre of `layer` from the anchor
  // The submap whose layer stands for this one as a loop target: itself, or
  // the older one that covers most of what it saw.
  size_t layer_holder = 0;
  size_t first_scan = 0;     // trajectory index of its first scan (the anchor)
  double first_stamp = 0.0;  // ... and its stamp
  double path_start = 0.0;   // m of path travelled when it was started
  double path_end = 0.0;     // ... when it was last extended
  double turned = 0.0;       // rad of turning inside it

  Pose2D anchor() const { return correction.compose(origin); }
};

}  // namespace fuzzy_slam
