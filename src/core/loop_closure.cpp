#include "fuzzy_slam/loop_closure.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "fuzzy_slam/cuckoo_search.h"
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
}

LoopMatch LoopDetector::match(const std::vector<WeightedPoint>& points, const FuzzyGrid& reference,
                              const Pose2D& predicted, uint64_t seed) const {
  LoopMatch m;
  const auto pts = openMatch(points, options_.max_points, kMinMatchPoints, predicted, m);
  if (pts.empty()) return m;
  // Eq. (8)-(9) for the wide window: the points that land on cells the older
  // submap has seen, and one (smoothed) crop of it for both searches below.
  RegistrationOptions wide = fine_;
  wide.window_xy = options_.window_xy;
  wide.window_theta = options_.window_theta;
  wide.smoothing_sigma_cells = options_.smoothing_sigma_cells;
  const ScanRegistration wide_reg(wide);
  const GridWindow sharp = wide_reg.referenceWindow(pts, reference, predicted);
  const std::vector<WeightedPoint> kept = wide_reg.cropPoints(pts, sharp, predicted);
  m.overlap = static_cast<double>(kept.size()) / pts.size();
  if (m.overlap < options_.min_overlap || kept.size() < kMinMatchPoints) {
    m.reason = "overlap " + std::to_string(m.overlap) + " below min_overlap";
    return m;
  }
  // With smoothing, a dense smoothed crop; without, the grid read in place.
  const bool smooth = options_.smoothing_sigma_cells > 0;
  RegistrationReference ref;
  if (smooth) ref = wide_reg.cropReference(kept, reference, predicted);
  auto scoreAt = [&](const Pose2D& p) {
    return smooth ? ScanRegistration::overlapScore(kept, ref.occupied, p)
                  : ScanRegistration::overlapScore(kept, sharp, p);
  };
  auto poseOf = [&](const std::vector<double>& d) {
    return Pose2D(predicted.x + d[0], predicted.y + d[1], predicted.theta + d[2]);
  };
  CuckooOptions co = wide.cuckoo;
  co.max_evaluations = options_.evaluations;
  co.nests = options_.nests;
  const std::vector<double> lo = {-wide.window_xy, -wide.window_xy, -wide.window_theta};
  const std::vector<double> hi = {wide.window_xy, wide.window_xy, wide.window_theta};

  // 1. The wide search: Cuckoo search over metres and tens of degrees.
  co.seed = seed;
  const CuckooResult first = CuckooSearch(co).minimize(
      [&](const std::vector<double>& d) { return -scoreAt(poseOf(d)); }, lo, hi, {0.0, 0.0, 0.0});
  m.evaluations += first.evaluations;
  // 2. Polish in the mapper's own small window on the sharp layer (its
  //    covariance is the loop edge's).
  const ScanRegistration fine_reg(fine_);
  const RegistrationResult best =
      fine_reg.registerScan(kept, reference, poseOf(first.best), seed + 1);
  m.evaluations += best.evaluations;
  m.pose = best.pose;
  m.score = best.score;
  std::copy(best.cov, best.cov + 9, m.cov);
  if (!best.failure.empty() && best.failure.find("score") == std::string::npos) {
    m.reason = best.failure;
    return m;
  }
  if (m.score < options_.min_score) {
    m.reason = "score " + std::to_string(m.score) + " below min_score";
    return m;
  }
  // An optimum in the outer fifth of the wide window is refused: the loops
  // accepted there were wrong (Decisions: loop optimum at the window's edge).
  if (nearWindowEdge(predicted.between(m.pose), wide.window_xy, wide.window_theta)) {
    m.reason = "optimum at the edge of the search window";
    return m;
  }

  // 3. Ambiguity: the best optimum of the same window away from the first.
  auto far = [&](const Pose2D& p) {
    return std::hypot(p.x - m.pose.x, p.y - m.pose.y) > options_.ambiguity_distance ||
           std::abs(normalizeAngleDiff(p.theta - m.pose.theta)) > options_.ambiguity_angle;
  };
  co.seed = seed + 2;
  const CuckooResult cr = CuckooSearch(co).minimize(
      [&](const std::vector<double>& d) {
        const Pose2D p = poseOf(d);
        return far(p) ? -scoreAt(p) : 0.0;
      },
      lo, hi);
  m.evaluations += cr.evaluations;
  m.second_pose = poseOf(cr.best);
  m.second_score = ScanRegistration::overlapScore(kept, sharp, m.second_pose);
  // Polish the second optimum only when it could matter (saves time).
  if (m.second_score >= 0.6 * options_.ambiguity_ratio * m.score) {
    const RegistrationResult second =
        fine_reg.registerScan(kept, reference, m.second_pose, seed + 3);
    m.evaluations += second.evaluations;
    if (far(second.pose) && second.score > m.second_score) {
      m.second_pose = second.pose;
      m.second_score = second.score;
    }
  }
  if (m.second_score >= options_.ambiguity_ratio * m.score) {
    m.reason = "ambiguous: second optimum " + std::to_string(m.second_score) + " vs " +
               std::to_string(m.score);
    return m;
  }
  m.accepted = true;
  m.reason = "accepted";
  return m;
}

LoopMatch LoopDetector::track(const std::vector<WeightedPoint>& points, const FuzzyGrid& reference,
                              const Pose2D& predicted, uint64_t seed) const {
  LoopMatch m;
  const auto pts = openMatch(points, options_.max_points, kMinTrackPoints, predicted, m);
  if (pts.empty()) return m;
  const RegistrationResult r =
      ScanRegistration(fine_).registerScan(pts, reference, predicted, seed);
  // An optimum at the edge of the small window may lie beyond it: the wide
  // search (with its ambiguity check) decides then.
  if (nearWindowEdge(predicted.between(r.pose), fine_.window_xy, fine_.window_theta)) {
    LoopMatch wide = match(points, reference, predicted, seed);
    wide.evaluations += r.evaluations;
    return wide;
  }
  m.evaluations = r.evaluations;
  m.overlap = r.overlap;
  m.pose = r.pose;
  m.score = r.score;
  std::copy(r.cov, r.cov + 9, m.cov);
  if (m.overlap < options_.min_overlap) {
    m.reason = "tracked: overlap " + std::to_string(m.overlap) + " below min_overlap";
  } else if (m.score < options_.min_score) {
    m.reason = "tracked: score " + std::to_string(m.score) + " below min_score";
  } else {
    m.accepted = true;
    m.reason = "accepted (tracked)";
  }
  return m;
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
