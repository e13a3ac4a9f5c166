#include "fuzzy_slam/match_pyramid.h"

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <cstring>

#include "fuzzy_slam/scan_registration.h"

namespace fuzzy_slam {

namespace {
// Empty cells around each level (MatchPyramid::score clamps onto them).
constexpr int kBorder = 1;
// ceil(255 v) for v in [0, 1]: rounding up keeps the bound.
uint8_t quantizeUp(float v) {
  const float q = std::ceil(std::min(v, 1.f) * 255.f);
  return static_cast<uint8_t>(std::max(q, 0.f));
}
}  // namespace

MatchPyramid::MatchPyramid(const FuzzyGrid& grid, int min_ix, int min_iy, int max_ix, int max_iy,
                           int levels, Layer layer)
    : res_(grid.resolution()), fine_(grid, min_ix, min_iy, max_ix, max_iy, layer) {
  if (levels < 1) return;
  coarse_.resize(static_cast<size_t>(levels));
  // The cells of the grid's tiles in the window.
  constexpr int S = FuzzyGrid::kTileSize;
  int x0 = INT32_MAX, y0 = INT32_MAX, x1 = INT32_MIN, y1 = INT32_MIN;
  fine_.forEachTile([&](int ix, int iy, const float*) {
    x0 = std::min(x0, ix), y0 = std::min(y0, iy);
    x1 = std::max(x1, ix + S - 1), y1 = std::max(y1, iy + S - 1);
  });
  if (x0 > x1) x0 = y0 = x1 = y1 = 0;
  // Level 1 from the grid: cell I takes every grid cell ix in [2I - 1, 2I + 2],
  // so cell ix goes to I in [(ix - 1) >> 1, (ix + 1) >> 1] (likewise in y).
  Level& l1 = coarse_[0];
  l1.I0 = ((x0 - 1) >> 1) - kBorder, l1.J0 = ((y0 - 1) >> 1) - kBorder;
  l1.width = ((x1 + 1) >> 1) + kBorder - l1.I0 + 1;
  l1.height = ((y1 + 1) >> 1) + kBorder - l1.J0 + 1;
  l1.cells.assign(static_cast<size_t>(l1.width) * l1.height, 0);
  fine_.forEachTile([&](int tx, int ty, const float* values) {
    for (int r = 0; r < S; ++r)
      for (int c = 0; c < S; ++c) {
        const float v = values[r * S + c];
        if (!(v > 0.f)) continue;
        const int ix = tx + c, iy = ty + r;
        const uint8_t q = quantizeUp(v);
        for (int J = (iy - 1) >> 1; J <= (iy + 1) >> 1; ++J)
          for (int I = (ix - 1) >> 1; I <= (ix + 1) >> 1; ++I) {
            uint8_t& cell = l1.cells[static_cast<size_t>(J - l1.J0) * l1.width + (I - l1.I0)];
            cell = std::max(cell, q);
          }
      }
  });
  // Level k from level k - 1: cells 2I and 2I + 1 cover [2^k I - 1, 2^k (I + 1)]
  // between them, the block of cell I with its rim.
  for (int k = 1; k < levels; ++k) {
    const Level& f = coarse_[k - 1];
    Level& c = coarse_[k];
    c.I0 = (f.I0 >> 1) - kBorder, c.J0 = (f.J0 >> 1) - kBorder;
    c.width = ((f.I0 + f.width - 1) >> 1) + kBorder - c.I0 + 1;
    c.height = ((f.J0 + f.height - 1) >> 1) + kBorder - c.J0 + 1;
    c.cells.assign(static_cast<size_t>(c.width) * c.height, 0);
    for (int j = 0; j < f.height; ++j) {
      const int J = ((f.J0 + j) >> 1) - c.J0;
      for (int i = 0; i < f.width; ++i) {
        const int I = ((f.I0 + i) >> 1) - c.I0;
        uint8_t& dst = c.cells[static_cast<size_t>(J) * c.width + I];
        dst = std::max(dst, f.cells[static_cast<size_t>(j) * f.width + i]);
      }
    }
  }
}

double MatchPyramid::value(int level, int I, int J) const {
  const Level& l = coarse_.at(static_cast<size_t>(level - 1));
  const int i = I - l.I0, j = J - l.J0;
  if (i < 0 || j < 0 || i >= l.width || j >= l.height) return 0.0;
  return l.cells[static_cast<size_t>(j) * l.width + i] / 255.0;
}

double MatchPyramid::read(int level, double x, double y) const {
  const double inv = 1.0 / cellSize(level);
  return value(level, static_cast<int>(std::floor(x * inv)), static_cast<int>(std::floor(y * inv)));
}

MatchPyramid::Points MatchPyramid::prepare(const std::vector<WeightedPoint>& points) {
  Points p;
  p.fine = OverlapPoints(points);
  for (const WeightedPoint& wp : points) {
    p.x.push_back(static_cast<float>(wp.p.x));
    p.y.push_back(static_cast<float>(wp.p.y));
    p.w.push_back(wp.w);
  }
  return p;
}

std::array<float, 4> MatchPyramid::inCells(int level, const Pose2D& pose) const {
  const Level& l = coarse_.at(static_cast<size_t>(level - 1));
  const double inv = 1.0 / cellSize(level);
  return {static_cast<float>(std::cos(pose.theta) * inv),
          static_cast<float>(std::sin(pose.theta) * inv), static_cast<float>(pose.x * inv - l.I0),
          static_cast<float>(pose.y * inv - l.J0)};
}

namespace {
// The sum over the points of their weight times `read(cell)`, the level's
// value at the cell (index into its row-major cells) each lands on at a pose
// (`in_cells`: MatchPyramid::inCells), clamped onto [0, hi_u] x [0, hi_v].
// With unit weights it sums in integers: the same sum exactly (whole numbers
// below 2^24) without the float adds' dependency chain.
template <class Read>
double weightedSum(const MatchPyramid::Points& points, const std::array<float, 4>& in_cells,
                   float hi_u, float hi_v, int width, Read&& read) {
  const auto [c, s, tx, ty] = in_cells;
  const float *px = points.x.data(), *py = points.y.data(), *pw = points.w.data();
  const size_t n = points.x.size();
  const bool unit = points.fine.unit_weights;  // the scores sum in integers
  int isum = 0;
  float fsum = 0.f;
  auto add = [&](size_t k, int cell) {
    if (unit)
      isum += read(cell);
    else
      fsum += pw[k] * read(cell);
  };
  size_t k = 0;
#if defined(__GNUC__)
  // Four points at a time, each lane the scalar code's operations in its
  // order (the same floats, bit for bit); the reads stay scalar.
  using F4 = float __attribute__((vector_size(16)));
  using I4 = int __attribute__((vector_size(16)));
  const F4 zero = {0.f, 0.f, 0.f, 0.f}, hu = zero + hi_u, hv = zero + hi_v;
  for (; k + 4 <= n; k += 4) {
    F4 x, y;
    std::memcpy(&x, px + k, sizeof x);
    std::memcpy(&y, py + k, sizeof y);
    F4 u = tx + c * x - s * y, v = ty + s * x + c * y;
    u = u > zero ? u : zero, v = v > zero ? v : zero;
    u = hu < u ? hu : u, v = hv < v ? hv : v;
    const I4 cell = __builtin_convertvector(v, I4) * width + __builtin_convertvector(u, I4);
    for (int j = 0; j < 4; ++j) add(k + j, cell[j]);
  }
#endif
  for (; k < n; ++k) {
    float u = tx + c * px[k] - s * py[k], v = ty + s * px[k] + c * py[k];
    u = u > 0.f ? u : 0.f, v = v > 0.f ? v : 0.f;
    u = hi_u < u ? hi_u : u, v = hi_v < v ? hi_v : v;
    add(k, static_cast<int>(v) * width + static_cast<int>(u));
  }
  return unit ? isum : fsum;
}
}  // namespace

double MatchPyramid::score(int level, const Points& points, const Pose2D& pose) const {
  if (level == 0) return ScanRegistration::overlapScore(points.fine, fine_, pose);
  if (!(points.fine.weight_sum > 0)) return 0.0;
  const Level& l = coarse_.at(static_cast<size_t>(level - 1));
  const int width = l.width;
  const uint8_t* cells = l.cells.data();
  // The outermost cells of a level are empty (kBorder): a point beyond the
  // level is clamped onto them.
  const double num =
      weightedSum(points, inCells(level, pose), static_cast<float>(width - 1),
                  static_cast<float>(l.height - 1), width, [&](int i) -> int { return cells[i]; });
  return num / (255.0 * points.fine.weight_sum);
}

double MatchPyramid::regionScore(int level, const Points& points, const Pose2D& pose) const {
  if (!(points.fine.weight_sum > 0)) return 0.0;
  const Level& l = coarse_.at(static_cast<size_t>(level - 1));
  const int width = l.width;
  const uint8_t* cells = l.cells.data();
  // Clamped so that the 2 x 2 cells lie inside: beyond the level that reads
  // an inner cell, a looser bound, still a bound.
  const double num =
      weightedSum(points, inCells(level, pose), static_cast<float>(width - 2),
                  static_cast<float>(l.height - 2), width, [&](int i) -> int {
                    const uint8_t* p = cells + i;
                    return std::max(std::max(p[0], p[1]), std::max(p[width], p[width + 1]));
                  });
  return num / (255.0 * points.fine.weight_sum);
}

}  // namespace fuzzy_slam
