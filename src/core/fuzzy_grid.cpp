#include "fuzzy_slam/fuzzy_grid.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace fuzzy_slam {

namespace {
inline int floorDiv(int a, int bits) {
  return a >> bits;
}  // arithmetic shift = floor
}  // namespace

double DenseLayer::sampleBilinear(double x, double y, double outside) const {
  // Cell centres sit at (i + 0.5) * res: shift by half a cell so that u = 0
  // is the centre of column 0.
  const double u = x / resolution - 0.5 - ix0;
  const double v = y / resolution - 0.5 - iy0;
  const int cx = static_cast<int>(std::floor(u));
  const int cy = static_cast<int>(std::floor(v));
  if (cx < 0 || cy < 0 || cx + 1 >= width || cy + 1 >= height) return outside;
  return bilinearBlend(&data[static_cast<size_t>(cy) * width + cx], width, u - cx, v - cy);
}

FuzzyGrid::FuzzyGrid(double resolution, double unknown_level)
    : resolution_(resolution), unknown_(unknown_level) {}

int FuzzyGrid::cellIndex(double coord) const {
  return static_cast<int>(std::floor(coord / resolution_));
}

FuzzyGrid::Tile* FuzzyGrid::tileFor(int ix, int iy, bool create) {
  const int tx = floorDiv(ix, kTileBits), ty = floorDiv(iy, kTileBits);
  const int64_t key = tileKey(tx, ty);
  if (last_tile_ && key == last_key_) return last_tile_;
  auto it = tiles_.find(key);
  if (it == tiles_.end()) {
    if (!create) return nullptr;
    it = tiles_.emplace(key, std::make_unique<Tile>()).first;
    if (tiles_.size() == 1) {
      min_tx_ = max_tx_ = tx;
      min_ty_ = max_ty_ = ty;
    } else {
      min_tx_ = std::min(min_tx_, tx), max_tx_ = std::max(max_tx_, tx);
      min_ty_ = std::min(min_ty_, ty), max_ty_ = std::max(max_ty_, ty);
    }
  }
  last_key_ = key;
  last_tile_ = it->second.get();
  return last_tile_;
}

const FuzzyGrid::Tile* FuzzyGrid::lookupTile(int64_t key) const {
  auto it = tiles_.find(key);
  if (it == tiles_.end()) return nullptr;
  last_key_ = key;
  last_tile_ = it->second.get();
  return last_tile_;
}

std::optional<FuzzyGrid::Cell> FuzzyGrid::cell(int ix, int iy) const {
  const Tile* t = tileFor(ix, iy);
  if (!t) return std::nullopt;
  return t->get(cellOf(ix, iy));
}

void FuzzyGrid::integrate(const LocalFuzzyMap& local) {
  static_assert(kTileSize % LocalFuzzyMap::kTileSize == 0, "a local tile lies in one tile");
  constexpr int L = LocalFuzzyMap::kTileSize;
  local.forEachTile([&](int tx, int ty, const LocalCell* cells) {
    Tile* t = nullptr;  // created at the first cell with evidence
    for (int cy = 0; cy < L; ++cy)
      for (int cx = 0; cx < L; ++cx) {
        const LocalCell& l = cells[cy * L + cx];
        if (l.occupied <= 0.f && l.space <= 0.f && (l.hits | l.passes) == 0) continue;
        const int ix = tx * L + cx, iy = ty * L + cy;
        if (!t) t = tileFor(ix, iy, true);
        const int k = cellOf(ix, iy);
        t->addReadings(k, l.hits, l.passes);
        if (l.occupied > 0.f) {
          // Obstacle evidence overrides the free cone's sliver in the same cell.
          t->occ_peak[k] = std::max(t->occ_peak[k], l.occupied);
          t->occ_evidence[k] += l.occupied_shape;
          t->occ_count[k] += 1.f;
          t->occ_mean[k] = t->occ_evidence[k] / t->occ_count[k];
        } else {
          t->space_peak[k] = std::max(t->space_peak[k], l.space);
          t->space_evidence[k] += l.space;
        }
      }
  });
  for (const LocalFuzzyMap::Hit& h : local.hits) addHit(h.p, h.w);
}

void FuzzyGrid::addHit(const Point2D& q, float w) {
  const int ix = cellIndex(q.x), iy = cellIndex(q.y);
  Tile* t = tileFor(ix, iy, true);
  const int k = cellOf(ix, iy);
  t->hit_w[k] += w;
  t->hit_x[k] += w * static_cast<float>(q.x - ix * resolution_);
  t->hit_y[k] += w * static_cast<float>(q.y - iy * resolution_);
}

void FuzzyGrid::fuse(const FuzzyGrid& other, const Pose2D& pose) {
  if (other.tiles_.empty()) return;
  fuseHits(other, pose);
  const int x0 = other.min_tx_ * kTileSize, y0 = other.min_ty_ * kTileSize;
  const int x1 = (other.max_tx_ + 1) * kTileSize - 1, y1 = (other.max_ty_ + 1) * kTileSize - 1;
  // A table of the other grid's tiles: O(1) reads in the inner loop.
  const int tx0 = x0 >> kTileBits, ty0 = y0 >> kTileBits;
  const int tw = (x1 >> kTileBits) - tx0 + 1, th = (y1 >> kTileBits) - ty0 + 1;
  std::vector<const Tile*> table(static_cast<size_t>(tw) * th, nullptr);
  for (int b = 0; b < th; ++b)
    for (int a = 0; a < tw; ++a) {
      auto it = other.tiles_.find(tileKey(tx0 + a, ty0 + b));
      if (it != other.tiles_.end()) table[static_cast<size_t>(b) * tw + a] = it->second.get();
    }
  auto src = [&](int i, int j) -> CellRef {
    const int a = (i >> kTileBits) - tx0, b = (j >> kTileBits) - ty0;
    if (a < 0 || b < 0 || a >= tw || b >= th) return {};
    return {table[static_cast<size_t>(b) * tw + a], cellOf(i, j)};
  };
  // Each cell of this grid reads the other grid's cells (i, j), (i+1, j),
  // (i, j+1), (i+1, j+1) with (i, j) = floor of its centre's position there;
  // it is visited once, from the other grid's tile holding (i, j). Tiles
  // that are empty but have a non-empty neighbour at +x / +y still own the
  // cells on their border.
  const double r = other.resolution_;
  const Pose2D inv = pose.inverse();
  const double c = std::cos(inv.theta), s = std::sin(inv.theta);
  const double inv_r = 1.0 / r;
  const bool axis_aligned = inv.theta == 0.0;
  for (int b = -1; b < th; ++b)
    for (int a = -1; a < tw; ++a) {
      auto at = [&](int aa, int bb) {
        return aa >= 0 && bb >= 0 && aa < tw && bb < th && table[static_cast<size_t>(bb) * tw + aa];
      };
      if (!at(a, b) && !at(a + 1, b) && !at(a, b + 1) && !at(a + 1, b + 1)) continue;
      const int i0 = (tx0 + a) * kTileSize, j0 = (ty0 + b) * kTileSize;
      // The owned region of the other grid (metric), moved into this frame.
      const double ox0 = (i0 + 0.5) * r, oy0 = (j0 + 0.5) * r;
      const double ox1 = ox0 + kTileSize * r, oy1 = oy0 + kTileSize * r;
      double bx0 = 1e300, by0 = 1e300, bx1 = -1e300, by1 = -1e300;
      for (int k = 0; k < 4; ++k) {
        const Point2D q = pose.transform({k & 1 ? ox1 : ox0, k & 2 ? oy1 : oy0});
        bx0 = std::min(bx0, q.x), bx1 = std::max(bx1, q.x);
        by0 = std::min(by0, q.y), by1 = std::max(by1, q.y);
      }
      const int ix_lo = cellIndex(bx0) - 1, ix_hi = cellIndex(bx1) + 1;
      const Tile* own = at(a, b) ? table[static_cast<size_t>(b) * tw + a] : nullptr;
      const double du = c * resolution_ * inv_r, dv = s * resolution_ * inv_r;
      for (int iy = cellIndex(by0) - 1; iy <= cellIndex(by1) + 1; ++iy) {
        const double py = cellCentre(iy);
        // Bilinear read at each cell's centre, shared cell-centre convention;
        // u and v step linearly along the row.
        const double u0 = (inv.x + c * cellCentre(ix_lo) - s * py) * inv_r - 0.5;
        const double v0 = (inv.y + s * cellCentre(ix_lo) + c * py) * inv_r - 0.5;
        // The stretch of the row whose reads fall in the owned tile (a cell
        // of margin each side; the exact test below settles the edges).
        double t_lo = 0, t_hi = ix_hi - ix_lo;
        auto clip = [&](double w0, double dw, double lo, double hi) {
          if (std::abs(dw) < 1e-12) {
            if (w0 < lo - 1 || w0 > hi + 1) t_hi = -1;
            return;
          }
          double ta = (lo - 1 - w0) / dw, tb = (hi + 1 - w0) / dw;
          if (ta > tb) std::swap(ta, tb);
          t_lo = std::max(t_lo, ta), t_hi = std::min(t_hi, tb);
        };
        clip(u0, du, i0, i0 + kTileSize);
        clip(v0, dv, j0, j0 + kTileSize);
        if (t_hi < t_lo) continue;
        const int k0 = static_cast<int>(std::floor(t_lo)), k1 = static_cast<int>(std::ceil(t_hi));
        double u = u0 + k0 * du, v = v0 + k0 * dv;
        for (int ix = ix_lo + k0; ix <= ix_lo + k1; ++ix, u += du, v += dv) {
          // Without rotation, snap reads that are a rounding error away from
          // a cell centre, so that a whole-cell move copies cells exactly.
          double us = u, vs = v;
          if (axis_aligned) {
            const double ru = std::nearbyint(u), rv = std::nearbyint(v);
            if (std::abs(u - ru) < 1e-6) us = ru;
            if (std::abs(v - rv) < 1e-6) vs = rv;
          }
          int i = static_cast<int>(us), j = static_cast<int>(vs);  // floor, fast
          i -= us < i, j -= vs < j;
          if (i < i0 || j < j0 || i >= i0 + kTileSize || j >= j0 + kTileSize) continue;  // not ours
          const double fx = us - i, fy = vs - j;
          CellRef n[4];
          if (i < i0 + kTileSize - 1 && j < j0 + kTileSize - 1) {  // one tile (most reads)
            if (!own) continue;
            const int k00 = (j - j0) * kTileSize + (i - i0);
            n[0] = {own, k00};
            if (fx > 0) n[1] = {own, k00 + 1};
            if (fy > 0) n[2] = {own, k00 + kTileSize};
            if (fx > 0 && fy > 0) n[3] = {own, k00 + kTileSize + 1};
          } else {
            n[0] = src(i, j);
            if (fx > 0) n[1] = src(i + 1, j);
            if (fy > 0) n[2] = src(i, j + 1);
            if (fx > 0 && fy > 0) n[3] = src(i + 1, j + 1);
          }
          if (!n[0].t && !n[1].t && !n[2].t && !n[3].t) continue;
          const double w[4] = {(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy};
          // The evidences first: most reads of a submap's tiles fall on cells
          // it never saw, which need nothing else.
          double oe = 0, se = 0, hc = 0, pc = 0;
          for (int k = 0; k < 4; ++k)
            if (const Tile* t = n[k].t) {
              oe += w[k] * t->occ_evidence[n[k].k], se += w[k] * t->space_evidence[n[k].k];
              hc += w[k] * t->hits[n[k].k], pc += w[k] * t->passes[n[k].k];
            }
          if (hc + pc > 0)
            tileFor(ix, iy, true)->addReadings(cellOf(ix, iy), std::lround(hc), std::lround(pc));
          if (oe + se <= 0) continue;
          double op = 0, sp = 0, oc = 0;
          for (int k = 0; k < 4; ++k)
            if (const Tile* t = n[k].t)
              op += w[k] * t->occ_peak[n[k].k], sp += w[k] * t->space_peak[n[k].k],
                  oc += w[k] * t->occ_count[n[k].k];
          Tile* d = tileFor(ix, iy, true);
          const int q = cellOf(ix, iy);
          d->occ_peak[q] = std::max(d->occ_peak[q], static_cast<float>(op));
          d->space_peak[q] = std::max(d->space_peak[q], static_cast<float>(sp));
          d->occ_evidence[q] += static_cast<float>(oe);
          d->space_evidence[q] += static_cast<float>(se);
          // Counts resample like the evidence, so the fused mean is the
          // resampling-weighted mean of the submaps' views.
          d->occ_count[q] += static_cast<float>(oc);
          if (d->occ_count[q] > 0.f) d->occ_mean[q] = d->occ_evidence[q] / d->occ_count[q];
        }
      }
    }
}

void FuzzyGrid::fuseHits(const FuzzyGrid& other, const Pose2D& pose) {
  // Each cell's mean hit moves as a point with the cell's total weight.
  for (const auto& [key, tile] : other.tiles_) {
    const int tx = static_cast<int>(key >> 32), ty = static_cast<int32_t>(key & 0xffffffff);
    for (int k = 0; k < Tile::kCells; ++k) {
      const float w = tile->hit_w[k];
      if (!(w > 0.f)) continue;
      const int i = tx * kTileSize + (k & (kTileSize - 1)), j = ty * kTileSize + (k >> kTileBits);
      const Point2D m{i * other.resolution_ + tile->hit_x[k] / w,
                      j * other.resolution_ + tile->hit_y[k] / w};
      addHit(pose.transform(m), w);
    }
  }
}

static inline float occOf(const FuzzyGrid::Cell& c) {
  const float e = c.occ_evidence + c.space_evidence;
  return e > 0.f ? c.occ_peak * c.occ_evidence / e : 0.f;
}
static inline float spaceOf(const FuzzyGrid::Cell& c) {
  const float e = c.occ_evidence + c.space_evidence;
  return e > 0.f ? c.space_peak * c.space_evidence / e : 0.f;
}

float FuzzyGrid::occupied(int ix, int iy) const {
  const std::optional<Cell> c = cell(ix, iy);
  return c ? occOf(*c) : 0.f;
}

float FuzzyGrid::space(int ix, int iy) const {
  const std::optional<Cell> c = cell(ix, iy);
  return c ? spaceOf(*c) : 0.f;
}

float FuzzyGrid::combined(int ix, int iy) const {
  const std::optional<Cell> c = cell(ix, iy);
  const float o = c ? occOf(*c) : 0.f, s = c ? spaceOf(*c) : 0.f;
  // Eq. (7)
  return std::min(std::max(static_cast<float>(unknown_), o), 1.f - s);
}

float FuzzyGrid::value(Layer layer, int ix, int iy) const {
  switch (layer) {
    case Layer::Occupied:
      return occupied(ix, iy);
    case Layer::Space:
      return space(ix, iy);
    case Layer::Combined:
      return combined(ix, iy);
    case Layer::Known:
      return known(ix, iy) ? 1.f : 0.f;
    case Layer::OccupiedUnion:
      return peakAt(ix, iy);
    case Layer::OccupiedMean:
      return meanAt(ix, iy);
  }
  return 0.f;
}

ReadingCounts FuzzyGrid::readings(int ix, int iy) const {
  const Tile* t = tileFor(ix, iy);
  if (!t) return {};
  const int k = cellOf(ix, iy);
  return {t->hits[k], t->passes[k]};
}

bool FuzzyGrid::known(int ix, int iy) const {
  const Tile* t = tileFor(ix, iy);
  return t && t->known(cellOf(ix, iy));
}

double FuzzyGrid::sample(Layer layer, double x, double y, Interpolation interp) const {
  if (interp == Interpolation::Nearest) return value(layer, cellIndex(x), cellIndex(y));
  return bilinearRead(x / resolution_ - 0.5, y / resolution_ - 0.5,
                      [&](int i, int j) { return value(layer, i, j); });
}

double FuzzyGrid::sample(Layer layer, const Pose2D& pose, const Point2D& p,
                         Interpolation interp) const {
  const Point2D q = pose.transform(p);
  return sample(layer, q.x, q.y, interp);
}

bool FuzzyGrid::bounds(int& min_ix, int& min_iy, int& max_ix, int& max_iy) const {
  return boundsWhere([](const Tile& t, int k) { return t.known(k); }, min_ix, min_iy, max_ix,
                     max_iy);
}

bool FuzzyGrid::readingBounds(int& min_ix, int& min_iy, int& max_ix, int& max_iy) const {
  return boundsWhere([](const Tile& t, int k) { return (t.hits[k] | t.passes[k]) != 0; }, min_ix,
                     min_iy, max_ix, max_iy);
}

template <typename Pred>
bool FuzzyGrid::boundsWhere(Pred pred, int& min_ix, int& min_iy, int& max_ix, int& max_iy) const {
  if (tiles_.empty()) return false;
  // Tight bounds: scan the border tiles' cells once (cheap: reads only).
  min_ix = min_iy = INT32_MAX;
  max_ix = max_iy = INT32_MIN;
  for (const auto& kv : tiles_) {
    const int tx = static_cast<int>(kv.first >> 32);
    const int ty = static_cast<int32_t>(kv.first & 0xffffffff);
    const Tile& t = *kv.second;
    for (int cy = 0; cy < kTileSize; ++cy)
      for (int cx = 0; cx < kTileSize; ++cx) {
        if (!pred(t, cy * kTileSize + cx)) continue;
        const int ix = tx * kTileSize + cx, iy = ty * kTileSize + cy;
        min_ix = std::min(min_ix, ix), max_ix = std::max(max_ix, ix);
        min_iy = std::min(min_iy, iy), max_iy = std::max(max_iy, iy);
      }
  }
  return min_ix <= max_ix;
}

DenseLayer FuzzyGrid::crop(Layer layer, int ix0, int iy0, int width, int height) const {
  DenseLayer d;
  d.ix0 = ix0, d.iy0 = iy0, d.width = std::max(width, 0), d.height = std::max(height, 0);
  d.resolution = resolution_;
  const float fill = layer == Layer::Combined ? static_cast<float>(unknown_) : 0.f;
  d.data.assign(static_cast<size_t>(d.width) * d.height, fill);
  // Walk tile by tile so each tile is looked up once.
  for (int ty = floorDiv(iy0, kTileBits); ty <= floorDiv(iy0 + d.height - 1, kTileBits); ++ty)
    for (int tx = floorDiv(ix0, kTileBits); tx <= floorDiv(ix0 + d.width - 1, kTileBits); ++tx) {
      auto it = tiles_.find(tileKey(tx, ty));
      if (it == tiles_.end()) continue;
      const Tile& t = *it->second;
      const int y_lo = std::max(iy0, ty * kTileSize),
                y_hi = std::min(iy0 + d.height, (ty + 1) * kTileSize);
      const int x_lo = std::max(ix0, tx * kTileSize),
                x_hi = std::min(ix0 + d.width, (tx + 1) * kTileSize);
      for (int iy = y_lo; iy < y_hi; ++iy)
        for (int ix = x_lo; ix < x_hi; ++ix) {
          const Cell c = t.get(cellOf(ix, iy));
          float v;
          switch (layer) {
            case Layer::Occupied:
              v = occOf(c);
              break;
            case Layer::Space:
              v = spaceOf(c);
              break;
            case Layer::Known:
              v = c.occ_evidence + c.space_evidence > 0.f ? 1.f : 0.f;
              break;
            case Layer::OccupiedUnion:
              v = c.occ_peak;
              break;
            case Layer::OccupiedMean:
              v = c.occ_mean;
              break;
            default:  // eq. (7); an unseen cell gives u, like the fill
              v = std::min(std::max(static_cast<float>(unknown_), occOf(c)), 1.f - spaceOf(c));
          }
          d.at(ix - ix0, iy - iy0) = v;
        }
    }
  return d;
}

DenseLayer FuzzyGrid::cropAll(Layer layer) const {
  int x0, y0, x1, y1;
  if (!bounds(x0, y0, x1, y1)) {
    DenseLayer d;
    d.resolution = resolution_;
    return d;
  }
  return crop(layer, x0, y0, x1 - x0 + 1, y1 - y0 + 1);
}

void FuzzyGrid::clear() {
  tiles_.clear();
  last_tile_ = nullptr;
  min_tx_ = min_ty_ = 0;
  max_tx_ = max_ty_ = -1;
}

size_t FuzzyGrid::memoryBytes() const {
  return tiles_.size() * (sizeof(Tile) + sizeof(void*) * 4) + sizeof(*this);
}

GridWindow::GridWindow(const FuzzyGrid& grid, int min_ix, int min_iy, int max_ix, int max_iy,
                       Layer layer)
    : inv_res_(1.0 / grid.resolution()), res_(grid.resolution()) {
  if (layer == Layer::OccupiedMean)
    values_ = &FuzzyGrid::Tile::occ_mean;
  else if (layer == Layer::OccupiedUnion)
    values_ = &FuzzyGrid::Tile::occ_peak;
  else
    throw std::invalid_argument("GridWindow reads Layer::OccupiedMean or Layer::OccupiedUnion");
  constexpr int B = FuzzyGrid::kTileBits;
  tx0_ = min_ix >> B, ty0_ = min_iy >> B;
  tw_ = std::max(0, (max_ix >> B) - tx0_ + 1), th_ = std::max(0, (max_iy >> B) - ty0_ + 1);
  tiles_.assign(static_cast<size_t>(tw_) * th_, nullptr);
  for (int b = 0; b < th_; ++b)
    for (int a = 0; a < tw_; ++a) {
      auto it = grid.tiles_.find(FuzzyGrid::tileKey(tx0_ + a, ty0_ + b));
      if (it != grid.tiles_.end()) tiles_[static_cast<size_t>(b) * tw_ + a] = it->second.get();
    }
  constexpr int S = FuzzyGrid::kTileSize;
  if (static_cast<long>(tw_) * th_ * S * S <= kDenseCells) {
    dense_width_ = tw_ * S, dense_height_ = th_ * S;
    dense_.assign(static_cast<size_t>(dense_width_) * dense_height_, 0.f);
    for (int b = 0; b < th_; ++b)
      for (int a = 0; a < tw_; ++a) {
        const FuzzyGrid::Tile* t = tiles_[static_cast<size_t>(b) * tw_ + a];
        if (!t) continue;
        for (int r = 0; r < S; ++r) {
          const float* row = &(t->*values_)[r * S];
          std::copy(row, row + S, &dense_[static_cast<size_t>(b * S + r) * dense_width_ + a * S]);
        }
      }
  }
  // u = 0 is the centre of the first column of the first tile.
  origin_u_ = 0.5 + tx0_ * FuzzyGrid::kTileSize;
  origin_v_ = 0.5 + ty0_ * FuzzyGrid::kTileSize;
}

double GridWindow::acrossTiles(double u, double v) const {
  const int di = tx0_ * FuzzyGrid::kTileSize, dj = ty0_ * FuzzyGrid::kTileSize;
  return bilinearRead(u, v, [&](int i, int j) { return value(i + di, j + dj); });
}

}  // namespace fuzzy_slam
