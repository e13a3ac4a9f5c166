// PoseGraph: SE(2) nodes and relative-pose edges with information matrices,
// optimized by MRPT's sparse pose adjustment (mrpt::graphslam Levenberg-
// Marquardt, Konolige et al. 2010) under a robust kernel.
//
// Why MRPT: the core already depends on MRPT (observations, poses), its
// graph-slam solver is maintained with it and is made for exactly this
// problem size (hundreds of 2-D nodes). It has no robust kernel of its own,
// so the Cauchy kernel is applied by iteratively reweighted least squares:
// each round scales every edge's information by the kernel's weight at its
// current residual and solves again, so a wrong loop edge that disagrees
// with the rest of the graph loses its pull.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "fuzzy_slam/pose2d.h"

namespace fuzzy_slam {

enum class EdgeKind { Sequential, Loop };

struct PoseGraphEdge {
  size_t from = 0, to = 0;
  Pose2D measurement;                                         // pose of `to` in the frame of `from`
  Eigen::Matrix3d information = Eigen::Matrix3d::Identity();  // x, y, theta
  EdgeKind kind = EdgeKind::Sequential;
  double weight = 1.0;  // robust kernel weight after the last optimization
};

struct PoseGraphOptions {
  int max_iterations = 50;  // Levenberg-Marquardt iterations per round
  // Cauchy kernel width in units of the Mahalanobis distance (sqrt of chi^2);
  // 0 = plain least squares.
  double robust_kernel_width = 3.0;
  int robust_rounds = 4;  // reweighting rounds
};

struct PoseGraphReport {
  double initial_chi2 = 0.0;  // sum over edges, unweighted
  double final_chi2 = 0.0;
  double max_shift = 0.0;  // m, largest node translation
  int rounds = 0;
};

class PoseGraph {
 public:
  size_t addNode(const Pose2D& pose);
  void addEdge(const PoseGraphEdge& edge);  // throws std::out_of_range on unknown nodes
  const std::vector<Pose2D>& nodes() const { return nodes_; }
  const std::vector<PoseGraphEdge>& edges() const { return edges_; }
  void setNode(size_t id, const Pose2D& pose) { nodes_.at(id) = pose; }
  size_t loopEdgeCount() const;
  void clear();

  // Residual of an edge at the current node poses: measurement^-1 (+)
  // (from^-1 (+) to), as (x, y, theta).
  Eigen::Vector3d residual(const PoseGraphEdge& e) const;
  double chi2(const PoseGraphEdge& e) const;

  // Node 0 stays fixed (the map frame).
  PoseGraphReport optimize(const PoseGraphOptions& options = PoseGraphOptions());
  // optimize(), then the consistency check of the loop edges from index
  // `first` on (the ones just added): a loop edge whose chi^2 stays above
  // `max_chi2` after the optimization disagrees with the rest of the graph,
  // not just with the drift (a right loop bends the sequential edges until
  // it fits). Those edges are removed, the nodes put back as they were, and
  // the graph optimized again without them (not at all when none of the new
  // loop edges is left: the graph is then the one already optimized). Returns
  // the removed edges (their indices as they were, ascending), empty when all
  // fit; max_chi2 <= 0: no check. `ties` (for the edges from `first` on,
  // -1: none) ties edges that stand or fall together: an edge of a refused
  // one's tie is removed with it (`tied`).
  struct RefusedEdge {
    size_t index;
    double chi2;
    bool tied = false;
  };
  std::vector<RefusedEdge> optimizeRefusing(size_t first, double max_chi2,
                                            const PoseGraphOptions& options = PoseGraphOptions(),
                                            const std::vector<int>& ties = {});

 private:
  std::vector<Pose2D> nodes_;
  std::vector<PoseGraphEdge> edges_;
};

}  // namespace fuzzy_slam
