#include "fuzzy_slam/matching_accumulator.h"

#include <algorithm>
#include <stdexcept>

namespace fuzzy_slam {

MatchingAccumulator::MatchingAccumulator(Layer layer) : mean_(layer == Layer::OccupiedMean) {
  if (layer != Layer::OccupiedMean && layer != Layer::OccupiedUnion)
    throw std::invalid_argument(
        "a matching layer is Layer::OccupiedMean or Layer::OccupiedUnion (what registration "
        "reads)");
}

MatchingAccumulator::Tile::Sums& MatchingAccumulator::Tile::makeSums() {
  sums = std::make_unique<Sums>();
  return *sums;
}

void MatchingAccumulator::clear() {
  tiles_.clear();
  last_tile_ = nullptr;
}

MatchingAccumulator::Tile* MatchingAccumulator::tileFor(int ix, int iy) {
  const int64_t key = FuzzyGrid::tileKey(ix >> FuzzyGrid::kTileBits, iy >> FuzzyGrid::kTileBits);
  if (last_tile_ && key == last_key_) return last_tile_;
  std::unique_ptr<Tile>& t = tiles_[key];
  if (!t) t = std::make_unique<Tile>();
  last_key_ = key;
  last_tile_ = t.get();
  return last_tile_;
}

void MatchingAccumulator::integrate(const LocalFuzzyMap& local) {
  constexpr int L = LocalFuzzyMap::kTileSize, S = FuzzyGrid::kTileSize;
  constexpr int B = L < S ? L : S;  // a block of a local tile inside one tile
  static_assert(L % B == 0 && S % B == 0, "local and global tiles nest");
  local.forEachTile([&](int tx, int ty, const LocalCell* cells) {
    for (int by = 0; by < L; by += B)
      for (int bx = 0; bx < L; bx += B) {
        Tile* t = nullptr;  // made at the first cell with evidence, as FuzzyGrid's
        for (int cy = by; cy < by + B; ++cy) {
          if (LocalFuzzyMap::untouched(cells + cy * L + bx, B)) continue;
          for (int cx = bx; cx < bx + B; ++cx) {
            const LocalCell& l = cells[cy * L + cx];
            // FuzzyGrid: obstacle evidence (its shape factor) overrides the
            // free cone's in the same cell; seen once either evidence is > 0.
            if (l.occupied <= 0.f && l.space <= 0.f) continue;
            const int ix = tx * L + cx, iy = ty * L + cy;
            if (!t) t = tileFor(ix, iy);
            const int k = (iy & (S - 1)) * S + (ix & (S - 1));
            if (l.occupied > 0.f) {
              Tile::Sums& o = t->sums ? *t->sums : t->makeSums();
              if (mean_) {
                o.sum[k] += l.occupied_shape;
                o.count[k] += 1.f;
              } else {
                o.sum[k] = std::max(o.sum[k], l.occupied);
              }
              t->seen[k] |= l.occupied_shape > 0.f;
            } else {
              t->seen[k] = 1;
            }
          }
        }
      }
  });
}

size_t MatchingAccumulator::memoryBytes() const {
  size_t sums = 0;
  for (const auto& kv : tiles_) sums += kv.second->sums ? sizeof(Tile::Sums) : 0;
  return sizeof(*this) + tiles_.size() * (sizeof(Tile) + sizeof(int64_t) + 2 * sizeof(void*)) +
         tiles_.bucket_count() * sizeof(void*) + sums;
}

}  // namespace fuzzy_slam
