#include "fuzzy_slam/loop_closure.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <stdexcept>

#include "fuzzy_slam/parameter_table.h"
#include "fuzzy_slam/pose_branch_and_bound.h"

namespace fuzzy_slam {

void validate(const LoopClosureOptions& o) {
  checkRanges(loopClosureParameters(), o);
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
}

LoopMatch LoopDetector::match(const std::vector<WeightedPoint>& points, const FuzzyGrid& reference,
                              const Pose2D& predicted, uint64_t seed) const {
  return match(points, reference, predicted, seed, fixedWindow());
}

namespace {
// The branch and bound's levels for a window of `xy` half-width: the coarsest
// nodes about half the window wide (a few of them span it at each heading).
int boundTop(double xy, double resolution) {
  constexpr int kMaxLevels = 8;
  int k = 1;
  while (k < kMaxLevels && resolution * (1 << (k + 1)) <= xy) ++k;
  return k;
}
}  // namespace

LoopMatch LoopDetector::match(const std::vector<WeightedPoint>& points, const FuzzyGrid& reference,
                              const Pose2D& predicted, uint64_t seed,
                              const LoopWindow& window) const {
  LoopMatch m;
  m.window = window;
  if (!window.covers_uncertainty) {
    // A lookalike inside the window could not be told from the place beyond
    // it (Decisions: loop window).
    m.reason = "uncertainty beyond the largest window";
    return m;
  }
  auto pts = openMatch(points, options_.max_points, kMinMatchPoints, predicted, m);
  if (pts.empty()) return m;
  // Every point counts the same, as in registration (Decisions: registration
  // point weights).
  for (WeightedPoint& wp : pts) wp.w = 1.f;
  // Eq. (9) for the wide window: the cells of the older submap the points
  // can reach from anywhere in it (beyond what it saw every read is 0).
  RegistrationOptions wide = fine_;
  wide.window_xy = window.xy;
  wide.window_theta = window.theta;
  int x0, y0, x1, y1, rx0, ry0, rx1, ry1;
  ScanRegistration(wide).footprint(pts, reference, predicted, x0, y0, x1, y1);
  if (!reference.bounds(rx0, ry0, rx1, ry1) || rx0 > x1 || rx1 < x0 || ry0 > y1 || ry1 < y0) {
    m.reason = "the window does not reach the older submap";
    return m;
  }
  x0 = std::max(x0, rx0), y0 = std::max(y0, ry0), x1 = std::min(x1, rx1), y1 = std::min(y1, ry1);
  // The exact search over the window's translations and headings (a step
  // that moves the points about a cell), polished and judged by the loop
  // thresholds, the ambiguity check over the whole window.
  const double res = reference.resolution();
  const BoundLevels levels(reference, x0, y0, x1, y1, boundTop(window.xy, res), fine_.match_layer,
                           windowTranslations(predicted.x, predicted.y, window.xy, res));
  const int steps =
      std::max(1, static_cast<int>(std::ceil(window.theta /
                                             headingStep(pts, options_.heading_step_cells * res))));
  std::vector<double> headings;
  for (int k = -steps; k <= steps; ++k)
    headings.push_back(predicted.theta + window.theta * k / steps);
  PoseSearch search(levels, reference, options_, fine_, static_cast<size_t>(options_.max_bounds),
                    pts, std::move(headings), seed + 1, "the window", "loop_closure/max_bounds");
  search.run(0);
  const GlobalMatch& g = search.result();
  m.evaluations = static_cast<int>(g.bounds) + g.evaluations;
  if (g.score > 0.0 || g.accepted) {
    m.pose = g.pose;
    m.score = g.score;
    m.overlap = g.overlap;
    std::copy(g.cov, g.cov + 9, m.cov);
  }
  m.second_score = g.second_score;
  m.second_pose = g.second_pose;
  if (!g.accepted) {
    m.reason = g.reason;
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

std::vector<ChainUncertainty> chainUncertainty(const PoseGraph& graph, size_t from) {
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
  for (const PoseGraphEdge& e : graph.edges()) {
    if (!(e.weight > 0.0)) continue;
    const Eigen::Matrix3d cov = (e.information * e.weight).inverse();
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
  const std::vector<ChainUncertainty> u = chainUncertainty(graph, q.node);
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

Eigen::Matrix3d sequentialInformation(const Pose2D& d, const LoopClosureOptions& o) {
  const double dist = d.norm();
  const double sxy = o.sequential_sigma_xy + o.sequential_sigma_xy_per_m * dist;
  const double st = o.sequential_sigma_theta + o.sequential_sigma_theta_per_m * dist;
  Eigen::Matrix3d info = Eigen::Matrix3d::Zero();
  info(0, 0) = info(1, 1) = 1.0 / (sxy * sxy);
  info(2, 2) = 1.0 / (st * st);
  return info;
}

}  // namespace fuzzy_slam
