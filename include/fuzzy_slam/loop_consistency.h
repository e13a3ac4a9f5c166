// Pairwise consistency of loop edges (Olson's single-cluster partitioning,
// reduced to pairs as in RRR and Cartographer's constraint pruning): a loop
// candidate that passes the geometric checks but scores in the weak band
// [weak_min_score, min_score), or whose correction is large against the
// window it was found in, is held pending instead of becoming an edge. It
// is accepted only when a candidate of another query submap agrees with it:
// the cycle of the two loop edges, the graph's chain between the two query nodes and its
// chain between the two target nodes closes within a Mahalanobis bound
// (consistency_chi2). A pending candidate expires consistency_submaps
// submaps after its own.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "fuzzy_slam/loop_closure.h"
#include "fuzzy_slam/pose2d.h"
#include "fuzzy_slam/pose_graph.h"

namespace fuzzy_slam {

// A loop edge not (yet) in the graph: the query node's pose in the target
// node's frame and its covariance (x, y, theta in the target's frame).
struct LoopHypothesis {
  size_t query_node = 0, target_node = 0;
  Pose2D edge;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Identity();
};

// The squared Mahalanobis distance by which the cycle a^-1, the graph's
// chain from a's target to b's target, b, the graph's chain from b's query
// back to a's query fails to close: both loops predict b's query node in the
// map frame (a through its query node and the graph's chain from there), the
// difference weighed by both edges' covariances and the two chains'
// uncertainty (chainUncertainty, with `o` if given), propagated to b's query node.
double cycleChi2(const PoseGraph& graph, const LoopHypothesis& a, const LoopHypothesis& b,
                 const LoopClosureOptions* o = nullptr);

class LoopConsistency {
 public:
  explicit LoopConsistency(const LoopClosureOptions& options) : options_(options) {}
  void clear() { pending_.clear(); }

  // Whether a candidate the detector accepted must wait for another to
  // agree: its score in the weak band, its window cut at the largest one
  // (with hold_beyond_window), or its correction (the found pose against the
  // prediction) beyond hold_correction of the window's half-width.
  bool mustWait(const LoopMatch& match, const Pose2D& predicted) const;

  struct Pending {
    size_t id = 0;            // the caller's name for it (its loop log entry)
    size_t query_submap = 0;  // for the expiry
    LoopHypothesis loop;
  };
  void hold(const Pending& p) { pending_.push_back(p); }
  // The pending candidates of other query nodes that `loop` agrees with
  // (cycleChi2 within consistency_chi2), removed from the pending ones; their ids.
  std::vector<size_t> takeAgreeing(const PoseGraph& graph, const LoopHypothesis& loop);
  // The pending candidates of submaps more than consistency_submaps before
  // `query_submap`, removed; their ids.
  std::vector<size_t> expire(size_t query_submap);
  const std::vector<Pending>& pending() const { return pending_; }

 private:
  LoopClosureOptions options_;
  std::vector<Pending> pending_;
};

}  // namespace fuzzy_slam
