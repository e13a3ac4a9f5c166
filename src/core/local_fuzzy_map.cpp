#include "fuzzy_slam/local_fuzzy_map.h"

#include <algorithm>
#include <climits>

namespace fuzzy_slam {

void LocalFuzzyMap::reset(double res) {
  reset(res, 0, 0, -1, -1);
}

void LocalFuzzyMap::reset(double res, int min_ix, int min_iy, int max_ix, int max_iy) {
  resolution = res;
  hits.clear();
  for (Tile* t : used_) std::fill(std::begin(t->cells), std::end(t->cells), LocalCell());
  used_.clear();
  index_.clear();
  pool_used_ = 0;
  last_ = nullptr;
  last_ix0_ = last_iy0_ = kNoTile;
  tx0_ = min_ix >> kTileBits, ty0_ = min_iy >> kTileBits;
  tw_ = max_ix >= min_ix ? (max_ix >> kTileBits) - tx0_ + 1 : 0;
  th_ = max_iy >= min_iy ? (max_iy >> kTileBits) - ty0_ + 1 : 0;
  table_.assign(static_cast<size_t>(tw_) * th_, nullptr);
}

LocalFuzzyMap::Tile* LocalFuzzyMap::newTile(int tx, int ty) {
  if (pool_used_ == pool_.size()) pool_.push_back(std::make_unique<Tile>());
  Tile* t = pool_[pool_used_++].get();
  t->tx = tx, t->ty = ty;
  used_.push_back(t);
  return t;
}

LocalCell& LocalFuzzyMap::atSlow(int ix, int iy) {
  const int tx = ix >> kTileBits, ty = iy >> kTileBits;  // arithmetic shift = floor
  const int64_t k = key(tx, ty);
  {
    const int a = tx - tx0_, b = ty - ty0_;
    if (a >= 0 && b >= 0 && a < tw_ && b < th_) {
      Tile*& slot = table_[static_cast<size_t>(b) * tw_ + a];
      if (!slot) slot = newTile(tx, ty);
      last_ = slot;
    } else {
      auto it = index_.find(k);
      if (it == index_.end()) it = index_.emplace(k, newTile(tx, ty)).first;
      last_ = it->second;
    }
    last_ix0_ = static_cast<int64_t>(tx) * kTileSize;
    last_iy0_ = static_cast<int64_t>(ty) * kTileSize;
  }
  return last_->cells[(iy & (kTileSize - 1)) * kTileSize + (ix & (kTileSize - 1))];
}

const LocalCell* LocalFuzzyMap::find(int ix, int iy) const {
  const int tx = ix >> kTileBits, ty = iy >> kTileBits;
  const int a = tx - tx0_, b = ty - ty0_;
  const Tile* t = nullptr;
  if (a >= 0 && b >= 0 && a < tw_ && b < th_) {
    t = table_[static_cast<size_t>(b) * tw_ + a];
  } else {
    auto it = index_.find(key(tx, ty));
    if (it != index_.end()) t = it->second;
  }
  return t ? &t->cells[(iy & (kTileSize - 1)) * kTileSize + (ix & (kTileSize - 1))] : nullptr;
}

void LocalFuzzyMap::unite(int ix, int iy, float occ, float spc, float shape) {
  LocalCell& c = at(ix, iy);
  c.occupied = std::max(c.occupied, occ);
  c.space = std::max(c.space, spc);
  c.occupied_shape = std::max(c.occupied_shape, shape >= 0 ? shape : (occ > 0 ? 1.f : 0.f));
}

bool LocalFuzzyMap::bounds(int& min_ix, int& min_iy, int& max_ix, int& max_iy) const {
  if (used_.empty()) return false;
  min_ix = min_iy = INT_MAX;
  max_ix = max_iy = INT_MIN;
  for (const Tile* t : used_) {
    min_ix = std::min(min_ix, t->tx * kTileSize),
    max_ix = std::max(max_ix, t->tx * kTileSize + kTileSize - 1);
    min_iy = std::min(min_iy, t->ty * kTileSize),
    max_iy = std::max(max_iy, t->ty * kTileSize + kTileSize - 1);
  }
  return true;
}

}  // namespace fuzzy_slam
