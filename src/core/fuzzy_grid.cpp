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

const FuzzyGrid::Tile::ObstacleFields FuzzyGrid::Tile::kNoObstacle{};

void FuzzyGrid::Tile::makeObstacleFields() {
  obstacle_fields = std::make_unique<ObstacleFields>();
}

FuzzyGrid::FuzzyGrid(double resolution, double unknown_level, HitPositions hits)
    : resolution_(resolution), unknown_(unknown_level), keep_hits_(hits == HitPositions::Kept) {}

int FuzzyGrid::cellIndex(double coord) const {
  return static_cast<int>(std::floor(coord / resolution_));
}

FuzzyGrid::Tile* FuzzyGrid::tileForSlow(int ix, int iy, bool create) {
  const int tx = floorDiv(ix, kTileBits), ty = floorDiv(iy, kTileBits);
  const int64_t key = tileKey(tx, ty);
  auto it = tiles_.find(key);
  if (it == tiles_.end()) {
    if (!create) return nullptr;
    it = tiles_.emplace(key, std::make_shared<Tile>()).first;
    if (tiles_.size() == 1) {
      min_tx_ = max_tx_ = tx;
      min_ty_ = max_ty_ = ty;
    } else {
      min_tx_ = std::min(min_tx_, tx), max_tx_ = std::max(max_tx_, tx);
      min_ty_ = std::min(min_ty_, ty), max_ty_ = std::max(max_ty_, ty);
    }
  }
  if (it->second.use_count() > 1) it->second = cloneTile(*it->second);
  last_key_ = key;
  last_tile_ = it->second.get();
  last_writable_ = true;
  return last_tile_;
}

std::shared_ptr<FuzzyGrid::Tile> FuzzyGrid::cloneTile(const Tile& t) {
  auto c = std::make_shared<Tile>();
  auto same = [](const auto& from, auto& to) { std::copy(std::begin(from), std::end(from), to); };
  same(t.space_peak, c->space_peak), same(t.space_evidence, c->space_evidence);
  same(t.pass_count, c->pass_count);
  if (t.obstacle_fields)
    c->obstacle_fields = std::make_unique<Tile::ObstacleFields>(*t.obstacle_fields);
  if (t.hits) c->hits = std::make_unique<Tile::HitSums>(*t.hits);
  return c;
}

const FuzzyGrid::Tile* FuzzyGrid::lookupTile(int64_t key) const {
  auto it = tiles_.find(key);
  if (it == tiles_.end()) return nullptr;
  last_key_ = key;
  last_tile_ = it->second.get();
  last_writable_ = it->second.use_count() == 1;
  return last_tile_;
}

std::optional<FuzzyGrid::Cell> FuzzyGrid::cell(int ix, int iy) const {
  const Tile* t = tileFor(ix, iy);
  if (!t) return std::nullopt;
  return t->get(cellOf(ix, iy));
}

void FuzzyGrid::integrate(const LocalFuzzyMap& local) {
  auto every = [](int, int) { return true; };
  integrateInto(local, every);
}

void FuzzyGrid::addHit(const Point2D& q, float w) {
  if (!keep_hits_) return;
  const int ix = cellIndex(q.x), iy = cellIndex(q.y);
  Tile* t = tileFor(ix, iy, true);
  if (!t->hits) t->hits = std::make_unique<Tile::HitSums>();
  const int k = cellOf(ix, iy);
  t->hits->w[k] += w;
  t->hits->x[k] += w * static_cast<float>(q.x - ix * resolution_);
  t->hits->y[k] += w * static_cast<float>(q.y - iy * resolution_);
}

void FuzzyGrid::setHit(Tile& t, int k, const Cell& c) {
  if (!t.hits) t.hits = std::make_unique<Tile::HitSums>();
  t.hits->w[k] = c.hit_w, t.hits->x[k] = c.hit_x, t.hits->y[k] = c.hit_y;
}

float FuzzyGrid::occupied(int ix, int iy) const {
  const Tile* t = tileFor(ix, iy);
  return t ? t->occupied(cellOf(ix, iy)) : 0.f;
}

float FuzzyGrid::space(int ix, int iy) const {
  const Tile* t = tileFor(ix, iy);
  return t ? t->space(cellOf(ix, iy)) : 0.f;
}

float FuzzyGrid::combined(int ix, int iy) const {
  return value(Layer::Combined, ix, iy);
}

float FuzzyGrid::value(Layer layer, int ix, int iy) const {
  const Tile* t = tileFor(ix, iy);
  return t ? t->value(layer, cellOf(ix, iy), unknown_) : unseenValue(layer);
}

ReadingCounts FuzzyGrid::readings(int ix, int iy) const {
  const Tile* t = tileFor(ix, iy);
  if (!t) return {};
  const int k = cellOf(ix, iy);
  return {t->obstacle().hit_count[k], t->pass_count[k]};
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
  return boundsWhere(
      [](const Tile& t, int k) { return (t.obstacle().hit_count[k] | t.pass_count[k]) != 0; },
      min_ix, min_iy, max_ix, max_iy);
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
  d.data.assign(static_cast<size_t>(d.width) * d.height, unseenValue(layer));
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
        for (int ix = x_lo; ix < x_hi; ++ix)
          d.at(ix - ix0, iy - iy0) = t.value(layer, cellOf(ix, iy), unknown_);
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

FuzzyGrid FuzzyGrid::copy() const {
  FuzzyGrid g(resolution_, unknown_, keep_hits_ ? HitPositions::Kept : HitPositions::Dropped);
  g.tiles_ = tiles_;
  g.min_tx_ = min_tx_, g.min_ty_ = min_ty_, g.max_tx_ = max_tx_, g.max_ty_ = max_ty_;
  last_writable_ = false;  // the cached tile is shared now
  return g;
}

size_t FuzzyGrid::memoryBytes() const {
  // Per tile its cells and shared_ptr control block, its hash node (key,
  // shared_ptr, link) and the allocator's headers of both; the bucket array;
  // the obstacle fields and hit sums a tile has, with their headers.
  constexpr size_t kNode = 4 * sizeof(void*) + 16 + 2 * 16;
  size_t parts = 0;
  for (const auto& kv : tiles_) {
    parts += kv.second->obstacle_fields ? sizeof(Tile::ObstacleFields) + 16 : 0;
    parts += kv.second->hits ? sizeof(Tile::HitSums) + 16 : 0;
  }
  return tiles_.size() * (sizeof(Tile) + kNode) + tiles_.bucket_count() * sizeof(void*) + parts +
         sizeof(*this);
}

GridWindow::GridWindow(const FuzzyGrid& grid, int min_ix, int min_iy, int max_ix, int max_iy,
                       Layer layer)
    : inv_res_(1.0 / grid.resolution()), res_(grid.resolution()) {
  using Fields = FuzzyGrid::Tile::ObstacleFields;
  float (Fields::*values)[FuzzyGrid::Tile::kCells];
  if (layer == Layer::OccupiedMean)
    values = &Fields::occ_mean;
  else if (layer == Layer::OccupiedUnion)
    values = &Fields::occ_peak;
  else
    throw std::invalid_argument("GridWindow reads Layer::OccupiedMean or Layer::OccupiedUnion");
  constexpr int B = FuzzyGrid::kTileBits;
  tx0_ = min_ix >> B, ty0_ = min_iy >> B;
  tw_ = std::max(0, (max_ix >> B) - tx0_ + 1), th_ = std::max(0, (max_iy >> B) - ty0_ + 1);
  tiles_.assign(static_cast<size_t>(tw_) * th_, nullptr);
  layer_.assign(tiles_.size(), FuzzyGrid::Tile::kNoObstacle.*values);
  for (int b = 0; b < th_; ++b)
    for (int a = 0; a < tw_; ++a) {
      auto it = grid.tiles_.find(FuzzyGrid::tileKey(tx0_ + a, ty0_ + b));
      if (it == grid.tiles_.end()) continue;
      tiles_[static_cast<size_t>(b) * tw_ + a] = it->second.get();
      layer_[static_cast<size_t>(b) * tw_ + a] = it->second->obstacle().*values;
    }
  constexpr int S = FuzzyGrid::kTileSize;
  if (static_cast<long>(tw_) * th_ * S * S <= kDenseCells) {
    dense_width_ = tw_ * S, dense_height_ = th_ * S;
    dense_.assign(static_cast<size_t>(dense_width_) * dense_height_, 0.f);
    for (int b = 0; b < th_; ++b)
      for (int a = 0; a < tw_; ++a) {
        if (!tiles_[static_cast<size_t>(b) * tw_ + a]) continue;
        for (int r = 0; r < S; ++r) {
          const float* row = layer_[static_cast<size_t>(b) * tw_ + a] + r * S;
          std::copy(row, row + S, &dense_[static_cast<size_t>(b * S + r) * dense_width_ + a * S]);
        }
      }
  }
  // u = 0 is the centre of the first column of the first tile.
  origin_u_ = 0.5 + tx0_ * FuzzyGrid::kTileSize;
  origin_v_ = 0.5 + ty0_ * FuzzyGrid::kTileSize;
}

double GridWindow::acrossTiles(double u, double v) const {
  // bilinearRead's floor and blend, each cell from its own tile: window cell
  // (i, j) is cell (i & (S - 1), j & (S - 1)) of the window's tile
  // (i >> kTileBits, j >> kTileBits).
  constexpr int S = FuzzyGrid::kTileSize, B = FuzzyGrid::kTileBits;
  auto at = [&](int i, int j) -> float {
    const unsigned a = static_cast<unsigned>(i >> B), b = static_cast<unsigned>(j >> B);
    if (a >= static_cast<unsigned>(tw_) || b >= static_cast<unsigned>(th_)) return 0.f;
    return layer_[static_cast<size_t>(b) * tw_ + a][(j & (S - 1)) * S + (i & (S - 1))];
  };
  // The floor of u, v (truncation, less one below an integer).
  int i = static_cast<int>(u), j = static_cast<int>(v);
  i -= u < i, j -= v < j;
  return bilinearBlend(at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1), u - i, v - j);
}

}  // namespace fuzzy_slam
