#include "fuzzy_slam/matching_layer.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

namespace fuzzy_slam {

uint8_t MatchingLayer::encode(float v) {
  // Rounded half up: 254 v + 0.5 is exact in double, so this is lround's.
  const double x = 254.0 * std::clamp(static_cast<double>(v), 0.0, 1.0);
  return static_cast<uint8_t>(1 + static_cast<int>(x + 0.5));
}

MatchingLayer::MatchingLayer(const FuzzyGrid& grid, Layer layer) {
  fill([&](auto&& fn) { grid.forEachCell(layer, fn); });
}

MatchingLayer::MatchingLayer(const MatchingAccumulator& open) {
  fill([&](auto&& fn) { open.forEachCell(fn); });
}

template <typename ForEachCell>
void MatchingLayer::fill(ForEachCell&& forEachCell) {
  constexpr int S = FuzzyGrid::kTileSize;
  std::map<std::pair<int, int>, size_t> index;  // (ty, tx) -> tile
  // forEachCell visits a tile's cells together: one lookup a tile, not a cell.
  int last_tx = 0, last_ty = 0;
  Tile* last = nullptr;
  forEachCell([&](int ix, int iy, float v, bool known) {
    if (!known) return;
    const int tx = ix >> FuzzyGrid::kTileBits, ty = iy >> FuzzyGrid::kTileBits;
    if (!last || tx != last_tx || ty != last_ty) {
      auto [it, added] = index.emplace(std::make_pair(ty, tx), tiles_.size());
      if (added) tiles_.push_back(Tile{tx, ty, {}});
      last = &tiles_[it->second], last_tx = tx, last_ty = ty;
    }
    last->code[(iy & (S - 1)) * S + (ix & (S - 1))] = encode(v);
    ++seen_;
  });
  std::vector<Tile> sorted;
  sorted.reserve(tiles_.size());
  for (const auto& kv : index) sorted.push_back(tiles_[kv.second]);
  tiles_ = std::move(sorted);
  tiles_.shrink_to_fit();
}

void MatchingLayer::expand(FuzzyGrid& out) const {
  out.clear();
  constexpr int S = FuzzyGrid::kTileSize;
  for (const Tile& t : tiles_)
    for (int k = 0; k < S * S; ++k) {
      if (!t.code[k]) continue;
      const float v = decode(t.code[k]);
      FuzzyGrid::Cell c;
      c.occ_mean = c.occ_peak = c.occ_evidence = v;
      c.space_evidence = 1.f - v;  // seen: the evidences add up to 1
      c.occ_count = 1.f;
      out.setCell(t.tx * S + (k % S), t.ty * S + (k / S), c);
    }
}

float MatchingLayer::value(int ix, int iy) const {
  constexpr int S = FuzzyGrid::kTileSize;
  const int tx = ix >> FuzzyGrid::kTileBits, ty = iy >> FuzzyGrid::kTileBits;
  auto it = std::lower_bound(
      tiles_.begin(), tiles_.end(), std::make_pair(ty, tx),
      [](const Tile& a, const std::pair<int, int>& b) { return std::make_pair(a.ty, a.tx) < b; });
  if (it == tiles_.end() || it->tx != tx || it->ty != ty) return -1.f;
  const uint8_t c = it->code[(iy & (S - 1)) * S + (ix & (S - 1))];
  return c ? decode(c) : -1.f;
}

}  // namespace fuzzy_slam
