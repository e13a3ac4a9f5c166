// FuzzyGrid: the global fuzzy map. Per cell it keeps the occupied confidence
// mu_o and the space confidence mu_s of the paper, on a sparse set of small
// square tiles so that it grows in every direction and its memory follows the
// area seen, not a bounding box fixed in advance (a long free ray touches
// many tiles only along a line: small tiles hold few cells nobody saw).
//
// Cell convention (used by writing AND by reading: a half-cell slip between
// the two is a registration bias): cell (i, j) covers [i*res, (i+1)*res) x
// [j*res, (j+1)*res) and its centre is ((i+0.5)*res, (j+0.5)*res).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <unordered_map>
#include <vector>

#include "fuzzy_slam/local_fuzzy_map.h"
#include "fuzzy_slam/occupancy_rule.h"
#include "fuzzy_slam/pose2d.h"
#include "fuzzy_slam/space_codes.h"

namespace fuzzy_slam {

// Known: 1 where the cell has any evidence, 0 where it was never seen.
// OccupiedUnion: the max-union over time of M_o (eq. 5 over time), before the
// evidence weighting.
// OccupiedMean: the mean, over the scans that gave the cell obstacle
// evidence, of their shape factor (eq. 2 without K); what registration
// matches against. Not the max-union: there the nearest view of a wall (the
// largest K) wins, so each scan, registered with the drift it had, re-draws
// the walls ahead and the next scan follows them; the mean is the views'
// consensus, which one more scan hardly moves (Decisions: registration layer,
// in bench/RESULTS.md).
enum class Layer { Occupied, Space, Combined, Known, OccupiedUnion, OccupiedMean };
enum class Interpolation { Nearest, Bilinear };
// Whether a grid keeps the sub-cell hit positions (Cell::hit_*): only the
// hit refinement of registration reads them (RegistrationOptions::
// hit_refine_iterations), so by default they cost no memory.
enum class HitPositions { Dropped, Kept };

// The bilinear blend of every bilinear read of a layer: c00 at cell (i, j),
// c10 at (i + 1, j), c01 at (i, j + 1), c11 at (i + 1, j + 1), and (fx, fy)
// in [0, 1) the point's offset from the centre of (i, j), in cells.
inline double bilinearBlend(double c00, double c10, double c01, double c11, double fx, double fy) {
  return (1 - fy) * ((1 - fx) * c00 + fx * c10) + fy * ((1 - fx) * c01 + fx * c11);
}
// The same in a row-major array: `c` points at cell (i, j), rows are `row` floats.
inline double bilinearBlend(const float* c, size_t row, double fx, double fy) {
  return bilinearBlend(c[0], c[1], c[row], c[row + 1], fx, fy);
}
// Bilinear read at (u, v) in cell units (cell (i, j)'s centre at u = i, v = j)
// of a layer given cell by cell as value(i, j).
template <class CellValue>
double bilinearRead(double u, double v, const CellValue& value) {
  const int i = static_cast<int>(std::floor(u)), j = static_cast<int>(std::floor(v));
  return bilinearBlend(value(i, j), value(i + 1, j), value(i, j + 1), value(i + 1, j + 1), u - i,
                       v - j);
}

// A dense, axis-aligned copy of a window of one layer (used by registration,
// image writers and the ROS conversion).
struct DenseLayer {
  int ix0 = 0, iy0 = 0;  // index of the cell at (0, 0)
  int width = 0, height = 0;
  double resolution = 0.05;
  std::vector<float> data;  // row-major, row 0 = lowest y
  float at(int cx, int cy) const { return data[static_cast<size_t>(cy) * width + cx]; }
  float& at(int cx, int cy) { return data[static_cast<size_t>(cy) * width + cx]; }
  // Bilinear read at a metric point with the cell-centre convention above;
  // outside the window reads as `outside`.
  double sampleBilinear(double x, double y, double outside = 0.0) const;
};

class FuzzyGrid {
 public:
  struct Cell {
    float occ_peak = 0.f;      // max over time of M_o (eq. 5 extended over time)
    float space_peak = 0.f;    // max over time of M_s (eq. 6 extended over time)
    float occ_evidence = 0.f;  // sum of the shape factors of the obstacle evidence
    float space_evidence = 0.f;
    float occ_count = 0.f;  // scans that gave obstacle evidence
    float occ_mean = 0.f;   // occ_evidence / occ_count: Layer::OccupiedMean
    // Sub-cell hit position: the sum of the hit weights falling in the cell
    // and their weighted offsets from its lower-left corner (m), so the mean
    // hit is corner + (hit_x, hit_y) / hit_w.
    float hit_w = 0.f, hit_x = 0.f, hit_y = 0.f;
    uint8_t hits = 0, passes = 0;  // the ternary map's evidence (occupancy_rule.h)
  };

  explicit FuzzyGrid(double resolution = 0.05, double unknown_level = 0.3,
                     HitPositions hits = HitPositions::Dropped);

  double resolution() const { return resolution_; }
  bool keepsHits() const { return keep_hits_; }
  double unknownLevel() const { return unknown_; }
  void setUnknownLevel(double u) { unknown_ = u; }

  int cellIndex(double coord) const;
  double cellCentre(int index) const { return (index + 0.5) * resolution_; }

  // Integration over time (eqs. 5-6 extended over scans): per cell and scan,
  // a cell with obstacle evidence (M_o > 0) takes only occupied evidence
  // (weighted by the shape factor of eq. 2, not by K, so a far wall is not
  // out-voted by the free space in front of it); other cells take their space
  // evidence M_s. The layers are
  //   mu_o = occ_peak   * E_o / (E_o + E_s)
  //   mu_s = space_peak * E_s / (E_o + E_s)
  // so a wall seen often survives grazing rays, and an object seen through
  // often is cleared. For a single scan this is the paper's M_o and M_s with
  // obstacle cells taking precedence over the free cone's sliver in them.
  void integrate(const LocalFuzzyMap& local);
  // The same into the tiles (tx, ty) that write(tx, ty) allows only: a
  // region drawn again (SubmapGraph) gets, cell for cell, what integrating
  // every scan would have given it.
  template <typename Write>
  void integrate(const LocalFuzzyMap& local, Write&& write) {
    integrateInto(local, write);
  }
  // Remove the tiles (tx, ty) whose key (tileKey) is in `keys`.
  template <typename Keys>
  void eraseTiles(const Keys& keys) {
    for (const int64_t k : keys) tiles_.erase(k);
    last_tile_ = nullptr;
  }
  // Visit every tile: fn(tx, ty).
  template <typename Fn>
  void forEachTile(Fn&& fn) const {
    for (const auto& kv : tiles_)
      fn(static_cast<int>(kv.first >> 32), static_cast<int32_t>(kv.first & 0xffffffff));
  }
  bool hasTile(int tx, int ty) const { return tiles_.count(tileKey(tx, ty)) > 0; }
  static int64_t tileKey(int tx, int ty) {
    return (static_cast<int64_t>(tx) << 32) ^ static_cast<uint32_t>(ty);
  }

  // Record a hit point (map frame) with weight w in the cell holding it (a
  // grid that drops hit positions ignores it).
  void addHit(const Point2D& q, float w);

  // Write cell (ix, iy) as `c` (a grid made from another representation of
  // one, e.g. a MatchingLayer).
  void setCell(int ix, int iy, const Cell& c) {
    Tile* t = tileFor(ix, iy, true);
    const int k = cellOf(ix, iy);
    t->space_peak[k] = spacePeakCode(c.space_peak);
    t->space_evidence[k] = spaceEvidenceCode(c.space_evidence);
    t->pass_count[k] = c.passes;
    if (t->obstacle_fields || !Tile::zeroBits(c.occ_peak) || !Tile::zeroBits(c.occ_evidence) ||
        !Tile::zeroBits(c.occ_count) || !Tile::zeroBits(c.occ_mean) || c.hits) {
      Tile::ObstacleFields& o = t->obstacleToWrite();
      o.occ_peak[k] = c.occ_peak, o.occ_evidence[k] = c.occ_evidence;
      o.occ_count[k] = c.occ_count, o.occ_mean[k] = c.occ_mean, o.hit_count[k] = c.hits;
    }
    if (keep_hits_ && (c.hit_w > 0.f || t->hits)) setHit(*t, k, c);
  }

  // Occupied and space confidence of a cell (0 where unseen).
  float occupied(int ix, int iy) const;
  float space(int ix, int iy) const;
  // Eq. (7): min(max(u, mu_o), 1 - mu_s).
  float combined(int ix, int iy) const;
  float value(Layer layer, int ix, int iy) const;
  bool known(int ix, int iy) const;
  std::optional<Cell> cell(int ix, int iy) const;  // nullopt where never written
  ReadingCounts readings(int ix, int iy) const;

  // Read a layer at a metric point (map frame).
  double sample(Layer layer, double x, double y, Interpolation interp) const;
  // Read a layer at a point given in a frame placed at `pose` in the map.
  double sample(Layer layer, const Pose2D& pose, const Point2D& p, Interpolation interp) const;

  // Bounds of the cells seen so far (inclusive). False when empty.
  bool bounds(int& min_ix, int& min_iy, int& max_ix, int& max_iy) const;
  // ... of the cells with readings (hits or passes); they may lie outside
  // bounds(): the end cell of a reading too far to make an obstacle (K = 0).
  bool readingBounds(int& min_ix, int& min_iy, int& max_ix, int& max_iy) const;
  DenseLayer crop(Layer layer, int ix0, int iy0, int width, int height) const;
  DenseLayer cropAll(Layer layer) const;
  // The value a cell nobody saw reads as in `layer` (u for Combined, else 0).
  float unseenValue(Layer layer) const {
    return layer == Layer::Combined ? static_cast<float>(unknown_) : 0.f;
  }
  // Visit every cell of every tile, tile by tile: fn(ix, iy, value, known)
  // with the cell's value in `layer`. Cells outside the tiles are unseen
  // (unseenValue). Writers of whole-map images fill with that and visit: no
  // dense float copy of a layer (its size follows the map's bounding box).
  template <typename Fn>
  void forEachCell(Layer layer, Fn&& fn) const {
    for (const auto& [key, tile] : tiles_) {
      const int x0 = static_cast<int>(key >> 32) * kTileSize;
      const int y0 = static_cast<int32_t>(key & 0xffffffff) * kTileSize;
      for (int k = 0; k < Tile::kCells; ++k)
        fn(x0 + (k & (kTileSize - 1)), y0 + (k >> kTileBits), tile->value(layer, k, unknown_),
           tile->known(k));
    }
  }

  void clear();
  // A copy that shares the tiles until either grid writes one (copy on
  // write): an output converts it while the mapper goes on writing this one,
  // at the cost of the tiles written meanwhile, not of the whole map.
  FuzzyGrid copy() const;
  bool empty() const { return tiles_.empty(); }
  friend class GridWindow;
  size_t tileCount() const { return tiles_.size(); }
  size_t memoryBytes() const;
  // Small tiles: a long free ray touches few unseen cells of each tile it
  // crosses (Decisions: grid tiles, in bench/RESULTS.md).
  static constexpr int kTileBits = 4;
  static constexpr int kTileSize = 1 << kTileBits;

 private:
  // The fields of a tile's cells in separate arrays: integration writes only
  // the space fields of most cells (a long-range scan's free cone) and
  // registration reads only occ_mean, so each touches the memory it needs.
  struct Tile {
    static constexpr int kCells = kTileSize * kTileSize;
    struct HitSums {
      float w[kCells] = {}, x[kCells] = {}, y[kCells] = {};
    };
    // The fields only obstacle evidence (and hits) make non-zero: a tile that
    // free space alone crossed (most of a long-range scanner's map) has none,
    // and reads them as the zeros of kNoObstacle.
    struct ObstacleFields {
      float occ_peak[kCells] = {}, occ_evidence[kCells] = {}, occ_count[kCells] = {},
            occ_mean[kCells] = {};
      uint8_t hit_count[kCells] = {};  // the ternary map's hits
    };
    static const ObstacleFields kNoObstacle;
    // In 16 bits each (space_codes.h): spacePeak(), spaceEvidence() read them.
    uint16_t space_peak[kCells] = {}, space_evidence[kCells] = {};
    uint8_t pass_count[kCells] = {};                  // the ternary map's passes
    std::unique_ptr<ObstacleFields> obstacle_fields;  // made by the first non-zero write
    std::unique_ptr<HitSums> hits;                    // only in a grid that keeps hit positions
    const ObstacleFields& obstacle() const {
      return obstacle_fields ? *obstacle_fields : kNoObstacle;
    }
    ObstacleFields& obstacleToWrite() {
      if (!obstacle_fields) makeObstacleFields();
      return *obstacle_fields;
    }
    void makeObstacleFields();  // out of line: integration's loop stays small
    // Whether v is +0 (what an absent field reads): -0 must be stored.
    static bool zeroBits(float v) { return v == 0.f && !std::signbit(v); }
    Cell get(int k) const {
      const ObstacleFields& o = obstacle();
      Cell c{o.occ_peak[k],     spacePeak(space_peak[k]),
             o.occ_evidence[k], spaceEvidence(space_evidence[k]),
             o.occ_count[k],    o.occ_mean[k]};
      if (hits) c.hit_w = hits->w[k], c.hit_x = hits->x[k], c.hit_y = hits->y[k];
      c.hits = o.hit_count[k], c.passes = pass_count[k];
      return c;
    }
    // Adds counts to a cell's, halving both while either exceeds 8 bits
    // (keeps the ratio).
    static void addReadings(uint8_t& hit_count, uint8_t& pass_count, unsigned h, unsigned p) {
      h += hit_count, p += pass_count;
      while (h > 255 || p > 255) h = (h + 1) >> 1, p = (p + 1) >> 1;
      hit_count = static_cast<uint8_t>(h), pass_count = static_cast<uint8_t>(p);
    }
    // The same with passes alone: a zero hit count stays zero, so a tile
    // without obstacle fields needs none.
    void addPasses(int k, unsigned p) {
      if (pass_count[k] + p <= 255) {
        pass_count[k] = static_cast<uint8_t>(pass_count[k] + p);
      } else if (obstacle_fields) {
        addReadings(obstacle_fields->hit_count[k], pass_count[k], 0, p);
      } else {
        uint8_t none = 0;
        addReadings(none, pass_count[k], 0, p);
      }
    }
    bool known(int k) const {
      return obstacle().occ_evidence[k] + spaceEvidence(space_evidence[k]) > 0.f;
    }
    // mu_o, mu_s (the integration's formulas above) and the layers of cell k.
    float occupied(int k) const {
      const ObstacleFields& o = obstacle();
      const float e = o.occ_evidence[k] + spaceEvidence(space_evidence[k]);
      return e > 0.f ? o.occ_peak[k] * o.occ_evidence[k] / e : 0.f;
    }
    float space(int k) const {
      const float es = spaceEvidence(space_evidence[k]);
      const float e = obstacle().occ_evidence[k] + es;
      return e > 0.f ? spacePeak(space_peak[k]) * es / e : 0.f;
    }
    float value(Layer layer, int k, double unknown) const {
      switch (layer) {
        case Layer::Occupied:
          return occupied(k);
        case Layer::Space:
          return space(k);
        case Layer::Known:
          return known(k) ? 1.f : 0.f;
        case Layer::OccupiedUnion:
          return obstacle().occ_peak[k];
        case Layer::OccupiedMean:
          return obstacle().occ_mean[k];
        default:  // eq. (7); an unseen cell gives u
          return std::min(std::max(static_cast<float>(unknown), occupied(k)), 1.f - space(k));
      }
    }
  };
  static int cellOf(int ix, int iy) {
    return (iy & (kTileSize - 1)) * kTileSize + (ix & (kTileSize - 1));
  }
  // A cell as its tile (nullptr: none) and its index there.
  struct CellRef {
    const Tile* t = nullptr;
    int k = 0;
  };
  template <typename Write>
  void integrateInto(const LocalFuzzyMap& local, Write& write);
  // The tile holding cell (ix, iy), made when absent and `create`.
  // A tile to write: never one another grid shares (copied first).
  Tile* tileFor(int ix, int iy, bool create) {
    const int64_t key = tileKey(ix >> kTileBits, iy >> kTileBits);
    if (last_tile_ && key == last_key_ && last_writable_) return last_tile_;
    return tileForSlow(ix, iy, create);
  }
  Tile* tileForSlow(int ix, int iy, bool create);
  static std::shared_ptr<Tile> cloneTile(const Tile& t);
  void setHit(Tile& t, int k, const Cell& c);
  const Tile* tileFor(int ix, int iy) const {
    const int64_t key = tileKey(ix >> kTileBits, iy >> kTileBits);
    if (last_tile_ && key == last_key_) return last_tile_;
    return lookupTile(key);
  }
  const Tile* lookupTile(int64_t key) const;
  template <typename Pred>
  bool boundsWhere(Pred pred, int& min_ix, int& min_iy, int& max_ix, int& max_iy) const;

  double resolution_;
  double unknown_;
  bool keep_hits_;
  std::unordered_map<int64_t, std::shared_ptr<Tile>> tiles_;  // shared by copy()
  int min_tx_ = 0, min_ty_ = 0, max_tx_ = -1, max_ty_ = -1;
  // Cache of the last tile touched: integration and reads are local.
  mutable int64_t last_key_ = 0;
  mutable Tile* last_tile_ = nullptr;
  mutable bool last_writable_ = false;  // last_tile_ is this grid's alone
};

// A read-only window of a FuzzyGrid: a table of its tiles over a box of
// cells, so reads need no hashing. Registration reads the reference through
// one of these, placed over the new scan's predicted footprint: eq. (9)'s
// crop without copying cells. Reads outside the box return 0 / unknown. The
// grid must outlive the window and not change while it is used.
class GridWindow {
 public:
  // `layer`: the one the window reads, Layer::OccupiedMean (what registration
  // matches against) or Layer::OccupiedUnion.
  GridWindow(const FuzzyGrid& grid, int min_ix, int min_iy, int max_ix, int max_iy,
             Layer layer = Layer::OccupiedMean);

  // Bilinear read of the window's layer, with the grid's cell-centre
  // convention.
  double bilinear(double x, double y) const {
    return bilinearLocal(x * inv_res_ - origin_u_, y * inv_res_ - origin_v_);
  }
  // The same read in the window's cell units, (u, v) = (x, y) / resolution -
  // (originU(), originV()): registration reads hundreds of thousands of
  // points per scan and moves them in these units. Inside the window u, v >= 0,
  // where truncation is the floor (std::floor costs more than the read).
  double originU() const { return origin_u_; }
  double originV() const { return origin_v_; }
  // A pose (grid frame, m) in these units: a point p of its frame (m) lands
  // at (c px - s py + tx, s px + c py + ty).
  struct CellPose {
    double c, s, tx, ty;
  };
  CellPose cellPose(const Pose2D& pose) const {
    return {std::cos(pose.theta) * inv_res_, std::sin(pose.theta) * inv_res_,
            pose.x * inv_res_ - origin_u_, pose.y * inv_res_ - origin_v_};
  }
  double bilinearLocal(double u, double v) const {
    if (u >= 0.0 && v >= 0.0) {
      const int i = static_cast<int>(u), j = static_cast<int>(v);
      if (const float* c = block(i, j)) return bilinearBlend(c, blockRow(), u - i, v - j);
    }
    return acrossTiles(u, v);
  }
  // The four cells a read at (u, v) >= 0 blends, cell (i, j) = ((int)u, (int)v)
  // and the next ones up and right, where they lie in one array: cell (i, j),
  // its rows blockRow() floats apart (zeros where the grid has no tile); nullptr
  // where they do not (in different tiles, beyond the dense copy).
  const float* block(int i, int j) const {
    constexpr int S = FuzzyGrid::kTileSize;
    if (!dense_.empty())
      return i + 1 < dense_width_ && j + 1 < dense_height_
                 ? &dense_[static_cast<size_t>(j) * dense_width_ + i]
                 : nullptr;
    const int ci = i & (S - 1), cj = j & (S - 1);
    if (ci == S - 1 || cj == S - 1) return nullptr;
    const int a = i >> FuzzyGrid::kTileBits, b = j >> FuzzyGrid::kTileBits;
    if (a >= tw_ || b >= th_) return kZeros;
    return &layer_[static_cast<size_t>(b) * tw_ + a][cj * S + ci];
  }
  int blockRow() const { return dense_.empty() ? FuzzyGrid::kTileSize : dense_width_; }
  // The mean hit position of cell (i, j), if it holds any hit.
  bool hitMean(int i, int j, Point2D& m) const {
    const auto [t, k] = ref(i, j);
    if (!t || !t->hits || !(t->hits->w[k] > 0.f)) return false;
    const FuzzyGrid::Tile::HitSums& h = *t->hits;
    m.x = i * res_ + h.x[k] / h.w[k], m.y = j * res_ + h.y[k] / h.w[k];
    return true;
  }
  double resolution() const { return res_; }
  // Whether the window keeps a dense copy of its layer.
  bool dense() const { return !dense_.empty(); }
  // The box of cells the window reads (whole tiles): [minIx(), minIx() +
  // widthCells()) x [minIy(), minIy() + heightCells()).
  int minIx() const { return tx0_ * FuzzyGrid::kTileSize; }
  int minIy() const { return ty0_ * FuzzyGrid::kTileSize; }
  int widthCells() const { return tw_ * FuzzyGrid::kTileSize; }
  int heightCells() const { return th_ * FuzzyGrid::kTileSize; }
  // Calls f(ix0, iy0, values) for every tile of the grid in the window:
  // its first cell and its kTileSize x kTileSize values of the layer, row by
  // row (what a max-pooled copy of the layer reads).
  template <class F>
  void forEachTile(F&& f) const {
    constexpr int S = FuzzyGrid::kTileSize;
    for (int b = 0; b < th_; ++b)
      for (int a = 0; a < tw_; ++a)
        if (tiles_[static_cast<size_t>(b) * tw_ + a])
          f((tx0_ + a) * S, (ty0_ + b) * S, layer_[static_cast<size_t>(b) * tw_ + a]);
  }
  // Whether the cell holding (x, y) has any evidence.
  bool known(double x, double y) const {
    const int i = static_cast<int>(std::floor(x * inv_res_)),
              j = static_cast<int>(std::floor(y * inv_res_));
    const auto [t, k] = ref(i, j);
    return t && t->known(k);
  }

 private:
  const FuzzyGrid::Tile* tile(int tx, int ty) const {
    const int a = tx - tx0_, b = ty - ty0_;
    if (a < 0 || b < 0 || a >= tw_ || b >= th_) return nullptr;
    return tiles_[static_cast<size_t>(b) * tw_ + a];
  }
  FuzzyGrid::CellRef ref(int i, int j) const {
    return {tile(i >> FuzzyGrid::kTileBits, j >> FuzzyGrid::kTileBits), FuzzyGrid::cellOf(i, j)};
  }
  // The read whose four cells may lie in different tiles or outside.
  double acrossTiles(double u, double v) const;

  double inv_res_, res_;
  double origin_u_ = 0.0, origin_v_ = 0.0;
  int tx0_, ty0_, tw_, th_;
  std::vector<const FuzzyGrid::Tile*> tiles_;
  // Per tile of tiles_ its cells of the layer read: the zeros of
  // Tile::kNoObstacle where the grid has no tile or the tile no obstacle
  // fields, so reads need not tell these apart.
  std::vector<const float*> layer_;
  // A small window also keeps its layer as one row-major array (kDenseCells),
  // read without the tile lookup: the same values, less CPU (Decisions: dense
  // registration window). A large one (a long-range scanner's footprint)
  // would cost more to copy than its reads save.
  static constexpr long kDenseCells = 1L << 18;  // 1 MiB
  std::vector<float> dense_;
  int dense_width_ = 0, dense_height_ = 0;
  static constexpr float kZeros[FuzzyGrid::kTileSize + 2] = {};  // block() beyond the window
};

template <typename Write>
void FuzzyGrid::integrateInto(const LocalFuzzyMap& local, Write& write) {
  constexpr int L = LocalFuzzyMap::kTileSize;
  // A local tile is a block of whole tiles, or lies in one.
  constexpr int B = L < kTileSize ? L : kTileSize;
  static_assert(L % B == 0 && kTileSize % B == 0, "local and global tiles nest");
  const uint32_t rounding =
      spaceViewRounding(local.sensor_pose.x, local.sensor_pose.y, local.sensor_pose.theta);
  local.forEachTile([&](int tx, int ty, const LocalCell* cells) {
    for (int by = 0; by < L; by += B)
      for (int bx = 0; bx < L; bx += B) {
        const int bix = tx * L + bx, biy = ty * L + by;
        if (!write(bix >> kTileBits, biy >> kTileBits)) continue;
        Tile* t = nullptr;  // created at the first cell with evidence
        for (int cy = by; cy < by + B; ++cy) {
          if (LocalFuzzyMap::untouched(cells + cy * L + bx, B)) continue;
          for (int cx = bx; cx < bx + B; ++cx) {
            const LocalCell& l = cells[cy * L + cx];
            if (l.occupied <= 0.f && l.space <= 0.f && (l.hits | l.passes) == 0) continue;
            const int ix = tx * L + cx, iy = ty * L + cy;
            if (!t) t = tileFor(ix, iy, true);
            const int k = cellOf(ix, iy);
            if (l.occupied > 0.f || l.hits != 0) {  // the cell's obstacle fields change
              Tile::ObstacleFields& o = t->obstacleToWrite();
              Tile::addReadings(o.hit_count[k], t->pass_count[k], l.hits, l.passes);
              if (l.occupied > 0.f) {
                // Obstacle evidence overrides the free cone's sliver in the same cell.
                o.occ_peak[k] = std::max(o.occ_peak[k], l.occupied);
                o.occ_evidence[k] += l.occupied_shape;
                o.occ_count[k] += 1.f;
                o.occ_mean[k] = o.occ_evidence[k] / o.occ_count[k];
                continue;
              }
            } else {
              t->addPasses(k, l.passes);
            }
            t->space_peak[k] = std::max(t->space_peak[k], spacePeakCode(l.space));
            t->space_evidence[k] = addSpaceEvidence(t->space_evidence[k], l.space, rounding);
          }
        }
      }
  });
  if (keep_hits_)
    for (const LocalFuzzyMap::Hit& h : local.hits)
      if (write(cellIndex(h.p.x) >> kTileBits, cellIndex(h.p.y) >> kTileBits)) addHit(h.p, h.w);
}

}  // namespace fuzzy_slam
