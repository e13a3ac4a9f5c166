#include "fuzzy_slam/pose_graph.h"

#include <mrpt/graphs/CNetworkOfPoses.h>
#include <mrpt/graphslam/levmarq.h>
#include <mrpt/poses/CPosePDFGaussianInf.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace fuzzy_slam {

size_t PoseGraph::addNode(const Pose2D& pose) {
  nodes_.push_back(pose);
  return nodes_.size() - 1;
}

void PoseGraph::addEdge(const PoseGraphEdge& edge) {
  if (edge.from >= nodes_.size() || edge.to >= nodes_.size() || edge.from == edge.to)
    throw std::out_of_range("pose graph edge between unknown or equal nodes");
  edges_.push_back(edge);
}

size_t PoseGraph::loopEdgeCount() const {
  return std::count_if(edges_.begin(), edges_.end(),
                       [](const PoseGraphEdge& e) { return e.kind == EdgeKind::Loop; });
}

void PoseGraph::clear() {
  nodes_.clear();
  edges_.clear();
}

Eigen::Vector3d PoseGraph::residual(const PoseGraphEdge& e) const {
  const Pose2D d = e.measurement.between(nodes_[e.from].between(nodes_[e.to]));
  return {d.x, d.y, d.theta};
}

double PoseGraph::chi2(const PoseGraphEdge& e) const {
  const Eigen::Vector3d r = residual(e);
  return r.dot(e.information * r);
}

PoseGraphReport PoseGraph::optimize(const PoseGraphOptions& options) {
  PoseGraphReport rep;
  for (const auto& e : edges_) rep.initial_chi2 += chi2(e);
  const std::vector<Pose2D> before = nodes_;
  if (nodes_.size() < 2 || edges_.empty()) return rep;

  const bool robust = options.robust_kernel_width > 0;
  const int rounds = robust ? std::max(1, options.robust_rounds) : 1;
  const double c2 = options.robust_kernel_width * options.robust_kernel_width;
  mrpt::containers::yaml params = mrpt::containers::yaml::Map();
  params["max_iterations"] = static_cast<uint64_t>(std::max(1, options.max_iterations));
  for (int round = 0; round < rounds; ++round) {
    // Cauchy weights at the current residuals (IRLS): w = 1 / (1 + chi2 / c^2).
    for (auto& e : edges_) e.weight = robust ? 1.0 / (1.0 + chi2(e) / c2) : 1.0;
    mrpt::graphs::CNetworkOfPoses2DInf g;
    for (size_t i = 0; i < nodes_.size(); ++i)
      g.nodes[i] = mrpt::poses::CPose2D(nodes_[i].x, nodes_[i].y, nodes_[i].theta);
    g.root = 0;
    for (const auto& e : edges_) {
      mrpt::math::CMatrixDouble33 info;
      for (int r = 0; r < 3; ++r)
        for (int k = 0; k < 3; ++k) info(r, k) = e.weight * e.information(r, k);
      g.insertEdge(
          e.from, e.to,
          mrpt::poses::CPosePDFGaussianInf(
              mrpt::poses::CPose2D(e.measurement.x, e.measurement.y, e.measurement.theta), info));
    }
    mrpt::graphslam::TResultInfoSpaLevMarq info;
    mrpt::graphslam::optimize_graph_spa_levmarq(g, info, nullptr, params);
    for (size_t i = 0; i < nodes_.size(); ++i) {
      const auto& p = g.nodes.at(i);
      nodes_[i] = Pose2D(p.x(), p.y(), p.phi());
    }
    ++rep.rounds;
  }
  for (auto& e : edges_) e.weight = robust ? 1.0 / (1.0 + chi2(e) / c2) : 1.0;
  for (const auto& e : edges_) rep.final_chi2 += chi2(e);
  for (size_t i = 0; i < nodes_.size(); ++i)
    rep.max_shift =
        std::max(rep.max_shift, std::hypot(nodes_[i].x - before[i].x, nodes_[i].y - before[i].y));
  return rep;
}

std::vector<PoseGraph::RefusedEdge> PoseGraph::optimizeRefusing(size_t first, double max_chi2,
                                                                const PoseGraphOptions& options,
                                                                const std::vector<int>& ties) {
  const std::vector<Pose2D> before = nodes_;
  optimize(options);
  std::vector<RefusedEdge> refused;
  if (max_chi2 <= 0) return refused;
  for (size_t i = first; i < edges_.size(); ++i) {
    if (edges_[i].kind != EdgeKind::Loop) continue;
    const double c = chi2(edges_[i]);
    if (c > max_chi2) refused.push_back({i, c});
  }
  if (refused.empty()) return refused;
  auto tie = [&](size_t i) { return i >= first && i - first < ties.size() ? ties[i - first] : -1; };
  std::vector<RefusedEdge> with_ties;
  for (size_t i = first; i < edges_.size(); ++i) {
    const auto own = std::find_if(refused.begin(), refused.end(),
                                  [&](const RefusedEdge& r) { return r.index == i; });
    if (own != refused.end()) {
      with_ties.push_back(*own);
    } else if (tie(i) >= 0 &&
               std::any_of(refused.begin(), refused.end(),
                           [&](const RefusedEdge& r) { return tie(r.index) == tie(i); })) {
      with_ties.push_back({i, chi2(edges_[i]), true});
    }
  }
  refused = std::move(with_ties);
  for (auto it = refused.rbegin(); it != refused.rend(); ++it)
    edges_.erase(edges_.begin() + static_cast<std::ptrdiff_t>(it->index));
  nodes_ = before;
  const bool loops_left =
      std::any_of(edges_.begin() + static_cast<std::ptrdiff_t>(first), edges_.end(),
                  [](const PoseGraphEdge& e) { return e.kind == EdgeKind::Loop; });
  if (loops_left) optimize(options);
  return refused;
}

}  // namespace fuzzy_slam
