// TileMask: a set of square tiles of 2^bits x 2^bits cells over a box of
// tiles, e.g. the FuzzyGrid tiles a redraw writes. It also answers whether a
// tile is marked or next to a marked one ("near"): a traversal that clips to
// the near tiles (LocalMapBuilder) misses no cell of a marked tile whatever
// the rounding of where its line crosses a tile's border; and, by a
// summed-area table, whether a box of cells lies in marked tiles only.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace fuzzy_slam {

// The cells [ix0, ix1] x [iy0, iy1].
struct CellBox {
  int ix0, iy0, ix1, iy1;
};
// The cells of size `res` within r of (x, y) along each axis.
inline CellBox cellsAround(double x, double y, double r, double res) {
  auto cell = [res](double v) { return static_cast<int>(std::floor(v / res)); };
  return {cell(x - r), cell(y - r), cell(x + r), cell(y + r)};
}

class TileMask {
 public:
  // Every tile of [tx0, tx1] x [ty0, ty1] marked but those of `unmarked`;
  // none outside.
  TileMask(int tile_bits, int tx0, int ty0, int tx1, int ty1,
           const std::vector<std::pair<int, int>>& unmarked);

  int tileBits() const { return bits_; }
  bool marked(int tx, int ty) const { return inside(tx, ty, 2) && marked_[index(tx, ty)] != 0; }
  // Marked, or one of its eight neighbours is.
  bool near(int tx, int ty) const {
    if (!inside(tx, ty, 1)) return false;
    const size_t k = index(tx, ty), w = width();
    return (marked_[k - w - 1] | marked_[k - w] | marked_[k - w + 1] | marked_[k - 1] | marked_[k] |
            marked_[k + 1] | marked_[k + w - 1] | marked_[k + w] | marked_[k + w + 1]) != 0;
  }
  // Whether a marked tile holds a cell of `b`, and whether marked tiles
  // hold all of them.
  bool anyMarked(const CellBox& b) const { return count(b) > 0; }
  bool allMarked(const CellBox& b) const;

 private:
  bool inside(int tx, int ty, int grow) const {
    return tx >= tx0_ - grow && tx <= tx1_ + grow && ty >= ty0_ - grow && ty <= ty1_ + grow;
  }
  // The flags cover the box grown by two tiles each way (unmarked), so that
  // near() reads a tile's neighbours without bounds checks.
  size_t width() const { return static_cast<size_t>(tx1_ - tx0_ + 5); }
  size_t index(int tx, int ty) const {
    return static_cast<size_t>(ty - ty0_ + 2) * width() + static_cast<size_t>(tx - tx0_ + 2);
  }
  // Marked tiles among those holding the cells (the box clamped to the mask's).
  int64_t count(const CellBox& b) const;
  int bits_, tx0_, ty0_, tx1_, ty1_;
  std::vector<uint8_t> marked_;  // row-major
  std::vector<int32_t> sums_;    // marked tiles below and left of each, (w + 1) x (h + 1)
};

}  // namespace fuzzy_slam
