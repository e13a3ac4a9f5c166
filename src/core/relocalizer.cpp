#include "fuzzy_slam/relocalizer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <queue>

#include "fuzzy_slam/parameter_table.h"

namespace fuzzy_slam {

void validate(const RelocalizationOptions& o) {
  checkRanges(relocalizationParameters(), o);
}

namespace {
// The search's translations: a lattice at the pyramid's cell corners, each
// node the translations [x, x + cell) x [y, y + cell) of its level at one
// heading. Leaves (level 0) carry their exact score, inner nodes their bound.
struct Node {
  float bound;
  int16_t level;
  int32_t heading;
  int32_t i, j;  // cell of its level
  bool operator<(const Node& o) const { return bound < o.bound; }
};

}  // namespace

// The search state shared by the first optimum and the ambiguity check.
struct RelocalizerSearch {
  const Relocalizer& r;
  const MatchPyramid::Points& pts;
  const std::vector<double>& headings;
  // Per heading, the points turned by it, in cells: x then y.
  std::vector<std::vector<float>> turned;
  int top;

  RelocalizerSearch(const Relocalizer& reloc, const MatchPyramid::Points& p,
                    const std::vector<double>& h, int levels)
      : r(reloc), pts(p), headings(h), top(levels) {
    const double inv = 1.0 / r.map_.resolution();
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
  }
  double cellSize(int level) const { return r.map_.resolution() * (1 << level); }
  Pose2D poseOf(const Node& n) const {
    const double c = cellSize(n.level);
    return Pose2D(n.i * c, n.j * c, headings[static_cast<size_t>(n.heading)]);
  }
  // The bound of level `level` >= 1 (or level 0's region) over the node's
  // translations: each point reads the largest value its bilinear reads can
  // blend (BoundLevel).
  double bound(int level, int heading, int i, int j) const {
    const std::vector<uint8_t>& cells = r.bounds_[static_cast<size_t>(level)].cells;
    const std::vector<float>& t = turned[static_cast<size_t>(heading)];
    const size_t n = pts.x.size();
    // The translation's first cell, as the bilinear read's lower cell index.
    const float tx = static_cast<float>(i * (1 << level) - 0.5 - r.origin_i_);
    const float ty = static_cast<float>(j * (1 << level) - 0.5 - r.origin_j_);
    const float hi_u = static_cast<float>(r.width_ - 1), hi_v = static_cast<float>(r.height_ - 1);
    const int w = r.width_;
    unsigned sum = 0;
    for (size_t k = 0; k < n; ++k) {
      const float u = std::clamp(t[k] + tx, 0.f, hi_u), v = std::clamp(t[n + k] + ty, 0.f, hi_v);
      sum += cells[static_cast<size_t>(v) * w + static_cast<size_t>(u)];
    }
    return sum / (255.0 * n);
  }
  // Best-first branch and bound: the best leaf scoring at least `threshold`
  // among the nodes `reaches` admits (a leaf: its pose), or none; false in
  // `done` when `budget` bounds gave no answer.
  template <class Reaches>
  std::optional<Node> best(double threshold, Reaches&& reaches, size_t budget, size_t& bounds,
                           bool& done) const {
    std::priority_queue<Node> open;
    auto push = [&](int level, int heading, int i, int j) {
      if (!r.free_[static_cast<size_t>(level)].at(i, j)) return;
      Node n{0.f, static_cast<int16_t>(level), heading, i, j};
      const Pose2D p = poseOf(n);
      if (!reaches(n, p, cellSize(level))) return;
      ++bounds;
      n.bound = static_cast<float>(level == 0 ? r.pyramid_->score(0, pts, p)
                                              : bound(level, heading, i, j));
      if (n.bound >= threshold) open.push(n);
    };
    const Relocalizer::FreeLevel& t = r.free_[static_cast<size_t>(top)];
    for (int h = 0; h < static_cast<int>(headings.size()); ++h)
      for (int j = t.j0; j < t.j0 + t.height; ++j)
        for (int i = t.i0; i < t.i0 + t.width; ++i) push(top, h, i, j);
    done = true;
    while (!open.empty()) {
      const Node n = open.top();
      open.pop();
      if (n.level == 0) return n;
      if (bounds >= budget) {
        done = false;
        return std::nullopt;
      }
      for (int dj = 0; dj < 2; ++dj)
        for (int di = 0; di < 2; ++di) push(n.level - 1, n.heading, 2 * n.i + di, 2 * n.j + dj);
    }
    return std::nullopt;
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
  if (!map_.bounds(min_ix_, min_iy_, max_ix_, max_iy_)) return;
  pyramid_ = std::make_unique<MatchPyramid>(map_, min_ix_, min_iy_, max_ix_, max_iy_, 0,
                                            fine_.match_layer);
  const int top = options_.pyramid_levels;
  buildBounds(top);
  // The free masks: level 0 from eq. (7), each level the OR of the 2 x 2 below.
  free_.resize(static_cast<size_t>(top) + 1);
  {
    FreeLevel& f = free_[0];
    f.i0 = min_ix_, f.j0 = min_iy_;
    f.width = max_ix_ - min_ix_ + 1, f.height = max_iy_ - min_iy_ + 1;
    f.cells.assign(static_cast<size_t>(f.width) * f.height, 0);
    const float u = static_cast<float>(map_.unknownLevel());
    map_.forEachCell(Layer::Combined, [&](int ix, int iy, float v, bool known) {
      if (known && v < u && ix >= min_ix_ && iy >= min_iy_ && ix <= max_ix_ && iy <= max_iy_)
        f.cells[static_cast<size_t>(iy - min_iy_) * f.width + (ix - min_ix_)] = 1;
    });
  }
  for (int k = 1; k <= top; ++k) {
    const FreeLevel& f = free_[static_cast<size_t>(k - 1)];
    FreeLevel& c = free_[static_cast<size_t>(k)];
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

void Relocalizer::buildBounds(int top) {
  // Zero cells around the box, so that a clamped read beyond it reads 0.
  const int pad = (1 << top) + 3;
  origin_i_ = min_ix_ - pad, origin_j_ = min_iy_ - pad;
  width_ = max_ix_ + 3 - origin_i_, height_ = max_iy_ + 3 - origin_j_;
  const size_t n = static_cast<size_t>(width_) * height_;
  std::vector<float> layer(n, 0.f);
  const DenseLayer d =
      map_.crop(fine_.match_layer, min_ix_, min_iy_, max_ix_ - min_ix_ + 1, max_iy_ - min_iy_ + 1);
  for (int y = 0; y < d.height; ++y)
    for (int x = 0; x < d.width; ++x)
      layer[static_cast<size_t>(y + pad) * width_ + (x + pad)] = d.at(x, y);
  // The max of cells a and a + shift along rows, then along columns.
  auto maxShift = [&](std::vector<float>& v, int shift) {
    for (int y = 0; y < height_; ++y) {
      float* row = &v[static_cast<size_t>(y) * width_];
      for (int x = 0; x + shift < width_; ++x) row[x] = std::max(row[x], row[x + shift]);
    }
    for (int y = 0; y + shift < height_; ++y) {
      float* row = &v[static_cast<size_t>(y) * width_];
      const float* next = row + static_cast<size_t>(shift) * width_;
      for (int x = 0; x < width_; ++x) row[x] = std::max(row[x], next[x]);
    }
  };
  // Level 0: [a, a + 2] (two shifts by 1), not kept; level k: level k - 1's window at a
  // and at a + 2^(k - 1), [a, a + 2^k + 1].
  bounds_.assign(static_cast<size_t>(top) + 1, BoundLevel());
  maxShift(layer, 1);
  maxShift(layer, 1);
  for (int k = 0; k <= top; ++k) {
    if (k > 0) maxShift(layer, 1 << (k - 1));
    if (k == 0) continue;  // level 0's leaves are scored, not bounded
    std::vector<uint8_t>& q = bounds_[static_cast<size_t>(k)].cells;
    q.resize(n);
    for (size_t c = 0; c < n; ++c)
      q[c] = static_cast<uint8_t>(std::ceil(std::min(layer[c], 1.f) * 255.f));
  }
}

size_t Relocalizer::memoryBytes() const {
  size_t bytes = 0;
  for (const FreeLevel& f : free_) bytes += f.cells.size();
  for (const BoundLevel& b : bounds_) bytes += b.cells.size();
  return bytes;
}

void Relocalizer::reset() {
  hypothesis_.reset();
  agreeing_ = 0;
  motion_.clear();
  scans_ = 0;
}

GlobalMatch Relocalizer::search(const std::vector<WeightedPoint>& points, uint64_t seed) const {
  GlobalMatch m;
  if (!pyramid_) {
    m.reason = "no map to relocalize in";
    return m;
  }
  std::vector<WeightedPoint> sub =
      uniformSubsample(points, static_cast<size_t>(options_.max_points));
  if (sub.size() < 10) {
    m.reason = "too few points in the scan";
    return m;
  }
  for (WeightedPoint& wp : sub) wp.w = 1.f;  // as registration counts them
  const MatchPyramid::Points pts = MatchPyramid::prepare(sub);
  // Headings a step apart that moves the points' RMS range about a cell.
  double r2 = 0.0;
  for (const WeightedPoint& wp : sub) r2 += wp.p.x * wp.p.x + wp.p.y * wp.p.y;
  const double range = std::max(1.0, std::sqrt(r2 / sub.size()));
  const double res = map_.resolution();
  const int n_headings = static_cast<int>(std::ceil(2 * M_PI / std::atan2(res, range)));
  std::vector<double> headings(static_cast<size_t>(n_headings));
  for (int h = 0; h < n_headings; ++h)
    headings[static_cast<size_t>(h)] = -M_PI + 2 * M_PI * h / n_headings;

  const RelocalizerSearch s(*this, pts, headings, options_.pyramid_levels);
  const size_t budget = static_cast<size_t>(options_.max_bounds);

  // 1. The best pose of the map at any heading. Its grid score bounds the
  //    registration's (overlap x score, unit weights): below min_overlap x
  //    min_score no pose can be accepted.
  const double floor = loops_.min_overlap * loops_.min_score;
  bool done = true;
  const auto first = s.best(
      floor, [](const Node&, const Pose2D&, double) { return true; }, budget, m.bounds, done);
  if (!done) {
    m.reason = "the search spent its budget (relocalization/max_bounds) without an optimum";
    return m;
  }
  if (!first) {
    m.reason = "no pose of the map reaches min_score on min_overlap of the points";
    return m;
  }
  // 2. Polished by the mapper's registration on the strict crop (eq. 8).
  const RegistrationResult r =
      ScanRegistration(fine_).registerScan(sub, map_, s.poseOf(*first), seed);
  m.pose = r.pose;
  m.score = r.score;
  m.overlap = r.overlap;
  m.reason = loopThresholdFailure(m.overlap, m.score, loops_);
  if (!m.reason.empty()) return m;
  // 3. Ambiguity over the whole map: the best pose away from the first
  //    scoring at least ambiguity_ratio of it (a corridor, a repeated room).
  m.best_grid_score = pyramid_->score(0, pts, m.pose);
  // Against the better of the polished pose's score and the first leaf's
  // (the far leaves are scored on the same lattice).
  m.best_grid_score = std::max<double>(m.best_grid_score, first->bound);
  const double threshold = loops_.ambiguity_ratio * m.best_grid_score;
  auto reaches = [&](const Node& n, const Pose2D& p, double size) {
    if (std::abs(normalizeAngleDiff(p.theta - m.pose.theta)) > loops_.ambiguity_angle) return true;
    if (n.level == 0) return std::hypot(p.x - m.pose.x, p.y - m.pose.y) > loops_.ambiguity_distance;
    const double dx = std::max(std::abs(p.x - m.pose.x), std::abs(p.x + size - m.pose.x));
    const double dy = std::max(std::abs(p.y - m.pose.y), std::abs(p.y + size - m.pose.y));
    return std::hypot(dx, dy) > loops_.ambiguity_distance;
  };
  const auto second = s.best(threshold, reaches, m.bounds + budget, m.bounds, done);
  if (!done) {
    m.reason = "the ambiguity check spent its budget (relocalization/max_bounds)";
    return m;
  }
  if (second) {
    m.second_pose = s.poseOf(*second);
    m.second_score = second->bound;
    m.reason = "ambiguous: second optimum " + std::to_string(m.second_score) + " vs " +
               std::to_string(m.best_grid_score);
    return m;
  }
  m.accepted = true;
  m.reason = "accepted";
  return m;
}

Relocalization Relocalizer::add(const std::vector<WeightedPoint>& points, const Pose2D& sensor_pose,
                                const std::optional<Pose2D>& odom, uint64_t seed) {
  Relocalization out;
  if (odom && last_odom_) motion_.add(last_odom_->between(*odom));
  const std::optional<Pose2D> step =
      odom && last_odom_ ? std::optional<Pose2D>(last_odom_->between(*odom)) : std::nullopt;
  last_odom_ = odom;
  ++scans_;
  if (hypothesis_) {
    // The hypothesis moved by the odometry: this scan must be found there by
    // the loop detector's search with its ambiguity check (a window of at
    // least loop_closure/window_*, holding the agreement tolerance plus what
    // the odometry can drift in its inner 80 %, as Mapper::confirm).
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
    char buf[200];
    if (r.accepted && within(predicted.between(base), allowed)) {
      hypothesis_ = base;
      motion_.clear();
      out.agreeing = ++agreeing_;
      if (agreeing_ >= options_.agreeing_scans) {
        out.placed = true;
        out.laser_pose = r.pose;
        out.reason = "relocalized: " + std::to_string(agreeing_) + " scans agree";
        reset();
        return out;
      }
      out.reason = std::to_string(agreeing_) + " of " + std::to_string(options_.agreeing_scans) +
                   " scans agree";
      return out;
    }
    std::snprintf(buf, sizeof(buf),
                  "the global optimum's next scan does not agree (%s; %.2f m / %.1f deg off "
                  "the odometry); searching again",
                  r.reason.c_str(), predicted.between(base).norm(),
                  predicted.between(base).theta * 180 / M_PI);
    out.reason = buf;
    hypothesis_.reset();
    agreeing_ = 0;
  }
  // While no hypothesis stands, the global search runs on every
  // search_every-th scan (its CPU spread over those scans).
  if ((scans_ - 1) % static_cast<size_t>(options_.search_every) != 0) {
    if (out.reason.empty()) out.reason = "waiting for the next global search";
    return out;
  }
  out.match = search(points, seed);
  if (!out.match.accepted) {
    out.reason = out.match.reason;
    return out;
  }
  hypothesis_ = out.match.pose.compose(sensor_pose.inverse());
  motion_.clear();
  out.agreeing = agreeing_ = 1;
  if (agreeing_ >= options_.agreeing_scans) {
    out.placed = true;
    out.laser_pose = out.match.pose;
    out.reason = "relocalized by one scan";
    reset();
    return out;
  }
  out.reason =
      "global optimum found; 1 of " + std::to_string(options_.agreeing_scans) + " scans agree";
  return out;
}

}  // namespace fuzzy_slam
