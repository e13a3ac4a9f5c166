// MatchingLayer: what loop detection reads of a closed submap, compactly:
// the registration layer (Layer::OccupiedMean by default, what LoopDetector
// matches against) of every cell the submap saw, in 8 bits (0 = never seen,
// 1-255 = seen, value (code - 1) / 254), on the grid's 16 x 16 tiles: a
// fraction of a full grid's bytes per cell (Decisions: what a submap keeps).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "fuzzy_slam/fuzzy_grid.h"
#include "fuzzy_slam/matching_accumulator.h"

namespace fuzzy_slam {

class MatchingLayer {
 public:
  MatchingLayer() = default;
  // `layer` of `grid`'s seen cells.
  MatchingLayer(const FuzzyGrid& grid, Layer layer);
  // The layer `open` accumulated (the same as from a grid of the same scans).
  explicit MatchingLayer(const MatchingAccumulator& open);

  bool empty() const { return tiles_.empty(); }
  // The layer as a grid LoopDetector reads (into `out`, cleared first): its
  // seen cells known, Layer::OccupiedMean and Layer::OccupiedUnion the
  // value; no hit positions.
  void expand(FuzzyGrid& out) const;
  // The value of cell (ix, iy), or -1 where the submap saw nothing.
  float value(int ix, int iy) const;
  size_t seenCells() const { return seen_; }
  size_t memoryBytes() const { return sizeof(*this) + tiles_.capacity() * sizeof(Tile); }
  // Visit every tile with seen cells: fn(tx, ty, seen cells in it).
  template <typename Fn>
  void forEachTile(Fn&& fn) const {
    for (const Tile& t : tiles_)
      fn(t.tx, t.ty,
         static_cast<size_t>(std::count_if(std::begin(t.code), std::end(t.code),
                                           [](uint8_t c) { return c != 0; })));
  }
  // Visit every seen cell: fn(ix, iy).
  template <typename Fn>
  void forEachSeen(Fn&& fn) const {
    constexpr int S = FuzzyGrid::kTileSize;
    for (const Tile& t : tiles_)
      for (int k = 0; k < S * S; ++k)
        if (t.code[k]) fn(t.tx * S + (k % S), t.ty * S + (k / S));
  }

 private:
  // Made from forEachCell(fn(ix, iy, value, seen)), a tile's cells together.
  template <typename ForEachCell>
  void fill(ForEachCell&& forEachCell);
  static uint8_t encode(float v);
  static float decode(uint8_t code) { return (code - 1) / 254.f; }
  struct Tile {
    int32_t tx, ty;
    uint8_t code[FuzzyGrid::kTileSize * FuzzyGrid::kTileSize];
  };
  std::vector<Tile> tiles_;  // sorted by (ty, tx)
  size_t seen_ = 0;
};

}  // namespace fuzzy_slam
