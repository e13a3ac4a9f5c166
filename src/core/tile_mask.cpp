#include "fuzzy_slam/tile_mask.h"

#include <algorithm>

namespace fuzzy_slam {

TileMask::TileMask(int tile_bits, int tx0, int ty0, int tx1, int ty1,
                   const std::vector<std::pair<int, int>>& unmarked)
    : bits_(tile_bits),
      tx0_(tx0),
      ty0_(ty0),
      tx1_(std::max(tx1, tx0 - 1)),
      ty1_(std::max(ty1, ty0 - 1)) {
  marked_.assign(width() * static_cast<size_t>(ty1_ - ty0_ + 5), 0);
  for (int ty = ty0_; ty <= ty1_; ++ty)
    std::fill_n(marked_.begin() + static_cast<std::ptrdiff_t>(index(tx0_, ty)), tx1_ - tx0_ + 1,
                uint8_t{1});
  for (const auto& [tx, ty] : unmarked)
    if (inside(tx, ty, 0)) marked_[index(tx, ty)] = 0;
  const int w = tx1_ - tx0_ + 1, h = ty1_ - ty0_ + 1;
  sums_.assign(static_cast<size_t>(w + 1) * (h + 1), 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      sums_[static_cast<size_t>(y + 1) * (w + 1) + x + 1] =
          marked_[index(tx0_ + x, ty0_ + y)] + sums_[static_cast<size_t>(y + 1) * (w + 1) + x] +
          sums_[static_cast<size_t>(y) * (w + 1) + x + 1] -
          sums_[static_cast<size_t>(y) * (w + 1) + x];
}

int64_t TileMask::count(const CellBox& b) const {
  const int x0 = std::max(b.ix0 >> bits_, tx0_) - tx0_, y0 = std::max(b.iy0 >> bits_, ty0_) - ty0_;
  const int x1 = std::min(b.ix1 >> bits_, tx1_) - tx0_, y1 = std::min(b.iy1 >> bits_, ty1_) - ty0_;
  if (x0 > x1 || y0 > y1) return 0;
  const size_t w = static_cast<size_t>(tx1_ - tx0_ + 2);
  auto at = [&](int x, int y) { return static_cast<int64_t>(sums_[y * w + x]); };
  return at(x1 + 1, y1 + 1) - at(x0, y1 + 1) - at(x1 + 1, y0) + at(x0, y0);
}

bool TileMask::allMarked(const CellBox& b) const {
  const int64_t tiles = (static_cast<int64_t>(b.ix1 >> bits_) - (b.ix0 >> bits_) + 1) *
                        (static_cast<int64_t>(b.iy1 >> bits_) - (b.iy0 >> bits_) + 1);
  return count(b) == tiles;
}

}  // namespace fuzzy_slam
