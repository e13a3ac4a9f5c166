#include "fuzzy_slam/local_map_builder.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <vector>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "fuzzy_slam/parameter_table.h"

namespace fuzzy_slam {

void validate(const LocalMapOptions& o) {
  checkRanges(localMapParameters(), o);
}

LocalMapBuilder::LocalMapBuilder(const ConfidenceModel& model, LocalMapOptions options)
    : model_(model), options_(options) {
  validate(options_);
}

namespace {
// Reading k of `scan` as (rho, phi) in the sensor frame and what it means.
enum class Reading { Hit, MaxRange, Invalid };
Reading classify(const Scan& scan, size_t k) {
  if (scan.isValid(k)) return Reading::Hit;
  if (scan.isMaxRange(k)) return Reading::MaxRange;
  return Reading::Invalid;
}
}  // namespace

// The cells a beam at phi reaches out to r, its lines within `spread` of its
// centre line: the box of the centre line grown by r * spread and a cell.
CellBox LocalMapBuilder::beamBox(const Pose2D& pose, double phi, double r, double spread) const {
  const double res = options_.resolution, a = pose.theta + phi;
  const double x = pose.x + r * std::cos(a), y = pose.y + r * std::sin(a);
  const double g = r * spread + res;
  auto cell = [&](double v) { return static_cast<int>(std::floor(v / res)); };
  return {cell(std::min(pose.x, x) - g), cell(std::min(pose.y, y) - g),
          cell(std::max(pose.x, x) + g), cell(std::max(pose.y, y) + g)};
}

std::vector<WeightedPoint> LocalMapBuilder::hitPoints(const Scan& scan) const {
  std::vector<WeightedPoint> pts;
  pts.reserve(scan.ranges.size());
  for (size_t k = 0; k < scan.ranges.size(); ++k) {
    if (classify(scan, k) != Reading::Hit) continue;
    const double rho = scan.ranges[k], phi = scan.angle(k);
    const float w = static_cast<float>(model_.kOfRange(rho));
    if (w <= model_.profile().k_floor || w <= 0.f) continue;
    pts.push_back({{rho * std::cos(phi), rho * std::sin(phi)}, w});
  }
  return pts;
}

void LocalMapBuilder::build(const Scan& scan, const Pose2D& pose, LocalFuzzyMap& out,
                            const TileMask* clip) const {
  const double clear = options_.max_range_clear_distance;
  const double res = options_.resolution;
  const double dt = model_.deltaTheta(scan.angle_increment);
  // How far a no-return clears free space (0: not at all).
  const double clear_len =
      clear > 0 ? std::min(clear, scan.range_max > 0 ? scan.range_max : clear) : 0.0;
  // The box the readings reach, so the map finds its tiles by a table.
  double x0 = pose.x, x1 = pose.x, y0 = pose.y, y1 = pose.y;
  for (size_t k = 0; k < scan.ranges.size(); ++k) {
    const Reading kind = classify(scan, k);
    double reach;
    if (kind == Reading::Hit)
      reach = scan.ranges[k] + model_.deltaR(scan.ranges[k]);
    else if (kind == Reading::MaxRange && clear_len > 0)
      reach = clear_len;
    else
      continue;
    const double a = pose.theta + scan.angle(k);
    const double x = pose.x + reach * std::cos(a), y = pose.y + reach * std::sin(a);
    x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
  }
  const double m = res + (x1 - x0 + y1 - y0) * dt;  // lateral spread of the supports
  const CellBox reach{
      static_cast<int>(std::floor((x0 - m) / res)), static_cast<int>(std::floor((y0 - m) / res)),
      static_cast<int>(std::floor((x1 + m) / res)), static_cast<int>(std::floor((y1 + m) / res))};
  out.reset(res, reach.ix0, reach.iy0, reach.ix1, reach.iy1);
  out.sensor_pose = pose;
  if (clip && clip->allMarked(reach)) clip = nullptr;  // it writes all the scan reaches
  if (!(dt > 0)) return;  // no angular step and no delta_theta: nothing to draw

  // Eq. (3): the free cone of each beam from the sensor to rho - dr, value =
  // the angular factor. It is drawn as lines (grid traversals): one on the
  // beam's centre line (P = 1) and one every half beam step across the cone.
  // With the neighbouring beams' lines this keeps every cell of the union
  // (eq. 6) within 0.25 of its supremum whatever the cone's width. The lines
  // half a step off the centre are where two neighbouring beams' lattices
  // meet, with the same value: each is drawn once, to the longer of the two
  // beams' lengths (the same union, a third fewer traversals when delta_theta
  // is the beam step). The parabolic rise to 0 at rho is drawn by addObstacle.
  const size_t n = scan.ranges.size();
  std::vector<double> len(n, 0.0);
  for (size_t k = 0; k < n; ++k) {
    const Reading kind = classify(scan, k);
    double r_end = 0.0;
    if (kind == Reading::Hit)
      r_end = scan.ranges[k] - model_.deltaR(scan.ranges[k]);
    else if (kind == Reading::MaxRange)
      r_end = clear_len;
    if (options_.space_max_range > 0) r_end = std::min(r_end, options_.space_max_range);
    len[k] = std::max(r_end, 0.0);
  }
  const double half_step =
      std::abs(scan.angle_increment) > 0 ? 0.5 * std::abs(scan.angle_increment) : 0.5 * dt;
  const bool shared_lines = std::abs(scan.angle_increment) > 0 && half_step < dt;
  const float shared_value = static_cast<float>(ConfidenceModel::angularFactor(half_step, dt));
  // The ternary map's evidence (LocalCell::hits, passes) is counted along the
  // centre lines, free space no farther than the cones reach.
  const double pass_len =
      options_.space_max_range > 0 ? options_.space_max_range : std::numeric_limits<double>::max();
  for (size_t k = 0; k < n; ++k) {
    const double phi = scan.angle(k);
    const Reading kind = classify(scan, k);
    const bool hit = kind == Reading::Hit;
    const double before = k > 0 ? len[k - 1] : 0.0;
    const double end = hit ? scan.ranges[k] : clear_len;
    // Clipped, the beam's lines are clipped unless marked tiles hold all
    // they reach (then they are drawn whole: the same cells, less work).
    const TileMask* beam_clip =
        clip && !clip->allMarked(beamBox(pose, phi, std::max({len[k], before, end}),
                                         std::max(dt, 2 * half_step)))
            ? clip
            : nullptr;
    auto line = [&](double a, double l, float value) {
      if (beam_clip)
        traverse<true>(pose, a, l, value, out, beam_clip);
      else
        traverse<false>(pose, a, l, value, out, nullptr);
    };
    if (hit || (kind == Reading::MaxRange && clear_len > 0)) {
      const BeamCount count{end, pass_len, hit};
      const double l = len[k] > 0 ? len[k] : -1.0;
      if (beam_clip)
        traverseCounting<true>(pose, pose.theta + phi, l, 1.f, count, out, beam_clip);
      else
        traverseCounting<false>(pose, pose.theta + phi, l, 1.f, count, out, nullptr);
    }
    if (len[k] > 0) {
      for (int j = shared_lines ? 2 : 1; j * half_step < dt; ++j) {
        const float value = static_cast<float>(ConfidenceModel::angularFactor(j * half_step, dt));
        line(pose.theta + phi + j * half_step, len[k], value);
        line(pose.theta + phi - j * half_step, len[k], value);
      }
    }
    if (!shared_lines) continue;
    // The line between beams k - 1 and k (and after the last beam).
    const double mid = k > 0 ? 0.5 * (scan.angle(k - 1) + phi) : phi - 0.5 * scan.angle_increment;
    if (std::max(before, len[k]) > 0)
      line(pose.theta + mid, std::max(before, len[k]), shared_value);
    if (k + 1 == n && len[k] > 0)
      line(pose.theta + phi + 0.5 * scan.angle_increment, len[k], shared_value);
  }
  for (size_t k = 0; k < n; ++k)
    if (classify(scan, k) == Reading::Hit)
      addObstacle(scan.ranges[k], scan.angle(k), dt, pose, out, clip);
}

// Eq. (2) over the reading's support (and eq. (3) where it overlaps it)
// |r - rho| <= dr, |theta - phi| <= dtheta, sampled on a polar lattice
// symmetric about the peak, so that the peak (rho, phi) itself is a sample:
// its cell receives exactly K(rho). Samples are at most a third of a cell
// apart: coarser under-samples the supremum, finer only costs time
// (Decisions: obstacle lattice spacing, in bench/RESULTS.md).
namespace {
// std::floor to an int without its SSE2 emulation: the same integer for every
// value in int range (truncation, then one less below a negative non-integer).
inline int floorToInt(double v) {
  const int i = static_cast<int>(v);
  return i - (v < i);
}

// A sample's cell (ix, iy) as one word, ix in its low 32 bits: a run of
// samples in one cell is a run of equal words.
inline uint64_t cellWord(int ix, int iy) {
  return static_cast<uint32_t>(ix) | static_cast<uint64_t>(static_cast<uint32_t>(iy)) << 32;
}

// cells[k] = the cell of (x, y) + r[k] (c, s), floorToInt(coordinate * inv)
// on each axis, for k < n: with SSE2 two samples at a time, by the same
// operations in the same order (the same integers).
void sampleCells(const double* r, int n, double x, double y, double c, double s, double inv,
                 uint64_t* cells) {
  int k = 0;
#if defined(__SSE2__)
  const __m128d vx = _mm_set1_pd(x), vy = _mm_set1_pd(y), vc = _mm_set1_pd(c), vs = _mm_set1_pd(s),
                vinv = _mm_set1_pd(inv);
  // The two samples' cells on one axis, in the low two 32-bit lanes.
  auto floorPair = [&](__m128d p, __m128d dir, __m128d rr) {
    const __m128d v = _mm_mul_pd(_mm_add_pd(p, _mm_mul_pd(rr, dir)), vinv);
    const __m128i i = _mm_cvttpd_epi32(v);
    // -1 (all bits) where v lies below its truncation, as two 32-bit lanes.
    const __m128i below =
        _mm_shuffle_epi32(_mm_castpd_si128(_mm_cmplt_pd(v, _mm_cvtepi32_pd(i))), 0x08);
    return _mm_add_epi32(i, below);
  };
  for (; k + 2 <= n; k += 2) {
    const __m128d rr = _mm_loadu_pd(r + k);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(cells + k),
                     _mm_unpacklo_epi32(floorPair(vx, vc, rr), floorPair(vy, vs, rr)));
  }
#endif
  for (; k < n; ++k)
    cells[k] = cellWord(floorToInt((x + r[k] * c) * inv), floorToInt((y + r[k] * s) * inv));
}
}  // namespace

void LocalMapBuilder::addObstacle(double rho, double phi, double dt, const Pose2D& pose,
                                  LocalFuzzyMap& out, const TileMask* clip) const {
  const double k_rho = model_.kOfRange(rho);
  if (k_rho <= model_.profile().k_floor || k_rho <= 0) return;
  out.hits.push_back(
      {{pose.x + rho * std::cos(pose.theta + phi), pose.y + rho * std::sin(pose.theta + phi)},
       static_cast<float>(k_rho)});
  const double res = options_.resolution;
  const double dr = model_.deltaR(rho);
  if (clip) {  // the support's samples lie within dr + (rho + dr) dt of the peak
    const double px = out.hits.back().p.x, py = out.hits.back().p.y;
    const double reach = dr + (rho + dr) * dt + res;
    if (!clip->anyMarked(cellsAround(px, py, reach, res))) return;
  }
  const int nr = static_cast<int>(std::ceil(dr / std::min(dr / 4.0, res / 3.0)));
  const int nt = static_cast<int>(std::ceil(dt / std::min(dt / 4.0, res / (3.0 * rho))));
  const double inv = 1.0 / res;
  // The radial samples, the same at every angular step: r, 1 - u^2 and u^2
  // for u = (r - rho) / dr (on the stack unless the support is unusually deep).
  // And the cells of one angular step's samples.
  constexpr int kStackSamples = 128;
  double stack[3 * kStackSamples];
  uint64_t stack_cells[kStackSamples];
  std::vector<double> heap;
  std::vector<uint64_t> heap_cells;
  const int n = 2 * nr;
  double* radial = stack;
  uint64_t* cells = stack_cells;
  if (n > kStackSamples) {
    heap.resize(3 * static_cast<size_t>(n)), radial = heap.data();
    heap_cells.resize(static_cast<size_t>(n)), cells = heap_cells.data();
  }
  double *r_at = radial, *one_minus_u2 = radial + n, *u2 = radial + 2 * n;
  for (int i = -nr; i < nr; ++i) {
    const double u = static_cast<double>(i) / nr;
    r_at[i + nr] = rho + u * dr, one_minus_u2[i + nr] = 1.0 - u * u, u2[i + nr] = u * u;
  }
  // The samples of one angular step run outwards and several fall in each
  // cell: a cell is written once per run of samples in it, with the run's
  // largest B and P. Along the run 1 - u^2 peaks at u = 0 (sample nr) and u^2
  // (P, u <= 0) falls, and both factors keep their order when scaled, so the
  // maxima are at the run's sample nearest to nr and at its first sample.
  for (int j = -nt + 1; j < nt; ++j) {
    const double v = static_cast<double>(j) / nt;  // (theta - phi) / dtheta
    const double ft = 1.0 - v * v;
    const double a = pose.theta + phi + v * dt;
    const double c = std::cos(a), s = std::sin(a);
    sampleCells(r_at, n, pose.x, pose.y, c, s, inv, cells);
    for (int k = 0; k < n;) {
      const int first = k;
      const uint64_t word = cells[k];
      for (++k; k < n && cells[k] == word; ++k) {
      }
      const int ix = static_cast<int>(static_cast<uint32_t>(word)),
                iy = static_cast<int>(static_cast<uint32_t>(word >> 32));
      const double shape = one_minus_u2[std::clamp(nr, first, k - 1)] * ft;
      LocalCell& cell = out.at(ix, iy);
      cell.occupied = std::max(cell.occupied, static_cast<float>(k_rho * shape));
      cell.occupied_shape = std::max(cell.occupied_shape, static_cast<float>(shape));
      // Eq. (3), first case, on the same lattice: P rises from 0 at rho to
      // the angular factor at rho - dr (u <= 0: the first nr + 1 samples).
      if (first <= nr) cell.space = std::max(cell.space, static_cast<float>(u2[first] * ft));
    }
  }
}

namespace {
// The cell a traversal stands on, followed a step at a time: the map is
// looked up again only where a step leaves the cell's tile. Every cell it
// stands on is created, as LocalFuzzyMap::at() creates it.
class CellCursor {
 public:
  CellCursor(LocalFuzzyMap& map, int ix, int iy) : map_(map) { seek(ix, iy); }
  LocalCell& cell() const { return *cell_; }
  // After a step of sx (sy) = +-1 to the cell (ix, iy).
  void stepX(int ix, int iy, int sx) {
    cx_ += sx;
    if (cx_ < kSize)
      cell_ += sx;
    else
      seek(ix, iy);
  }
  void stepY(int ix, int iy, int sy) {
    cy_ += sy;
    if (cy_ < kSize)
      cell_ += sy * static_cast<int>(kSize);
    else
      seek(ix, iy);
  }

 private:
  static constexpr unsigned kSize = LocalFuzzyMap::kTileSize;
  void seek(int ix, int iy) {
    cell_ = &map_.at(ix, iy);
    cx_ = static_cast<unsigned>(ix) & (kSize - 1), cy_ = static_cast<unsigned>(iy) & (kSize - 1);
  }
  LocalFuzzyMap& map_;
  LocalCell* cell_;
  unsigned cx_, cy_;  // the cell's offsets in its tile
};

// A grid traversal (Amanatides & Woo) of the line from `pose` at angle a: the
// current cell and the distances along the line to its next x and y cell
// boundaries.
struct GridRay {
  int ix, iy, sx, sy;
  double tx, ty, tdx, tdy;
  GridRay(const Pose2D& pose, double a, double res) {
    const double inv = 1.0 / res;
    const double c = std::cos(a), s = std::sin(a);
    ix = static_cast<int>(std::floor(pose.x * inv)),
    iy = static_cast<int>(std::floor(pose.y * inv));
    sx = c > 0 ? 1 : -1, sy = s > 0 ? 1 : -1;
    const double big = std::numeric_limits<double>::infinity();
    tdx = c != 0 ? res / std::abs(c) : big, tdy = s != 0 ? res / std::abs(s) : big;
    tx = c != 0 ? ((sx > 0 ? (ix + 1) * res - pose.x : pose.x - ix * res) / std::abs(c)) : big;
    ty = s != 0 ? ((sy > 0 ? (iy + 1) * res - pose.y : pose.y - iy * res) / std::abs(s)) : big;
  }
  double next() const { return std::min(tx, ty); }  // where the line enters the next cell
  void step() {
    if (tx < ty)
      tx += tdx, ix += sx;
    else
      ty += tdy, iy += sy;
  }
  // step(), with `cursor` following.
  void step(CellCursor& cursor) {
    if (tx < ty)
      tx += tdx, ix += sx, cursor.stepX(ix, iy, sx);
    else
      ty += tdy, iy += sy, cursor.stepY(ix, iy, sy);
  }
  // step(cursor) if the line enters the next cell by `len`; false if not.
  bool stepWithin(double len, CellCursor& cursor) {
    if ((tx < ty ? tx : ty) > len) return false;
    step(cursor);
    return true;
  }
  // step() over every cell border before t, the sums as step() makes them:
  // the traversal as it stands where the line reaches t. Returns the steps;
  // `last` becomes where the line entered the cell it is in then.
  int skipTo(double t, double& last) {
    int n = 0;
    double lx = -1.0, ly = -1.0;
    while (tx < t) lx = tx, tx += tdx, ix += sx, ++n;
    while (ty < t) ly = ty, ty += tdy, iy += sy, ++n;
    if (n > 0) last = std::max(lx, ly);
    return n;
  }
};

// Which cells of a line a clipped drawing writes (TileMask): those in tiles
// near a marked one, found by a traversal of the tiles along the same line
// (the one tile of slack covers the rounding of both traversals). Without a
// clip (kClip false) every cell.
template <bool kClip>
class ClipWalk;
template <>
class ClipWalk<false> {
 public:
  ClipWalk(const TileMask*, const Pose2D&, double, double, double) {}
  bool open(double) { return true; }
  double resume() const { return 0.0; }
  bool marks(int, int) const { return true; }
};
template <>
class ClipWalk<true> {
 public:
  // The line from `pose` at angle a, on cells of `res`, up to `limit` (m).
  ClipWalk(const TileMask* mask, const Pose2D& pose, double a, double res, double limit)
      : mask_(*mask), tiles_(pose, a, res * (1 << mask->tileBits())), limit_(limit) {}
  // Whether the cell the line entered at `entered` may lie in a marked tile
  // (`entered` grows from call to call); when not, resume() is where the
  // line enters the next tile where one may (infinity: none up to limit).
  bool open(double entered) {
    if (entered < resume_) return false;
    if (entered < open_until_) return true;
    while (tiles_.next() <= entered) tiles_.step();
    double entry = entered;
    while (!mask_.near(tiles_.ix, tiles_.iy)) {
      entry = tiles_.next();
      if (entry > limit_) {
        resume_ = std::numeric_limits<double>::infinity();
        return false;
      }
      tiles_.step();
    }
    resume_ = entry, open_until_ = tiles_.next();
    return entered >= resume_;
  }
  double resume() const { return resume_; }
  bool marks(int ix, int iy) const {
    return mask_.marked(ix >> mask_.tileBits(), iy >> mask_.tileBits());
  }

 private:
  const TileMask& mask_;
  GridRay tiles_;
  double limit_;
  double resume_ = -1.0, open_until_ = -1.0;
};
}  // namespace

// Every cell crossed by the ray from the sensor at angle a up to len gets
// at least `value`: no cell the line clips is missed. Clipped, the stretches
// in tiles far from the marked ones are stepped over without drawing.
template <bool kClip>
void LocalMapBuilder::traverse(const Pose2D& pose, double a, double len, float value,
                               LocalFuzzyMap& out, const TileMask* clip) const {
  const double res = options_.resolution;
  GridRay ray(pose, a, res);
  if constexpr (!kClip) {  // every cell up to len
    CellCursor cursor(out, ray.ix, ray.iy);
    while (true) {
      float& cell = cursor.cell().space;
      cell = std::max(cell, value);
      if (!ray.stepWithin(len, cursor)) return;
    }
  }
  ClipWalk<kClip> walk(clip, pose, a, res, len + res);
  double entered = 0.0;  // where the line entered the current cell (m)
  while (true) {
    if (walk.open(entered)) {
      float& cell = out.at(ray.ix, ray.iy).space;
      cell = std::max(cell, value);
    } else if (!(walk.resume() <= len)) {
      return;  // no marked tile ahead
    } else if (ray.skipTo(walk.resume() - 0.5 * res, entered) > 0) {
      continue;  // no border before the skip's end passes len
    }
    if (ray.next() > len) break;
    entered = ray.next();
    ray.step();
  }
}

// traverse() of a beam's centre line, which also counts the reading: the
// same traversal goes on to the reading's end cell, with a pass in each cell
// before it entered within count.pass_len and a hit (a no-return: a pass) in
// it. The cells drawn are traverse()'s.
template <bool kClip>
void LocalMapBuilder::traverseCounting(const Pose2D& pose, double a, double len, float value,
                                       const BeamCount& count, LocalFuzzyMap& out,
                                       const TileMask* clip) const {
  const double res = options_.resolution, inv = 1.0 / res;
  GridRay ray(pose, a, res);
  ClipWalk<kClip> walk(clip, pose, a, res, std::max(len, count.end) + res);
  const int ex = static_cast<int>(std::floor((pose.x + count.end * std::cos(a)) * inv)),
            ey = static_cast<int>(std::floor((pose.y + count.end * std::sin(a)) * inv));
  const bool end_marked = walk.marks(ex, ey);
  double entered = 0.0;  // where the line entered the current cell (m)
  // At most the steps between the two ends (rounding near the end cell).
  int left = std::abs(ex - ray.ix) + std::abs(ey - ray.iy);
  // The cell the loop below stopped in, the reading's end and the rest of
  // traverse()'s cells; next() steps on to the next cell up to len and
  // returns it (nullptr: none).
  auto finish = [&](LocalCell& cell, auto&& next) {
    if (entered <= len) cell.space = std::max(cell.space, value);
    LocalCell& end = ray.ix == ex && ray.iy == ey ? cell : out.at(ex, ey);
    if (count.hit)
      ++end.hits;
    else if (entered < count.pass_len)
      ++end.passes;
    while (LocalCell* c = next()) c->space = std::max(c->space, value);
  };
  if constexpr (!kClip) {  // every cell, as below
    // A step comes at most one cell nearer the end: the end cell is not
    // reached while steps are left. Where the line entered its cell only
    // grows: the cells within len and pass_len come first.
    CellCursor cursor(out, ray.ix, ray.iy);
    const double both = std::min(len, std::nextafter(count.pass_len, -1.0));
    for (; left > 0 && entered <= both; --left) {
      LocalCell& cell = cursor.cell();
      cell.space = std::max(cell.space, value);
      ++cell.passes;
      entered = ray.next();
      ray.step(cursor);
    }
    for (; left > 0; --left) {
      LocalCell& cell = cursor.cell();
      if (entered <= len) cell.space = std::max(cell.space, value);
      if (entered < count.pass_len) ++cell.passes;
      entered = ray.next();
      ray.step(cursor);
    }
    finish(cursor.cell(), [&]() { return ray.stepWithin(len, cursor) ? &cursor.cell() : nullptr; });
    return;
  }
  while (left > 0 && (ray.ix != ex || ray.iy != ey)) {
    if (walk.open(entered)) {
      LocalCell& cell = out.at(ray.ix, ray.iy);
      if (entered <= len) cell.space = std::max(cell.space, value);
      if (entered < count.pass_len) ++cell.passes;
    } else if (!end_marked && !(walk.resume() <= std::max(len, count.end))) {
      return;  // no marked tile ahead, nor the end cell
    } else {
      // Stepped over up to three cells before the end: the loop would not
      // have ended there (checked on a copy).
      GridRay skipped = ray;
      double at = entered;
      const int n = skipped.skipTo(std::min(walk.resume() - 0.5 * res, count.end - 3.0 * res), at);
      if (n > 0 && n < left && (skipped.ix != ex || skipped.iy != ey) &&
          (ex - skipped.ix) * ray.sx >= 0 && (ey - skipped.iy) * ray.sy >= 0) {
        ray = skipped, entered = at, left -= n;
        continue;
      }
    }
    entered = ray.next();
    ray.step();
    --left;
  }
  finish(out.at(ray.ix, ray.iy), [&]() -> LocalCell* {
    if (ray.next() > len) return nullptr;
    ray.step();
    return &out.at(ray.ix, ray.iy);
  });
}

}  // namespace fuzzy_slam
