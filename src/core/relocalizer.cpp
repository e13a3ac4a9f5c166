#include "fuzzy_slam/relocalizer.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <stdexcept>

#include "fuzzy_slam/parameter_table.h"
#include "fuzzy_slam/tile_mask.h"

namespace fuzzy_slam {

void validate(const RelocalizationOptions& o) {
  checkRanges(relocalizationParameters(), o);
}

namespace {
// The search's translations: a lattice at the pyramid's cell corners, each
// node the translations [x, x + cell) x [y, y + cell) of its level at one
// heading. Leaves (level 0) carry their exact score, inner nodes their bound.
// Cells are kept relative to their level's free mask (12 bytes a node: the
// open nodes are the search's largest memory).
struct Node {
  float bound;
  uint16_t di, dj;  // cell of its level, from the free mask's first
  uint16_t heading;
  uint8_t level;
  bool operator<(const Node& o) const { return bound < o.bound; }
};
}  // namespace

// The branch and bound's levels over the frozen map.
struct Relocalizer::Levels {
  // Per pyramid level, whether a cell's translations hold a free cell of the
  // map (the laser stands where the map saw free space: eq. 7 below u).
  struct Free {
    int i0 = 0, j0 = 0, width = 0, height = 0;
    std::vector<uint8_t> cells;
    bool at(int i, int j) const {
      i -= i0, j -= j0;
      return i >= 0 && j >= 0 && i < width && j < height &&
             cells[static_cast<size_t>(j) * width + i];
    }
  };
  // Per level k >= 1, every cell a of the grid (offset by origin) holding
  // the largest layer value over cells [a, a + 2^k + 1] in x and y (ceil(255 v)):
  // what a bilinear read of a point moved by a translation in [0, 2^k) cells
  // can read (bounds[0] is empty: leaves are scored).
  int origin_i = 0, origin_j = 0, width = 0, height = 0;
  std::vector<std::vector<uint8_t>> bounds;
  std::vector<Free> free;  // free[k]: level k
  MatchPyramid pyramid;    // level 0 only: the leaves' scores

  Levels(const FuzzyGrid& map, int min_ix, int min_iy, int max_ix, int max_iy, int top,
         Layer layer);
  size_t bytes() const {
    size_t n = 0;
    for (const Free& f : free) n += f.cells.size();
    for (const auto& b : bounds) n += b.size();
    return n;
  }
};

Relocalizer::Levels::Levels(const FuzzyGrid& map, int min_ix, int min_iy, int max_ix, int max_iy,
                            int top, Layer layer)
    : pyramid(map, min_ix, min_iy, max_ix, max_iy, 0, layer) {
  // Zero cells around the box, so that a clamped read beyond it reads 0.
  const int pad = (1 << top) + 3;
  origin_i = min_ix - pad, origin_j = min_iy - pad;
  width = max_ix + 3 - origin_i, height = max_iy + 3 - origin_j;
  const size_t n = static_cast<size_t>(width) * height;
  std::vector<float> v(n, 0.f);
  {
    const DenseLayer d = map.crop(layer, min_ix, min_iy, max_ix - min_ix + 1, max_iy - min_iy + 1);
    for (int y = 0; y < d.height; ++y)
      for (int x = 0; x < d.width; ++x)
        v[static_cast<size_t>(y + pad) * width + (x + pad)] = d.at(x, y);
  }
  // The max of cells a and a + shift along rows, then along columns.
  auto maxShift = [&](int shift) {
    for (int y = 0; y < height; ++y) {
      float* row = &v[static_cast<size_t>(y) * width];
      for (int x = 0; x + shift < width; ++x) row[x] = std::max(row[x], row[x + shift]);
    }
    for (int y = 0; y + shift < height; ++y) {
      float* row = &v[static_cast<size_t>(y) * width];
      const float* next = row + static_cast<size_t>(shift) * width;
      for (int x = 0; x < width; ++x) row[x] = std::max(row[x], next[x]);
    }
  };
  // Level 0: [a, a + 2] (two shifts by 1), not kept; level k: level k - 1's window at a
  // and at a + 2^(k - 1), [a, a + 2^k + 1].
  bounds.assign(static_cast<size_t>(top) + 1, {});
  maxShift(1);
  maxShift(1);
  for (int k = 1; k <= top; ++k) {
    maxShift(1 << (k - 1));
    std::vector<uint8_t>& q = bounds[static_cast<size_t>(k)];
    q.resize(n);
    for (size_t c = 0; c < n; ++c)
      q[c] = static_cast<uint8_t>(std::ceil(std::min(v[c], 1.f) * 255.f));
  }
  // The free masks: level 0 from eq. (7), each level the OR of the 2 x 2 below.
  free.resize(static_cast<size_t>(top) + 1);
  {
    Free& f = free[0];
    f.i0 = min_ix, f.j0 = min_iy;
    f.width = max_ix - min_ix + 1, f.height = max_iy - min_iy + 1;
    f.cells.assign(static_cast<size_t>(f.width) * f.height, 0);
    const float u = static_cast<float>(map.unknownLevel());
    map.forEachCell(Layer::Combined, [&](int ix, int iy, float val, bool known) {
      if (known && val < u && ix >= min_ix && iy >= min_iy && ix <= max_ix && iy <= max_iy)
        f.cells[static_cast<size_t>(iy - min_iy) * f.width + (ix - min_ix)] = 1;
    });
  }
  for (int k = 1; k <= top; ++k) {
    const Free& f = free[static_cast<size_t>(k - 1)];
    Free& c = free[static_cast<size_t>(k)];
    c.i0 = f.i0 >> 1, c.j0 = f.j0 >> 1;
    c.width = ((f.i0 + f.width - 1) >> 1) - c.i0 + 1;
    c.height = ((f.j0 + f.height - 1) >> 1) - c.j0 + 1;
    c.cells.assign(static_cast<size_t>(c.width) * c.height, 0);
    for (int j = 0; j < f.height; ++j)
      for (int i = 0; i < f.width; ++i)
        if (f.cells[static_cast<size_t>(j) * f.width + i])
          c.cells[static_cast<size_t>(((f.j0 + j) >> 1) - c.j0) * c.width +
                  (((f.i0 + i) >> 1) - c.i0)] = 1;
  }
}

// One global search, resumable: run() goes on where the last call stopped.
// Phase 1 pushes the top level's nodes at every heading, then pops best
// first to the best leaf; it is polished and judged (loop thresholds);
// phase 2 goes on with the same open nodes (the ones below the ambiguity
// threshold dropped) for the best leaf far from it (the ambiguity check).
struct Relocalizer::Search {
  const Levels& lv;
  const FuzzyGrid& map;
  const LoopClosureOptions& loops;
  const RegistrationOptions& fine;
  const size_t max_bounds;
  const int top;
  uint64_t seed;
  std::vector<WeightedPoint> sub;
  MatchPyramid::Points pts;
  std::vector<double> headings;
  // Per heading, the points turned by it, in cells: x then y.
  std::vector<std::vector<float>> turned;

  enum class Phase { Top, First, Second, Done } phase = Phase::Top;
  size_t cursor = 0;       // top nodes pushed so far (phase Top)
  std::vector<Node> open;  // a max-heap on bound
  double threshold = 0.0;  // nodes below it are not pushed
  size_t give_up = 0;      // the bounds at which the phase gives up
  Node first{};
  GlobalMatch m;
  bool ambiguous = false;  // refused for a second optimum

  // Per heading, the translations the prefilter keeps: boxes of grid cells
  // (inclusive) around the candidate places near that heading; empty: all.
  std::vector<std::vector<CellBox>> near;

  Search(const Levels& levels, const FuzzyGrid& grid, const LoopClosureOptions& lo,
         const RegistrationOptions& fi, const RelocalizationOptions& o,
         const std::vector<WeightedPoint>& points, uint64_t sd,
         const std::vector<PlaceIndex::Candidate>& candidates, double radius, double tolerance)
      : lv(levels),
        map(grid),
        loops(lo),
        fine(fi),
        max_bounds(static_cast<size_t>(o.max_bounds)),
        top(o.pyramid_levels),
        seed(sd) {
    sub = uniformSubsample(points, static_cast<size_t>(o.max_points));
    if (sub.size() < 10) {
      m.reason = "too few points in the scan";
      phase = Phase::Done;
      return;
    }
    for (WeightedPoint& wp : sub) wp.w = 1.f;  // as registration counts them
    pts = MatchPyramid::prepare(sub);
    // Headings a step apart that moves the points' RMS range about a cell.
    double r2 = 0.0;
    for (const WeightedPoint& wp : sub) r2 += wp.p.x * wp.p.x + wp.p.y * wp.p.y;
    const double range = std::max(1.0, std::sqrt(r2 / sub.size()));
    const double res = map.resolution();
    const int n_headings = static_cast<int>(std::ceil(2 * M_PI / std::atan2(res, range)));
    headings.resize(static_cast<size_t>(n_headings));
    for (int h = 0; h < n_headings; ++h)
      headings[static_cast<size_t>(h)] = -M_PI + 2 * M_PI * h / n_headings;
    const double inv = 1.0 / res;
    turned.resize(headings.size());
    for (size_t k = 0; k < headings.size(); ++k) {
      const double c = std::cos(headings[k]) * inv, s = std::sin(headings[k]) * inv;
      std::vector<float>& t = turned[k];
      t.resize(2 * pts.x.size());
      for (size_t n = 0; n < pts.x.size(); ++n) {
        t[n] = static_cast<float>(c * pts.x[n] - s * pts.y[n]);
        t[pts.x.size() + n] = static_cast<float>(s * pts.x[n] + c * pts.y[n]);
      }
    }
    // Phase 1 keeps the nodes phase 2 may need: its threshold is at least
    // ambiguity_ratio times a leaf reaching the floor (min_overlap x min_score:
    // the grid score bounds the registration's, unit weights).
    threshold = loops.ambiguity_ratio * floor();
    give_up = max_bounds;
    if (!candidates.empty()) {
      near.resize(headings.size());
      for (size_t k = 0; k < headings.size(); ++k)
        for (const PlaceIndex::Candidate& c : candidates)
          if (std::abs(normalizeAngleDiff(headings[k] - c.pose.theta)) <= tolerance)
            near[k].push_back(cellsAround(c.pose.x, c.pose.y, radius, res));
    }
  }
  // Whether a node's translations (grid cells [i 2^level, (i + 1) 2^level))
  // meet a kept place's box at its heading (always without the prefilter).
  bool kept(int level, int heading, int i, int j) const {
    if (near.empty()) return true;
    const int i0 = i << level, j0 = j << level, i1 = ((i + 1) << level) - 1,
              j1 = ((j + 1) << level) - 1;
    for (const CellBox& b : near[static_cast<size_t>(heading)])
      if (i0 <= b.ix1 && i1 >= b.ix0 && j0 <= b.iy1 && j1 >= b.iy0) return true;
    return false;
  }
  double floor() const { return loops.min_overlap * loops.min_score; }
  double cellSize(int level) const { return map.resolution() * (1 << level); }
  int cellI(const Node& n) const { return lv.free[n.level].i0 + n.di; }
  int cellJ(const Node& n) const { return lv.free[n.level].j0 + n.dj; }
  Pose2D poseOf(const Node& n) const {
    const double c = cellSize(n.level);
    return Pose2D(cellI(n) * c, cellJ(n) * c, headings[n.heading]);
  }
  size_t bytes() const { return open.capacity() * sizeof(Node); }

  // The bound of level `level` >= 1 over the node's translations: each point
  // reads the largest value its bilinear reads can blend (Levels::bounds).
  double bound(int level, int heading, int i, int j) const {
    const std::vector<uint8_t>& cells = lv.bounds[static_cast<size_t>(level)];
    const std::vector<float>& t = turned[static_cast<size_t>(heading)];
    const size_t n = pts.x.size();
    // The translation's first cell, as the bilinear read's lower cell index.
    const float tx = static_cast<float>(i * (1 << level) - 0.5 - lv.origin_i);
    const float ty = static_cast<float>(j * (1 << level) - 0.5 - lv.origin_j);
    const float hi_u = static_cast<float>(lv.width - 1), hi_v = static_cast<float>(lv.height - 1);
    const int w = lv.width;
    unsigned sum = 0;
    for (size_t k = 0; k < n; ++k) {
      const float u = std::clamp(t[k] + tx, 0.f, hi_u), v = std::clamp(t[n + k] + ty, 0.f, hi_v);
      sum += cells[static_cast<size_t>(v) * w + static_cast<size_t>(u)];
    }
    return sum / (255.0 * n);
  }
  // Phase 2's nodes: those holding a pose away from the first optimum.
  bool reaches(const Node& n) const {
    const Pose2D p = poseOf(n);
    if (std::abs(normalizeAngleDiff(p.theta - m.pose.theta)) > loops.ambiguity_angle) return true;
    if (n.level == 0) return std::hypot(p.x - m.pose.x, p.y - m.pose.y) > loops.ambiguity_distance;
    const double size = cellSize(n.level);
    const double dx = std::max(std::abs(p.x - m.pose.x), std::abs(p.x + size - m.pose.x));
    const double dy = std::max(std::abs(p.y - m.pose.y), std::abs(p.y + size - m.pose.y));
    return std::hypot(dx, dy) > loops.ambiguity_distance;
  }
  void push(int level, int heading, int i, int j) {
    const Levels::Free& f = lv.free[static_cast<size_t>(level)];
    if (!f.at(i, j) || !kept(level, heading, i, j)) return;
    Node n{0.f, static_cast<uint16_t>(i - f.i0), static_cast<uint16_t>(j - f.j0),
           static_cast<uint16_t>(heading), static_cast<uint8_t>(level)};
    if (phase == Phase::Second && !reaches(n)) return;
    ++m.bounds;
    n.bound = static_cast<float>(level == 0 ? lv.pyramid.score(0, pts, poseOf(n))
                                            : bound(level, heading, i, j));
    // Every leaf scored raises phase 1's threshold: the optimum scores at
    // least as well, and phase 2 keeps nodes from ambiguity_ratio of it up.
    if (level == 0 && phase != Phase::Second)
      threshold = std::max(threshold, loops.ambiguity_ratio * n.bound);
    if (n.bound >= threshold) {
      open.push_back(n);
      std::push_heap(open.begin(), open.end());
    }
  }
  Node pop() {
    std::pop_heap(open.begin(), open.end());
    const Node n = open.back();
    open.pop_back();
    return n;
  }
  void finish(const std::string& reason, bool accepted = false) {
    m.reason = reason;
    m.accepted = accepted;
    phase = Phase::Done;
    std::vector<Node>().swap(open);
  }
  // The first optimum found: polished by the mapper's registration on the
  // strict crop (eq. 8), judged, and phase 2 set up.
  void polish() {
    const RegistrationResult r = ScanRegistration(fine).registerScan(sub, map, poseOf(first), seed);
    m.pose = r.pose;
    m.score = r.score;
    m.overlap = r.overlap;
    const std::string failure = loopThresholdFailure(m.overlap, m.score, loops);
    if (!failure.empty()) return finish(failure);
    // Ambiguity over the whole map: the best pose away from the first scoring
    // at least ambiguity_ratio of the better of the polished pose's grid
    // score and the first leaf's (the far leaves are scored on the same lattice).
    m.best_grid_score = std::max<double>(lv.pyramid.score(0, pts, m.pose), first.bound);
    threshold = loops.ambiguity_ratio * m.best_grid_score;
    open.erase(std::remove_if(open.begin(), open.end(),
                              [&](const Node& n) { return n.bound < threshold || !reaches(n); }),
               open.end());
    open.shrink_to_fit();
    std::make_heap(open.begin(), open.end());
    give_up = m.bounds + max_bounds;
    phase = Phase::Second;
  }
  // Goes on until done (true) or `limit` more bounds were computed (0: no limit).
  bool run(size_t limit) {
    const size_t stop = limit == 0 ? SIZE_MAX : m.bounds + limit;
    const Levels::Free& t = lv.free[static_cast<size_t>(top)];
    const size_t per_heading = static_cast<size_t>(t.width) * t.height;
    while (phase != Phase::Done) {
      if (m.bounds >= stop) return false;
      if (phase == Phase::Top) {
        if (cursor == per_heading * headings.size()) {
          phase = Phase::First;
          continue;
        }
        const size_t c = cursor++;
        const size_t cell = c % per_heading;
        push(top, static_cast<int>(c / per_heading), t.i0 + static_cast<int>(cell % t.width),
             t.j0 + static_cast<int>(cell / t.width));
        continue;
      }
      const bool second = phase == Phase::Second;
      if (open.empty() || open.front().bound < (second ? threshold : floor())) {
        if (second) {
          finish("accepted", true);
        } else {
          finish("no pose of the map reaches min_score on min_overlap of the points");
        }
        continue;
      }
      const Node n = pop();
      if (second && !reaches(n)) continue;
      if (n.level == 0) {
        if (!second) {
          first = n;
          polish();
          continue;
        }
        m.second_pose = poseOf(n);
        m.second_score = n.bound;
        ambiguous = true;
        finish("ambiguous: second optimum " + std::to_string(m.second_score) + " vs " +
               std::to_string(m.best_grid_score));
        continue;
      }
      if (m.bounds >= give_up) {
        finish(second ? "the ambiguity check spent its budget (relocalization/max_bounds)"
                      : "the search spent its budget (relocalization/max_bounds) without an "
                        "optimum");
        continue;
      }
      const int i = cellI(n), j = cellJ(n);
      for (int dj = 0; dj < 2; ++dj)
        for (int di = 0; di < 2; ++di) push(n.level - 1, n.heading, 2 * i + di, 2 * j + dj);
    }
    return true;
  }
};

Relocalizer::Relocalizer(const FuzzyGrid& map, const RelocalizationOptions& options,
                         const LoopClosureOptions& loops, const RegistrationOptions& fine,
                         const OdometryErrorModel& odometry, const DriftBound& unmeasured)
    : map_(map),
      options_((validate(options), options)),
      loops_(loops),
      fine_(fine),
      odometry_(odometry),
      unmeasured_(unmeasured) {
  // The polish judges its own score, as the loop detector's (loop_closure.h).
  fine_.min_score = 0.0;
  fine_.min_overlap = 0.0;
  fine_.crop_tolerance = 0.0;
  has_map_ = map_.bounds(min_ix_, min_iy_, max_ix_, max_iy_);
  if (has_map_ && std::max(max_ix_ - min_ix_, max_iy_ - min_iy_) >= 65535)
    throw std::invalid_argument("relocalization: the map is wider than 65535 cells");
}

Relocalizer::~Relocalizer() = default;

const Relocalizer::Levels& Relocalizer::levels() {
  if (!levels_)
    levels_ = std::make_unique<Levels>(map_, min_ix_, min_iy_, max_ix_, max_iy_,
                                       options_.pyramid_levels, fine_.match_layer);
  return *levels_;
}

std::unique_ptr<Relocalizer::Search> Relocalizer::start(const std::vector<WeightedPoint>& points,
                                                        uint64_t seed) {
  // The prefilter's places near which the search runs, at headings within
  // two and a half of the profiles' angular steps of their best rotations.
  std::vector<PlaceIndex::Candidate> candidates;
  double tolerance = 0.0;
  if (options_.place_candidates > 0) {
    const PlaceIndex& index = places();
    candidates = index.rank(points, options_.place_candidates, options_.place_headings);
    tolerance = 2.5 * index.headingStep();
  }
  return std::make_unique<Search>(levels(), map_, loops_, fine_, options_, points, seed, candidates,
                                  options_.place_spacing, tolerance);
}

const PlaceIndex& Relocalizer::places() {
  if (!places_)
    places_ = std::make_unique<PlaceIndex>(map_, options_.place_spacing, options_.place_range);
  return *places_;
}

size_t Relocalizer::memoryBytes() const {
  return (levels_ ? levels_->bytes() : 0) + (places_ ? places_->bytes() : 0) +
         (search_ ? search_->bytes() : 0);
}

void Relocalizer::reset() {
  hypothesis_.reset();
  hypothesis_odom_.reset();
  agreeing_ = 0;
  motion_.clear();
  scans_ = 0;
  search_.reset();
  lost_ = outside_ = false;
  levels_.reset();
  places_.reset();
}

GlobalMatch Relocalizer::search(const std::vector<WeightedPoint>& points, uint64_t seed) {
  if (!has_map_) {
    GlobalMatch m;
    m.reason = "no map to relocalize in";
    return m;
  }
  const std::unique_ptr<Search> s = start(points, seed);
  s->run(0);
  return s->m;
}

Relocalization Relocalizer::verify(const std::vector<WeightedPoint>& points,
                                   const Pose2D& sensor_pose, const std::optional<Pose2D>& odom,
                                   uint64_t seed) {
  // The hypothesis moved by the odometry since its scan: this scan must be
  // found there by the loop detector's search with its ambiguity check (a
  // window of at least loop_closure/window_*, holding the agreement
  // tolerance plus what the odometry can drift in its inner 80 %, as
  // Mapper::confirm).
  Relocalization out;
  const std::optional<Pose2D> step = odom && hypothesis_odom_
                                         ? std::optional<Pose2D>(hypothesis_odom_->between(*odom))
                                         : std::nullopt;
  DriftBound allowed{options_.agreement_xy, options_.agreement_theta};
  const DriftBound drift =
      step ? plausibleDrift(odometry_, motion_) : DriftBound{unmeasured_.xy, unmeasured_.theta};
  allowed.xy += drift.xy, allowed.theta += drift.theta;
  const Pose2D predicted = step ? hypothesis_->compose(*step) : *hypothesis_;
  constexpr double kInner = 0.8;
  LoopClosureOptions wide = loops_;
  wide.window_xy = std::max(wide.window_xy, allowed.xy / kInner);
  wide.window_theta = std::min(std::max(wide.window_theta, allowed.theta / kInner), 0.99 * M_PI);
  const LoopMatch r =
      LoopDetector(wide, fine_).match(points, map_, predicted.compose(sensor_pose), seed);
  const Pose2D base = r.pose.compose(sensor_pose.inverse());
  out.match.pose = r.pose, out.match.score = r.score, out.match.overlap = r.overlap;
  out.match.second_score = r.second_score, out.match.second_pose = r.second_pose;
  if (r.accepted && within(predicted.between(base), allowed)) {
    hypothesis_ = base;
    hypothesis_odom_ = odom;
    motion_.clear();
    ++agreeing_;
    return countAgreement(out, r.pose, "relocalized: " + std::to_string(agreeing_) + " scans agree",
                          "");
  }
  char buf[200];
  std::snprintf(buf, sizeof(buf),
                "the global optimum's next scan does not agree (%s; %.2f m / %.1f deg off "
                "the odometry); searching again",
                r.reason.c_str(), predicted.between(base).norm(),
                predicted.between(base).theta * 180 / M_PI);
  out.reason = buf;
  hypothesis_.reset();
  agreeing_ = 0;
  return out;
}

Relocalization Relocalizer::add(const std::vector<WeightedPoint>& points, const Pose2D& sensor_pose,
                                const std::optional<Pose2D>& odom, uint64_t seed) {
  if (odom && last_odom_) {
    const Pose2D d = last_odom_->between(*odom);
    motion_.add(d);
    search_motion_.add(d);
  }
  last_odom_ = odom;
  ++scans_;
  Relocalization out;
  if (hypothesis_) {
    out = verify(points, sensor_pose, odom, seed);
    if (out.agreeing > 0) return out;
  }
  if (!search_) {
    // A new global search starts on every search_every-th scan.
    if ((scans_ - 1) % static_cast<size_t>(options_.search_every) != 0) {
      if (out.reason.empty()) out.reason = "waiting for the next global search";
      out.lost = lost_;
      return out;
    }
    if (!has_map_) {
      out.reason = "no map to relocalize in";
      out.lost = lost_ = true;
      return out;
    }
    search_ = start(points, seed);
    search_odom_ = odom;
    search_sensor_ = sensor_pose;
    search_motion_.clear();
    search_scan_ = scans_;
  }
  // Without odometry nothing carries a searched scan's optimum to a later
  // scan: the search runs on its scan alone.
  const size_t before = search_->m.bounds;
  const int per_scan = outside_ ? options_.lost_bounds_per_scan : options_.bounds_per_scan;
  const bool done = search_->run(search_odom_ ? static_cast<size_t>(per_scan) : 0);
  out.bounds = search_->m.bounds - before;
  if (!done) {
    out.reason = "global search under way (" + std::to_string(scans_ - search_scan_ + 1) +
                 " scans, " + std::to_string(search_->m.bounds) + " bounds so far)";
    out.lost = lost_;
    return out;
  }
  out.match = search_->m;
  lost_ = !out.match.accepted;
  outside_ = lost_ && !search_->ambiguous;
  search_.reset();
  if (!out.match.accepted) {
    out.reason = out.match.reason;
    out.lost = true;
    return out;
  }
  // The optimum is the searched scan's; a later scan verifies it, moved by
  // the odometry since.
  hypothesis_ = out.match.pose.compose(search_sensor_.inverse());
  hypothesis_odom_ = search_odom_;
  motion_ = search_motion_;
  agreeing_ = 1;
  if (search_scan_ != scans_) {
    const GlobalMatch found = out.match;
    const size_t bounds = out.bounds;
    out = verify(points, sensor_pose, odom, seed);
    out.bounds = bounds;
    if (out.agreeing == 0) out.reason = "global optimum found; " + out.reason;
    if (!out.placed) out.match = found;
    return out;
  }
  return countAgreement(out, out.match.pose, "relocalized by one scan", "global optimum found; ");
}

Relocalization& Relocalizer::countAgreement(Relocalization& out, const Pose2D& laser,
                                            const std::string& placed_reason,
                                            const std::string& prefix) {
  out.agreeing = agreeing_;
  if (agreeing_ >= options_.agreeing_scans) {
    out.placed = true;
    out.laser_pose = laser;
    out.reason = placed_reason;
    reset();
    return out;
  }
  out.reason = prefix + std::to_string(agreeing_) + " of " +
               std::to_string(options_.agreeing_scans) + " scans agree";
  return out;
}

}  // namespace fuzzy_slam
