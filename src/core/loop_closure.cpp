#include "fuzzy_slam/loop_closure.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <queue>
#include <stdexcept>

#include "fuzzy_slam/cuckoo_search.h"
#include "fuzzy_slam/match_pyramid.h"
#include "fuzzy_slam/parameter_table.h"

namespace fuzzy_slam {

void validate(const LoopClosureOptions& o) {
  checkRanges(loopClosureParameters(), o);
  requireNotBelow("loop_closure/evaluations", o.evaluations, "loop_closure/nests", o.nests);
}

namespace {
// The fewest points a submap is matched with, after thinning to max_points:
// the wide search also needs this many on cells the older submap has seen;
// a tracked loop, accepted without the ambiguity check, needs more.
constexpr size_t kMinMatchPoints = 10;
constexpr size_t kMinTrackPoints = 20;

// The opening match() and track() share: `m` starts, not accepted, at the
// prediction; returns the submap's points thinned to `max_points`, or none
// (m.reason set) when fewer than `min_points` are left.
std::vector<WeightedPoint> openMatch(const std::vector<WeightedPoint>& points, int max_points,
                                     size_t min_points, const Pose2D& predicted, LoopMatch& m) {
  m.pose = predicted;
  std::vector<WeightedPoint> pts = uniformSubsample(points, static_cast<size_t>(max_points));
  if (pts.size() < min_points) {
    m.reason = "too few points in the submap";
    pts.clear();
  }
  return pts;
}

// An optimum this close to the edge of its search window (as a fraction of the
// half-widths) may be the flank of a better one beyond it, or a lookalike the
// window only just reaches.
bool nearWindowEdge(const Pose2D& shift, double window_xy, double window_theta) {
  constexpr double kEdge = 0.8;
  return std::abs(shift.x) > kEdge * window_xy || std::abs(shift.y) > kEdge * window_xy ||
         std::abs(shift.theta) > kEdge * window_theta;
}
}  // namespace

LoopDetector::LoopDetector(LoopClosureOptions options, RegistrationOptions fine)
    : options_(options), fine_(fine) {
  // The detector judges the scores itself, so the registration never refuses.
  fine_.min_score = 0.0;
  fine_.min_overlap = 0.0;
  // Loop matches are judged on the strict crop (eq. 8 on each point's own
  // cell): the mapper's one-cell tolerance let a wrong loop through
  // (Decisions: loop crop, in bench/RESULTS.md).
  fine_.crop_tolerance = 0.0;
  // The fine registration starts from the wide search's optimum, not from a
  // motion prediction: there is nothing to keep along a flat direction.
  fine_.degenerate_curvature_ratio = 0.0;
}

LoopMatch LoopDetector::match(const std::vector<WeightedPoint>& points, const FuzzyGrid& reference,
                              const Pose2D& predicted, uint64_t seed) const {
  return match(points, reference, predicted, seed, fixedWindow());
}

namespace {
// The coarse-to-fine search of one loop candidate over a pyramid.
class PyramidSearch {
 public:
  PyramidSearch(const MatchPyramid& pyramid, const std::vector<WeightedPoint>& points,
                const Pose2D& predicted, const LoopClosureOptions& o, CuckooOptions co)
      : pyr_(pyramid), pts_(MatchPyramid::prepare(points)), predicted_(predicted), o_(o), co_(co) {
    // The points' RMS range: a turn of cell / range moves them about a cell.
    double r2 = 0.0;
    for (const WeightedPoint& wp : points) r2 += wp.p.x * wp.p.x + wp.p.y * wp.p.y;
    range_ = std::max(1.0, std::sqrt(r2 / std::max<size_t>(points.size(), 1)));
  }

  Pose2D poseOf(const std::vector<double>& d) const {
    return Pose2D(predicted_.x + d[0], predicted_.y + d[1], predicted_.theta + d[2]);
  }
  double score(int level, const Pose2D& p) const { return pyr_.score(level, pts_, p); }
  // The rotation that moves the points about one cell of `level`.
  double turnOf(int level) const { return std::atan2(pyr_.cellSize(level), range_); }

  // Cuckoo search on `level` over the whole window for the best pose
  // `allowed` admits (the others cost nothing).
  template <class Allowed>
  CuckooResult searchWindow(int level, const LoopWindow& w, uint64_t seed, Allowed&& allowed,
                            int& evaluations, const CuckooGiveUp& give_up = {}) const {
    CuckooOptions co = co_;
    co.max_evaluations = o_.evaluations;
    co.nests = o_.nests;
    co.seed = seed;
    const CuckooResult r = CuckooSearch(co).minimize(
        [&](const std::vector<double>& d) {
          const Pose2D p = poseOf(d);
          return allowed(p) ? -score(level, p) : 0.0;
        },
        {-w.xy, -w.xy, -w.theta}, {w.xy, w.xy, w.theta}, {0.0, 0.0, 0.0}, give_up);
    evaluations += r.evaluations;
    return r;
  }

  // The best `count` nests of a search on `level`, each at least a cell (or
  // its turn) from the ones before, best first; only those `allowed` admits
  // scoring at least `min_score` there.
  template <class Allowed>
  std::vector<Pose2D> distinctOptima(const CuckooResult& r, int level, size_t count,
                                     double min_score, Allowed&& allowed) const {
    std::vector<size_t> order(r.nests.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(),
              [&](size_t a, size_t b) { return r.nest_costs[a] < r.nest_costs[b]; });
    std::vector<Pose2D> out;
    for (size_t i : order) {
      if (out.size() >= count) break;
      const Pose2D p = poseOf(r.nests[i]);
      if (!allowed(p) || -r.nest_costs[i] < min_score) continue;
      bool apart = true;
      for (const Pose2D& q : out)
        apart = apart && (std::hypot(p.x - q.x, p.y - q.y) > pyr_.cellSize(level) ||
                          std::abs(normalizeAngleDiff(p.theta - q.theta)) > turnOf(level));
      if (apart) out.push_back(p);
    }
    return out;
  }

  // From a pose found on `level` down to level `to`: on each finer level a
  // Cuckoo search within a cell (and its turn) of the coarser level's
  // optimum, among the poses `allowed` admits.
  template <class Allowed>
  Pose2D refineDown(int level, int to, const Pose2D& start, uint64_t seed, Allowed&& allowed,
                    int& evaluations) const {
    Pose2D p = start;
    for (int k = level - 1; k >= to; --k) {
      const double wxy = pyr_.cellSize(k + 1), wt = 2.0 * turnOf(k + 1);
      CuckooOptions co = co_;
      co.max_evaluations = o_.refine_evaluations;
      co.nests = std::min(co.nests, o_.refine_evaluations);
      co.seed = seed + static_cast<uint64_t>(k) * 31;
      const Pose2D from = p;
      const CuckooResult r = CuckooSearch(co).minimize(
          [&](const std::vector<double>& d) {
            const Pose2D q(from.x + d[0], from.y + d[1], from.theta + d[2]);
            return allowed(q) ? -score(k, q) : 0.0;
          },
          {-wxy, -wxy, -wt}, {wxy, wxy, wt}, {0.0, 0.0, 0.0});
      evaluations += r.evaluations;
      p = Pose2D(from.x + r.best[0], from.y + r.best[1], from.theta + r.best[2]);
    }
    return p;
  }

  // Some pose at heading `theta`, its translation in the window and admitted
  // by `allowed`, that scores at least `threshold` on the grid: best-first
  // branch and bound over the translations down the pyramid from `level`
  // (a cell's bound, MatchPyramid::regionScore, covers every translation in
  // it; `reaches(x, y, size)`: whether a cell may hold an admitted pose).
  // Returns its score, or 0 when there is none or when `budget` bounds gave
  // no answer (then `exhausted` is set).
  template <class Allowed, class Reaches>
  double branchAndBound(int level, double theta, const LoopWindow& w, double threshold,
                        const Pose2D& anchor, Allowed&& allowed, Reaches&& reaches, int budget,
                        Pose2D& at, bool& exhausted, int& evaluations) const {
    exhausted = false;
    struct Node {
      double bound;
      int level;
      double x, y;
      bool operator<(const Node& o) const { return bound < o.bound; }
    };
    std::priority_queue<Node> open;
    auto push = [&](int k, double x, double y) {
      const double size = pyr_.cellSize(k);
      if (!reaches(x, y, size)) return;
      ++evaluations, --budget;
      const double b = pyr_.regionScore(k, pts_, Pose2D(x, y, theta));
      if (b >= threshold) open.push({b, k, x, y});
    };
    // The translations lie on a lattice through `anchor` (whole cells of the
    // grid apart from it): a lookalike along a wall of the grid is then scored
    // at the anchor's sub-cell phase, not up to half a cell off its optimum.
    const double top = pyr_.cellSize(level);
    const double lo_x = predicted_.x - w.xy, lo_y = predicted_.y - w.xy;
    const double x0 = anchor.x - top * std::ceil((anchor.x - lo_x) / top - 1e-9);
    const double y0 = anchor.y - top * std::ceil((anchor.y - lo_y) / top - 1e-9);
    const int nx = static_cast<int>(std::ceil((predicted_.x + w.xy - x0) / top - 1e-9));
    const int ny = static_cast<int>(std::ceil((predicted_.y + w.xy - y0) / top - 1e-9));
    auto inWindow = [&](const Pose2D& p) {
      return std::abs(p.x - predicted_.x) <= w.xy && std::abs(p.y - predicted_.y) <= w.xy;
    };
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) push(level, x0 + i * top, y0 + j * top);
    while (!open.empty()) {
      if (budget <= 0) {
        exhausted = true;
        return 0.0;
      }
      const Node nd = open.top();
      open.pop();
      const double half = pyr_.cellSize(nd.level - 1);
      for (int dj = 0; dj < 2; ++dj)
        for (int di = 0; di < 2; ++di) {
          const double x = nd.x + di * half, y = nd.y + dj * half;
          if (nd.level > 1) {
            push(nd.level - 1, x, y);
            continue;
          }
          const Pose2D p(x, y, theta);  // a translation of the grid itself
          if (!inWindow(p) || !allowed(p)) continue;
          ++evaluations, --budget;
          const double sc = score(0, p);
          if (sc >= threshold) {
            at = p;
            return sc;
          }
        }
    }
    return 0.0;
  }

 private:
  const MatchPyramid& pyr_;
  const MatchPyramid::Points pts_;
  Pose2D predicted_;
  const LoopClosureOptions& o_;
  CuckooOptions co_;
  double range_ = 1.0;
};

// The coarsest level whose cells are at most window / cells_per_window wide,
// between 1 and max_levels.
int topLevel(const LoopWindow& w, double resolution, const LoopClosureOptions& o) {
  int k = 1;
  while (k < o.max_pyramid_levels &&
         resolution * (1 << (k + 1)) <= w.xy / o.coarse_cells_per_window + 1e-9)
    ++k;
  return k;
}

// The level the ambiguity check's branch and bound starts on: from `top` up
// until the window's translations take at most a quarter of its budget in
// cells there (a wide window on fine cells would spend it all on the first
// level), at most kMaxBoundLevels above the grid.
int boundLevel(int top, const LoopWindow& w, double resolution, int budget) {
  constexpr int kMaxBoundLevels = 8;
  int k = top;
  while (k < kMaxBoundLevels) {
    const double n = std::ceil(2.0 * w.xy / (resolution * (1 << k)));
    if (4.0 * n * n <= budget) break;
    ++k;
  }
  return k;
}
}  // namespace

LoopMatch LoopDetector::match(const std::vector<WeightedPoint>& points, const FuzzyGrid& reference,
                              const Pose2D& predicted, uint64_t seed,
                              const LoopWindow& window) const {
  LoopMatch m;
  m.window = window;
  if (!window.covers_uncertainty && !options_.hold_beyond_window) {
    // A lookalike inside the window could not be told from the place beyond
    // it (Decisions: loop window); with hold_beyond_window, LoopConsistency
    // holds what is found until another loop agrees.
    m.reason = "uncertainty beyond the largest window";
    return m;
  }
  auto pts = openMatch(points, options_.max_points, kMinMatchPoints, predicted, m);
  if (pts.empty()) return m;
  // Every point counts the same, as in registration (Decisions: registration
  // point weights).
  for (WeightedPoint& wp : pts) wp.w = 1.f;
  // Eq. (9) for the wide window: the cells of the older submap the points
  // can reach from anywhere in it, with the max-pooled levels above them.
  RegistrationOptions wide = fine_;
  wide.window_xy = window.xy;
  wide.window_theta = window.theta;
  int x0, y0, x1, y1;
  ScanRegistration(wide).footprint(pts, reference, predicted, x0, y0, x1, y1);
  const int top = topLevel(window, reference.resolution(), options_);
  const int bound_top = boundLevel(top, window, reference.resolution(), options_.evaluations);
  const MatchPyramid pyramid(reference, x0, y0, x1, y1, bound_top, fine_.match_layer);
  const PyramidSearch search(pyramid, pts, predicted, options_, wide.cuckoo);
  auto any = [](const Pose2D&) { return true; };
  const size_t optima = static_cast<size_t>(options_.refined_optima);
  const int below = top > 1 ? 1 : 0;  // refined to here, then polished on the grid

  // 1. Cuckoo search on the coarse level over the whole window. Its score
  //    bounds the grid's, which is overlap x score at a pose (unit weights):
  //    below min_overlap x min_score no pose of the window can be accepted.
  //    A search still far below that after a part of its budget is given up.
  const CuckooResult coarse =
      search.searchWindow(top, window, seed, any, m.evaluations,
                          {options_.early_evaluations, -options_.early_min_bound});
  if (coarse.gave_up) {
    m.reason = "no pose in the window reaches early_min_bound within early_evaluations (bound " +
               std::to_string(-coarse.best_cost) + ")";
    return m;
  }
  if (-coarse.best_cost < options_.min_overlap * options_.min_score) {
    m.reason = "no pose in the window reaches min_score on min_overlap of the points (bound " +
               std::to_string(-coarse.best_cost) + ")";
    return m;
  }
  // 2. Its best optima refined level by level; one whose coarse bound is
  //    below the best refined score cannot beat it.
  Pose2D found = predicted;
  double found_score = -1.0;
  uint64_t s = seed + 1;
  for (const Pose2D& start : search.distinctOptima(coarse, top, optima, 0.0, any)) {
    if (search.score(top, start) <= found_score) continue;
    const Pose2D p = search.refineDown(top, below, start, s += 101, any, m.evaluations);
    const double sc = search.score(below, p);
    if (sc > found_score) found = p, found_score = sc;
  }
  // 3. Polish in the mapper's own small window on the strict crop at the
  //    found pose (eq. 8): its score and covariance are the loop edge's.
  const ScanRegistration fine_reg(fine_);
  const RegistrationResult best = fine_reg.registerScan(pts, reference, found, seed + 1);
  m.evaluations += best.evaluations;
  m.pose = best.pose;
  m.score = best.score;
  m.overlap = best.overlap;
  std::copy(best.cov, best.cov + 9, m.cov);
  if (!best.failure.empty() && best.failure.find("score") == std::string::npos &&
      best.failure.find("overlap") == std::string::npos) {
    m.reason = best.failure;
    return m;
  }
  m.reason = loopThresholdFailure(m.overlap, m.score, options_);
  if (!m.reason.empty()) return m;
  // 4. Ambiguity over the whole window: the best pose away from the first.
  //    Each level bounds the finer ones, so an optimum below the ratio on a
  //    coarse level leaves none above it finer down; one above it is refined.
  const double best_all = search.score(0, m.pose);
  const double threshold = options_.ambiguity_ratio * best_all;
  auto far = [&](const Pose2D& p) {
    return std::hypot(p.x - m.pose.x, p.y - m.pose.y) > options_.ambiguity_distance ||
           std::abs(normalizeAngleDiff(p.theta - m.pose.theta)) > options_.ambiguity_angle;
  };
  // At the best heading every translation of the window is searched (branch
  // and bound: a corridor's lookalikes lie along it), at other headings the
  // best optima of a Cuckoo search on the coarse level.
  auto reaches = [&](double x, double y, double size) {
    const double dx = std::max(std::abs(x - m.pose.x), std::abs(x + size - m.pose.x));
    const double dy = std::max(std::abs(y - m.pose.y), std::abs(y + size - m.pose.y));
    return std::hypot(dx, dy) > options_.ambiguity_distance;
  };
  bool exhausted = false;
  m.second_score =
      search.branchAndBound(bound_top, m.pose.theta, window, threshold, m.pose, far, reaches,
                            options_.evaluations, m.second_pose, exhausted, m.evaluations);
  const CuckooResult second = m.second_score < threshold
                                  ? search.searchWindow(top, window, seed + 2, far, m.evaluations)
                                  : CuckooResult();
  if (m.second_score < threshold && -second.best_cost >= threshold) {
    for (const Pose2D& start : search.distinctOptima(second, top, optima, threshold, far)) {
      const Pose2D p = search.refineDown(top, below, start, s += 101, far, m.evaluations);
      if (search.score(below, p) < threshold) continue;
      // Polished as the first one was, and refined on the grid itself among
      // the far poses: the polish may slide back onto the first (points in a
      // narrow cone, turned by its width, lie along the same wall).
      const RegistrationResult r = fine_reg.registerScan(pts, reference, p, s += 101);
      m.evaluations += r.evaluations;
      const Pose2D g = search.refineDown(below, 0, p, s += 101, far, m.evaluations);
      const Pose2D q = far(r.pose) && search.score(0, r.pose) >= search.score(0, g) ? r.pose : g;
      const double sc = far(q) ? search.score(0, q) : 0.0;
      if (sc > m.second_score) m.second_pose = q, m.second_score = sc;
      if (m.second_score >= threshold) break;
    }
  }
  if (m.second_score >= threshold) {
    m.reason = "ambiguous: second optimum " + std::to_string(m.second_score) + " vs " +
               std::to_string(best_all);
    return m;
  }
  // An optimum in the outer fifth of the wide window is refused: the loops
  // accepted there were wrong (Decisions: loop optimum at the window's edge).
  if (nearWindowEdge(predicted.between(m.pose), window.xy, window.theta)) {
    m.reason = "optimum at the edge of the search window";
    return m;
  }
  m.accepted = true;
  m.reason = "accepted";
  return m;
}

std::string loopThresholdFailure(double overlap, double score, const LoopClosureOptions& o) {
  if (overlap < o.min_overlap) return "overlap " + std::to_string(overlap) + " below min_overlap";
  if (score < o.min_score) return "score " + std::to_string(score) + " below min_score";
  return {};
}

double loopScoreFloor(const LoopClosureOptions& o) {
  return std::min(o.min_score, o.weak_min_score);
}

LoopMatch LoopDetector::track(const std::vector<WeightedPoint>& points, const FuzzyGrid& reference,
                              const Pose2D& predicted, uint64_t seed) const {
  return track(points, reference, predicted, seed, fixedWindow());
}

LoopMatch LoopDetector::track(const std::vector<WeightedPoint>& points, const FuzzyGrid& reference,
                              const Pose2D& predicted, uint64_t seed,
                              const LoopWindow& window) const {
  LoopMatch m;
  m.window = {fine_.window_xy, fine_.window_theta};
  const auto pts = openMatch(points, options_.max_points, kMinTrackPoints, predicted, m);
  if (pts.empty()) return m;
  const RegistrationResult r =
      ScanRegistration(fine_).registerScan(pts, reference, predicted, seed);
  // An optimum at the edge of the small window may lie beyond it: the wide
  // search (with its ambiguity check) decides then.
  if (nearWindowEdge(predicted.between(r.pose), fine_.window_xy, fine_.window_theta)) {
    LoopMatch wide = match(points, reference, predicted, seed, window);
    wide.evaluations += r.evaluations;
    return wide;
  }
  m.evaluations = r.evaluations;
  m.overlap = r.overlap;
  m.pose = r.pose;
  m.score = r.score;
  std::copy(r.cov, r.cov + 9, m.cov);
  const std::string failure = loopThresholdFailure(m.overlap, m.score, options_);
  m.accepted = failure.empty();
  m.reason = m.accepted ? "accepted (tracked)" : "tracked: " + failure;
  return m;
}

std::vector<ChainUncertainty> chainUncertainty(const PoseGraph& graph, size_t from,
                                               const LoopClosureOptions* o) {
  const size_t n = graph.nodes().size();
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<ChainUncertainty> u(n, {kInf, kInf});
  if (from >= n) return u;
  // Each edge's sigmas from its information (robust weight included).
  struct Arc {
    size_t to;
    double xy, theta2;
  };
  std::vector<std::vector<Arc>> arcs(n);
  std::optional<LoopClosureOptions> isotropic;
  if (o && o->sequential_registration_weight > 0 && !o->sequential_registration_window) {
    isotropic = *o;
    isotropic->sequential_registration_weight = 0.0;
  }
  for (const PoseGraphEdge& e : graph.edges()) {
    if (!(e.weight > 0.0)) continue;
    const Eigen::Matrix3d info = isotropic && e.kind == EdgeKind::Sequential
                                     ? sequentialInformation(e.measurement, *isotropic)
                                     : e.information;
    const Eigen::Matrix3d cov = (info * e.weight).inverse();
    const double xy = std::sqrt(std::max({cov(0, 0), cov(1, 1), 0.0}));
    const double t2 = std::max(cov(2, 2), 0.0);
    if (!std::isfinite(xy) || !std::isfinite(t2)) continue;
    arcs[e.from].push_back({e.to, xy, t2});
    arcs[e.to].push_back({e.from, xy, t2});
  }
  std::vector<double> theta2(n, kInf);
  using Item = std::pair<double, size_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  u[from].xy = 0.0, theta2[from] = 0.0;
  queue.push({0.0, from});
  while (!queue.empty()) {
    const auto [d, k] = queue.top();
    queue.pop();
    if (d > u[k].xy) continue;
    for (const Arc& a : arcs[k])
      if (d + a.xy < u[a.to].xy) {
        u[a.to].xy = d + a.xy;
        theta2[a.to] = theta2[k] + a.theta2;
        queue.push({u[a.to].xy, a.to});
      }
  }
  for (size_t k = 0; k < n; ++k) u[k].theta = std::sqrt(theta2[k]);
  return u;
}

LoopWindow loopWindow(const ChainUncertainty& u, const LoopClosureOptions& o) {
  LoopWindow w;
  const double max_xy = std::max(o.window_xy, o.max_window_xy);
  const double max_theta = std::max(o.window_theta, o.max_window_theta);
  w.xy = std::clamp(o.window_sigmas * u.xy, o.window_xy, max_xy);
  w.theta = std::clamp(o.window_sigmas * u.theta, o.window_theta, max_theta);
  // Position only: the heading's chain sigma overstates the drift (walls
  // re-align it; Decisions: loop window), max_window_theta bounds it.
  w.covers_uncertainty = o.window_sigmas * u.xy <= max_xy;
  return w;
}

std::vector<LoopTarget> chooseLoopTargets(const std::vector<SubmapPlace>& places, size_t query,
                                          const PoseGraph& graph, const LoopClosureOptions& o) {
  std::vector<LoopTarget> near;
  if (query >= places.size()) return near;
  const SubmapPlace& q = places[query];
  const std::vector<ChainUncertainty> u = chainUncertainty(graph, q.node, &o);
  std::vector<size_t> slot(query, SIZE_MAX);  // per holder: its entry in `near`
  for (size_t j = 0; j < query; ++j) {
    const SubmapPlace& t = places[j];
    const size_t h = t.holder == SIZE_MAX ? j : t.holder;
    if (q.path_start - t.path_end < o.min_path_separation || h >= query || !places[h].matchable)
      continue;
    LoopTarget c;
    c.submap = h;
    c.distance = std::hypot(t.anchor.x - q.anchor.x, t.anchor.y - q.anchor.y);
    const size_t node = places[h].node;
    c.window = loopWindow(node < u.size() ? u[node] : ChainUncertainty{}, o);
    if (c.distance > o.search_radius + (c.window.xy - o.window_xy)) continue;
    if (slot[h] == SIZE_MAX) {
      slot[h] = near.size();
      near.push_back(c);
    } else if (c.distance < near[slot[h]].distance) {
      near[slot[h]].distance = c.distance;
    }
  }
  std::sort(near.begin(), near.end(), [](const LoopTarget& a, const LoopTarget& b) {
    return a.distance < b.distance || (a.distance == b.distance && a.submap < b.submap);
  });
  if (near.size() > static_cast<size_t>(o.max_candidates)) near.resize(o.max_candidates);
  return near;
}

Eigen::Matrix3d loopInformation(const double cov[9], const LoopClosureOptions& o) {
  Eigen::Matrix3d c;
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) c(i, k) = cov[i * 3 + k];
  c = 0.5 * (c + c.transpose());
  // Floor the standard deviations: scale the axes so that each variance is at
  // least the floor's, keeping the correlations.
  const double floor[3] = {o.loop_sigma_xy_min * o.loop_sigma_xy_min,
                           o.loop_sigma_xy_min * o.loop_sigma_xy_min,
                           o.loop_sigma_theta_min * o.loop_sigma_theta_min};
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(c);
  Eigen::Vector3d ev = es.eigenvalues().cwiseMax(1e-12);
  c = es.eigenvectors() * ev.asDiagonal() * es.eigenvectors().transpose();
  for (int i = 0; i < 3; ++i) c(i, i) = std::max(c(i, i), 0.0);
  Eigen::Matrix3d add = Eigen::Matrix3d::Zero();
  for (int i = 0; i < 3; ++i) add(i, i) = floor[i];
  return (c + add).inverse();
}

Eigen::Matrix3d sequentialInformation(const Pose2D& d, const LoopClosureOptions& o,
                                      const Eigen::Matrix3d& registration_cov) {
  const double dist = d.norm();
  const double sxy = o.sequential_sigma_xy + o.sequential_sigma_xy_per_m * dist;
  const double st = o.sequential_sigma_theta + o.sequential_sigma_theta_per_m * dist;
  Eigen::Matrix3d info = Eigen::Matrix3d::Zero();
  info(0, 0) = info(1, 1) = 1.0 / (sxy * sxy);
  info(2, 2) = 1.0 / (st * st);
  if (o.sequential_registration_weight <= 0) return info;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  cov(0, 0) = cov(1, 1) = sxy * sxy;
  cov(2, 2) = st * st;
  cov += o.sequential_registration_weight * 0.5 * (registration_cov + registration_cov.transpose());
  return cov.inverse();
}

}  // namespace fuzzy_slam
