// Submap: a stretch of the path, anchored at a pose-graph node (submap_graph.h
// for the frames). It keeps its integrated scans, to draw the map again where
// the graph moves it, and once closed a compact matching layer, what loop
// detection matches newer submaps against.
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

#include "fuzzy_slam/compact_scan.h"
#include "fuzzy_slam/matching_layer.h"
#include "fuzzy_slam/pose2d.h"

namespace fuzzy_slam {

// An axis-aligned box (m); empty until a point is added.
struct Box {
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  bool empty() const { return x1 < x0; }
  void add(double x, double y) {
    x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x), y1 = std::max(y1, y);
  }
  void add(const Box& b) {
    if (!b.empty()) add(b.x0, b.y0), add(b.x1, b.y1);
  }
  bool intersects(const Box& b) const {
    return !empty() && !b.empty() && x0 <= b.x1 && b.x0 <= x1 && y0 <= b.y1 && b.y0 <= y1;
  }
  bool contains(const Box& b) const {
    return !b.empty() && x0 <= b.x0 && b.x1 <= x1 && y0 <= b.y0 && b.y1 <= y1;
  }
  // The box around this one moved by `pose`.
  Box moved(const Pose2D& pose) const {
    Box out;
    if (empty()) return out;
    for (int k = 0; k < 4; ++k) {
      const Point2D q = pose.transform({k & 1 ? x1 : x0, k & 2 ? y1 : y0});
      out.add(q.x, q.y);
    }
    return out;
  }
};

struct Submap {
  size_t node = 0;    // pose graph node of the anchor
  Pose2D origin;      // anchor base pose in the grid frame
  Pose2D correction;  // grid frame -> map frame (identity until optimized)
  // The correction the global map draws it with: the one it was last drawn
  // with, or, once marked moved (SubmapGraph::markMoved), is drawn again with.
  Pose2D rendered_correction;
  // Marked moved and not yet drawn again everywhere (SubmapGraph::renderStale).
  bool redraw = false;
  size_t redraw_mark = 0;          // the mark (SubmapGraph's count) that last moved it
  std::vector<CompactScan> scans;  // laser poses in the grid frame
  std::vector<Box> footprints;     // of each scan's local map, grid frame
  Box extent;                      // their union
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
