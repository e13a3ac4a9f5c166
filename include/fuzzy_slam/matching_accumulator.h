// MatchingAccumulator: the open submap's running copy of what its
// MatchingLayer will hold, scan by scan: per cell whether it was seen and the
// registration layer (Layer::OccupiedMean: the mean shape factor of its
// obstacle evidence; Layer::OccupiedUnion: its peak M_o), integrated as
// FuzzyGrid::integrate does, cell for cell the same values. A full FuzzyGrid
// would also keep the space, peak and reading fields nobody reads of a submap
// (Decisions: the open submap's layer, in bench/RESULTS.md).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <unordered_map>

#include "fuzzy_slam/fuzzy_grid.h"
#include "fuzzy_slam/local_fuzzy_map.h"

namespace fuzzy_slam {

class MatchingAccumulator {
 public:
  // `layer`: Layer::OccupiedMean or Layer::OccupiedUnion (what registration
  // and loop matching read); throws std::invalid_argument for another.
  explicit MatchingAccumulator(Layer layer = Layer::OccupiedMean);

  // The evidence of one scan's local map (eqs. 5-6), as FuzzyGrid::integrate.
  void integrate(const LocalFuzzyMap& local);
  void clear();
  bool empty() const { return tiles_.empty(); }
  size_t memoryBytes() const;
  // Visit every cell of every tile, tile by tile: fn(ix, iy, value, seen),
  // the value FuzzyGrid::value(layer, ix, iy) gives after the same scans.
  template <typename Fn>
  void forEachCell(Fn&& fn) const {
    constexpr int S = FuzzyGrid::kTileSize;
    for (const auto& [key, t] : tiles_) {
      const int x0 = static_cast<int>(key >> 32) * S;
      const int y0 = static_cast<int32_t>(key & 0xffffffff) * S;
      for (int k = 0; k < Tile::kCells; ++k)
        fn(x0 + (k & (S - 1)), y0 + (k >> FuzzyGrid::kTileBits), t->value(k, mean_), t->seen[k]);
    }
  }

 private:
  struct Tile {
    static constexpr int kCells = FuzzyGrid::kTileSize * FuzzyGrid::kTileSize;
    // Mean: the summed shape factors and their count (FuzzyGrid's
    // occ_evidence, occ_count); union: `sum` holds the peak M_o. Made at the
    // tile's first obstacle evidence, as FuzzyGrid's obstacle fields: a tile
    // only free space crossed reads them as 0.
    struct Sums {
      float sum[kCells] = {}, count[kCells] = {};
    };
    std::unique_ptr<Sums> sums;
    Sums& makeSums();  // out of line: integration's loop stays small
    uint8_t seen[kCells] = {};
    float value(int k, bool mean) const {
      if (!sums) return 0.f;
      if (!mean) return sums->sum[k];
      return sums->count[k] > 0.f ? sums->sum[k] / sums->count[k] : 0.f;
    }
  };
  Tile* tileFor(int ix, int iy);

  bool mean_;
  std::unordered_map<int64_t, std::unique_ptr<Tile>> tiles_;
  int64_t last_key_ = 0;
  Tile* last_tile_ = nullptr;
};

}  // namespace fuzzy_slam
