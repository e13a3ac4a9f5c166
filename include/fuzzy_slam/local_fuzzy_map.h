// LocalFuzzyMap: the local fuzzy maps M_o(t) and M_s(t) (eqs. 5-6) of one
// scan, rasterized on the global grid's lattice (same resolution and cell
// convention as FuzzyGrid) at the pose the scan was placed at.
//
// Stored sparsely in 32 x 32-cell tiles allocated where the readings reach:
// a scan's beams are thin lines, and a dense window around a long-range scan
// (a SICK sees 80 m) would be millions of cells, nearly all untouched. Tiles
// are kept between scans and only the used ones are cleared.
#pragma once

#include <cstdint>
#include <cstring>
#include <memory>
#include <unordered_map>
#include <vector>

#include "fuzzy_slam/pose2d.h"

namespace fuzzy_slam {

struct LocalCell {
  float occupied = 0.f;  // M_o
  float space = 0.f;     // M_s
  // The shape factor of eq. (2) without K, (1 - u^2)(1 - v^2), of the best
  // reading: the weight of the cell's occupied evidence, so that a far wall
  // (small K) counts as often-seen as a near one.
  float occupied_shape = 0.f;
  // The laser's evidence for the ternary map, per beam: readings ending in
  // the cell and beams crossing it before their end (see OccupancyRule).
  uint16_t hits = 0, passes = 0;
};

class LocalFuzzyMap {
 public:
  static constexpr int kTileBits = 5;
  static constexpr int kTileSize = 1 << kTileBits;

  double resolution = 0.05;
  Pose2D sensor_pose;  // where the sensor was (grid frame)
  // The readings' hit points (grid frame) with their confidence K(rho): the
  // sub-cell positions the global map keeps per cell for registration.
  struct Hit {
    Point2D p;
    float w;
  };
  std::vector<Hit> hits;

  // Empty the map (keeps the tiles' memory for the next scan). With a box of
  // cells the writes are expected in (the scan's reach), tiles inside it are
  // found through a table instead of a hash lookup; writes outside still work.
  void reset(double res);
  void reset(double res, int min_ix, int min_iy, int max_ix, int max_iy);

  // The cell (ix, iy), created when absent. Inline fast path: consecutive
  // writes of a beam mostly hit the tile of the previous one, found by the
  // cell's offsets from that tile's first cell (both below kTileSize).
  LocalCell& at(int ix, int iy) {
    const uint64_t cx = static_cast<uint64_t>(ix - last_ix0_),
                   cy = static_cast<uint64_t>(iy - last_iy0_);
    if ((cx | cy) < static_cast<uint64_t>(kTileSize)) return last_->cells[cy * kTileSize + cx];
    return atSlow(ix, iy);
  }
  // The cell or nullptr when never written.
  const LocalCell* find(int ix, int iy) const;
  float occupiedAt(int ix, int iy) const {
    const LocalCell* c = find(ix, iy);
    return c ? c->occupied : 0.f;
  }
  float spaceAt(int ix, int iy) const {
    const LocalCell* c = find(ix, iy);
    return c ? c->space : 0.f;
  }
  // Fuzzy union (eqs. 5-6 are unions over beams): cell-wise max. `shape`
  // defaults to 1 where occ > 0.
  void unite(int ix, int iy, float occ, float spc, float shape = -1.f);

  // Whether the n cells from `c` are as reset() left them, every byte zero
  // (no evidence, no readings): integration passes over such a run of a row
  // in one test instead of a test per cell (most of a used tile is untouched).
  static bool untouched(const LocalCell* c, int n) {
    static_assert(sizeof(LocalCell) == 3 * sizeof(float) + 2 * sizeof(uint16_t) &&
                      sizeof(LocalCell) % sizeof(uint64_t) == 0,
                  "a cell is whole 64-bit words, without padding");
    const unsigned char* p = reinterpret_cast<const unsigned char*>(c);
    uint64_t any = 0;
    for (size_t i = 0; i < n * sizeof(LocalCell); i += sizeof(uint64_t)) {
      uint64_t w;
      std::memcpy(&w, p + i, sizeof w);
      any |= w;
    }
    return any == 0;
  }
  // Visit every cell of the used tiles: fn(ix, iy, const LocalCell&).
  template <typename Fn>
  void forEachCell(Fn&& fn) const {
    forEachTile([&](int tx, int ty, const LocalCell* cells) {
      for (int cy = 0; cy < kTileSize; ++cy)
        for (int cx = 0; cx < kTileSize; ++cx)
          fn(tx * kTileSize + cx, ty * kTileSize + cy, cells[cy * kTileSize + cx]);
    });
  }
  // Visit every used tile: fn(tx, ty, cells) with the tile's cells, row-major,
  // cell (cx, cy) = (tx * kTileSize + cx, ty * kTileSize + cy).
  template <typename Fn>
  void forEachTile(Fn&& fn) const {
    for (const Tile* t : used_) fn(t->tx, t->ty, static_cast<const LocalCell*>(t->cells));
  }
  size_t tileCount() const { return used_.size(); }
  // Bounds of the used tiles (inclusive cell indices); false when empty.
  bool bounds(int& min_ix, int& min_iy, int& max_ix, int& max_iy) const;

 private:
  struct Tile {
    int tx = 0, ty = 0;
    LocalCell cells[kTileSize * kTileSize];
  };
  static int64_t key(int tx, int ty) {
    return (static_cast<int64_t>(tx) << 32) ^ static_cast<uint32_t>(ty);
  }

  Tile* newTile(int tx, int ty);
  LocalCell& atSlow(int ix, int iy);

  std::unordered_map<int64_t, Tile*> index_;  // tiles outside the table
  std::vector<Tile*> table_;                  // tiles of the expected box
  int tx0_ = 0, ty0_ = 0, tw_ = 0, th_ = 0;
  std::vector<Tile*> used_;
  std::vector<std::unique_ptr<Tile>> pool_;  // owns every tile ever made
  size_t pool_used_ = 0;
  // The last tile written and its first cell; with none, a first cell no
  // int cell index is within a tile of, so that at() takes atSlow().
  static constexpr int64_t kNoTile = INT64_MIN / 2;
  Tile* last_ = nullptr;
  int64_t last_ix0_ = kNoTile, last_iy0_ = kNoTile;
};

}  // namespace fuzzy_slam
