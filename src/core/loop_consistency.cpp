#include "fuzzy_slam/loop_consistency.h"

#include <Eigen/Dense>
#include <cmath>
#include <limits>

namespace fuzzy_slam {

namespace {
// The Jacobian of the pose p (+) d with respect to a perturbation of p
// (x, y, theta in the map frame, theta about p's position), d fixed.
Eigen::Matrix3d leverArm(const Pose2D& p, const Pose2D& moved) {
  Eigen::Matrix3d j = Eigen::Matrix3d::Identity();
  j(0, 2) = -(moved.y - p.y);
  j(1, 2) = moved.x - p.x;
  return j;
}
// A covariance in a frame at heading `theta` expressed in the map frame.
Eigen::Matrix3d toMap(const Eigen::Matrix3d& cov, double theta) {
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  r(0, 0) = r(1, 1) = std::cos(theta);
  r(0, 1) = -std::sin(theta);
  r(1, 0) = std::sin(theta);
  return r * cov * r.transpose();
}
Eigen::Matrix3d chainCov(const ChainUncertainty& u) {
  Eigen::Matrix3d c = Eigen::Matrix3d::Zero();
  c(0, 0) = c(1, 1) = u.xy * u.xy;
  c(2, 2) = u.theta * u.theta;
  return c;
}
}  // namespace

double cycleChi2(const PoseGraph& graph, const LoopHypothesis& a, const LoopHypothesis& b,
                 const LoopClosureOptions* o) {
  const std::vector<Pose2D>& n = graph.nodes();
  // b's query node as loop a predicts it (through the graph's chain between
  // the query nodes) and as loop b does.
  const Pose2D qa = n[a.target_node].compose(a.edge);
  const Pose2D via_a = qa.compose(n[a.query_node].between(n[b.query_node]));
  const Pose2D via_b = n[b.target_node].compose(b.edge);
  Eigen::Vector3d e(via_a.x - via_b.x, via_a.y - via_b.y,
                    normalizeAngleDiff(via_a.theta - via_b.theta));
  // Loop a moves its query node, the chain carries it on to b's; loop b moves
  // b's query node directly; the target chain moves b's target against a's.
  const Eigen::Matrix3d ja = leverArm(qa, via_a), jt = leverArm(n[b.target_node], via_b);
  const ChainUncertainty uq = a.query_node == b.query_node
                                  ? ChainUncertainty{}
                                  : chainUncertainty(graph, a.query_node, o)[b.query_node];
  const ChainUncertainty ut = a.target_node == b.target_node
                                  ? ChainUncertainty{}
                                  : chainUncertainty(graph, a.target_node, o)[b.target_node];
  if (!std::isfinite(uq.xy) || !std::isfinite(ut.xy))
    return std::numeric_limits<double>::infinity();
  const Eigen::Matrix3d cov = ja * toMap(a.cov, n[a.target_node].theta) * ja.transpose() +
                              toMap(b.cov, n[b.target_node].theta) + chainCov(uq) +
                              jt * chainCov(ut) * jt.transpose();
  return e.dot(cov.ldlt().solve(e));
}

bool LoopConsistency::mustWait(const LoopMatch& match, const Pose2D& predicted) const {
  if (match.score < options_.min_score) return true;
  if (options_.hold_beyond_window && !match.window.covers_uncertainty) return true;
  if (!(options_.hold_correction > 0.0)) return false;
  const Pose2D c = predicted.between(match.pose);
  return std::hypot(c.x, c.y) > options_.hold_correction * match.window.xy;
}

std::vector<size_t> LoopConsistency::takeAgreeing(const PoseGraph& graph,
                                                  const LoopHypothesis& loop) {
  std::vector<size_t> ids;
  std::vector<Pending> kept;
  for (const Pending& p : pending_) {
    // The same query's points matched against a neighbouring target are no
    // second opinion: a lookalike moves both.
    if (p.loop.query_node != loop.query_node &&
        cycleChi2(graph, p.loop, loop, &options_) <= options_.consistency_chi2)
      ids.push_back(p.id);
    else
      kept.push_back(p);
  }
  pending_ = std::move(kept);
  return ids;
}

std::vector<size_t> LoopConsistency::expire(size_t query_submap) {
  std::vector<size_t> ids;
  std::vector<Pending> kept;
  for (const Pending& p : pending_) {
    if (p.query_submap + static_cast<size_t>(options_.consistency_submaps) < query_submap)
      ids.push_back(p.id);
    else
      kept.push_back(p);
  }
  pending_ = std::move(kept);
  return ids;
}

}  // namespace fuzzy_slam
