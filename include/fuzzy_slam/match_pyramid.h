// MatchPyramid: max-pooled levels of a grid's registration layer over a box
// of cells, for the coarse-to-fine loop search (LoopDetector::match).
//
// Level 0 is the grid's layer itself, read bilinearly as registration reads
// it (ScanRegistration::overlapScore). A cell (I, J) of level k >= 1 covers
// the 2^k x 2^k grid cells [I 2^k, (I + 1) 2^k) x [J 2^k, (J + 1) 2^k) and
// holds the largest layer value over those cells and a rim of one cell
// around them (every cell a bilinear read inside the block blends), rounded
// up to a multiple of 1/255. A nearest read of level k at a point is therefore
// at least every finer level's read there, so the fuzzy overlap of points at
// a pose on a coarse level bounds their overlap at that pose on every finer
// one: a coarse search cannot score a pose below what it scores finely.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "fuzzy_slam/fuzzy_grid.h"
#include "fuzzy_slam/local_map_builder.h"
#include "fuzzy_slam/pose2d.h"
#include "fuzzy_slam/scan_registration.h"

namespace fuzzy_slam {

class MatchPyramid {
 public:
  // The box [min_ix, max_ix] x [min_iy, max_iy] of `grid`'s cells, grown to
  // whole tiles (as GridWindow reads it); `levels` coarse levels above it.
  MatchPyramid(const FuzzyGrid& grid, int min_ix, int min_iy, int max_ix, int max_iy, int levels,
               Layer layer = Layer::OccupiedMean);

  int levels() const { return static_cast<int>(coarse_.size()); }
  double resolution() const { return res_; }
  double cellSize(int level) const { return res_ * (1 << level); }
  // Level 0 as registration reads it.
  const GridWindow& fine() const { return fine_; }

  // The value of level `level` >= 1 at cell (I, J) of that level (0 outside
  // the box), and its nearest read at a metric point.
  double value(int level, int I, int J) const;
  double read(int level, double x, double y) const;

  // Points prepared for scoring many poses (in single precision, split by
  // coordinate: the coarse search's hot loop).
  struct Points {
    OverlapPoints fine;  // for level 0; also their weight sum and unit_weights
    std::vector<float> x, y, w;
  };
  static Points prepare(const std::vector<WeightedPoint>& points);

  // Normalized fuzzy overlap of `points` placed at `pose`: on level 0 the
  // registration's (bilinear), on a coarse level its upper bound.
  double score(int level, const Points& points, const Pose2D& pose) const;
  double score(int level, const std::vector<WeightedPoint>& points, const Pose2D& pose) const {
    return score(level, prepare(points), pose);
  }
  // On a coarse level, the bound of that score over every pose with the
  // heading of `pose` and a translation in [x, x + cellSize(level)) x
  // [y, y + cellSize(level)): each point reads the largest of the 2 x 2
  // cells its translations reach.
  double regionScore(int level, const Points& points, const Pose2D& pose) const;

 private:
  struct Level {
    int I0 = 0, J0 = 0, width = 0, height = 0;
    std::vector<uint8_t> cells;  // row-major, ceil(255 * value)
  };
  // `pose` in the cell units of level `level` >= 1, relative to its first
  // cell: cos, sin (over the cell size), then the translation.
  std::array<float, 4> inCells(int level, const Pose2D& pose) const;

  double res_;
  GridWindow fine_;
  std::vector<Level> coarse_;  // coarse_[k - 1] is level k
};

}  // namespace fuzzy_slam
