// Loop detection: register a finished submap's points against an older
// submap with Cuckoo search over a wide window (metres, tens of degrees: the
// global search Cuckoo search suits, no good initial guess needed), then
// accept the match only when its overlap score is high and no second optimum
// far from it scores nearly as well (long corridors, repeated rooms).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "fuzzy_slam/fuzzy_grid.h"
#include "fuzzy_slam/local_map_builder.h"
#include "fuzzy_slam/pose2d.h"
#include "fuzzy_slam/pose_graph.h"
#include "fuzzy_slam/scan_registration.h"

namespace fuzzy_slam {

struct LoopClosureOptions {
  bool enabled = false;
  // A new submap (and pose graph node) after this much path or turning.
  double submap_distance = 5.0;              // m
  double submap_angle = 120.0 * M_PI / 180;  // rad
  // Candidates: older submaps whose anchor is within search_radius of the
  // finished submap's anchor and at least min_path_separation of path behind
  // it (not its recent neighbours); the nearest max_candidates are tried.
  // More candidates were tried over 20 seeds (intel with loop closure, 0.065
  // (0.081) m at 2): 3 0.063 (0.081), 4 0.061 (0.073), 6 0.059 (0.074) at
  // 2.8-3.0 ms per scan, but at 4 intel with every second scan went 0.077
  // (0.098) -> 0.081 (0.119) and accepted one more loop 0.33 m off by content;
  // a gain of the median within the seeds' spread, not kept. Trying instead
  // the older submaps that see most of this one's points at the prediction
  // (the fraction on their known cells, within 8 m): intel 0.064 (0.109),
  // with doubled odometry error one run lost (0.66 m), 3.7 ms per scan. A
  // submap without an accepted candidate matched against the union of every
  // submap old enough to be a target, the edge carried by the one its points
  // land on most: intel 0.062 (0.074) against 0.060 (0.075) m (10 seeds), at
  // 4.1 ms per scan.
  double search_radius = 4.0;         // m
  double min_path_separation = 10.0;  // m
  int max_candidates = 2;
  // A candidate next to (within this many submaps of) the target of a loop
  // accepted for the previous submap is only tracked (LoopDetector::track),
  // not searched for widely; -1 = always search widely.
  int track_neighbours = 1;
  // The wide search.
  double window_xy = 1.0;                   // m, half-width
  double window_theta = 20.0 * M_PI / 180;  // rad, half-width
  int evaluations = 1500;                   // Cuckoo budget
  int nests = 20;
  double smoothing_sigma_cells = 0.0;  // reference smoothing for the wide search (0: none; 1.5 cost
                                       // 3-4 ms per candidate on intel for no better ATE)
  int max_points = 250;
  // Acceptance.
  // Normalized fuzzy overlap after refinement. On the mean registration layer
  // right loops on intel score 0.75-0.9; 0.5 let through a wrong one at 0.58
  // (intel with doubled odometry error, 1 of 10 seeds), 0.6 none.
  double min_score = 0.6;
  // Fraction of points on known cells of the older submap. 0.15 lets the
  // partial overlaps through that the central rooms of intel have (a room
  // seen before only through its doors): intel with loop closure 0.060 (0.086)
  // m against 0.065 (0.081) over 20 seeds, 10 of them above 0.06 against 13;
  // every second scan 0.081 (0.089) against 0.088 (0.098) (5 seeds), no wrong
  // loop by content, but 2.7 against 2.5 ms per scan and up to 3.8 ms with
  // every second scan. A gain within the seeds' spread and a worse worst run:
  // not kept. 0.2: 0.059 (0.069) over seeds 1-10, against 0.060 (0.075).
  double min_overlap = 0.3;
  // Ambiguity: the best optimum at least this far from the first (m or rad)
  // must score below ambiguity_ratio times the first.
  double ambiguity_distance = 0.4;            // m
  double ambiguity_angle = 8.0 * M_PI / 180;  // rad
  double ambiguity_ratio = 0.85;
  // Edges. Sequential edges (the registered path between two anchors):
  // sigma = sigma_xy + sigma_xy_per_m * distance, likewise for theta.
  double sequential_sigma_xy = 0.02;                       // m
  double sequential_sigma_xy_per_m = 0.01;                 // m per m
  double sequential_sigma_theta = 0.3 * M_PI / 180;        // rad
  double sequential_sigma_theta_per_m = 0.2 * M_PI / 180;  // rad per m
  // Loop edges: information = inverse of the registration's covariance, its
  // standard deviations held at least at these floors (the curvature
  // estimate is optimistic).
  double loop_sigma_xy_min = 0.03;                 // m
  double loop_sigma_theta_min = 0.5 * M_PI / 180;  // rad
  PoseGraphOptions graph;
  // A loop edge just accepted whose chi^2 (its Mahalanobis distance squared,
  // by its information) is still above this after the optimization is
  // refused, and the graph optimized again without it
  // (PoseGraph::optimizeRefusing; 0 = no check). The robust kernel alone
  // discounts such an edge, it does not drop it: on intel over 20 seeds two
  // wrong loops (0.31 and 0.32 m off, corrections of 0.50-0.57 m, second
  // optima at 0.79-0.84 of the best) ended at chi^2 97 and 15 and took seed
  // 12 from 0.083 to 0.107 m. Right loops there end below 5.5 (seeds 1-5 of
  // intel, intel with every second scan, with doubled odometry error, MRPT
  // simul and the simulated corridor loop: 2035 edges); one at 11.0 was 0.25 m
  // off. 9 is a Mahalanobis distance of 3.
  double max_loop_chi2 = 9.0;
  // The global map is rebuilt from the submaps when a submap moved farther
  // than this since the last rebuild (m; angles count as the motion of a point
  // rebuild_radius away). Each rebuild is a pass over every submap (0.2 s on
  // intel); at 0.1 m the ATE on intel and simul stayed the same over 5 seeds
  // (0.062 / 0.065 m, against 0.062 / 0.065 at 0.05 m) at 0.6 ms less per
  // scan. Mapper::finish() rebuilds for any move left at the end.
  double rebuild_shift = 0.1;
  double rebuild_radius = 5.0;
};
// Throws std::invalid_argument naming the bad loop_closure/* parameter.
void validate(const LoopClosureOptions& o);

struct LoopMatch {
  bool accepted = false;
  std::string reason;         // why rejected, "accepted" otherwise
  Pose2D pose;                // the query frame in the reference frame
  double score = 0.0;         // normalized overlap at `pose`
  double overlap = 0.0;       // fraction of points on known reference cells
  double second_score = 0.0;  // best score away from `pose` (ambiguity check)
  Pose2D second_pose;
  double cov[9] = {0};
  int evaluations = 0;
};

class LoopDetector {
 public:
  explicit LoopDetector(LoopClosureOptions options, RegistrationOptions fine);
  // `points` in the query frame; `predicted`: the query frame in the
  // reference's frame by the current estimate.
  LoopMatch match(const std::vector<WeightedPoint>& points, const FuzzyGrid& reference,
                  const Pose2D& predicted, uint64_t seed) const;
  // The cheap check for a loop that continues one just accepted (the
  // previous submap was closed against this one's neighbour, so the estimate
  // is already consistent there): registration in the mapper's own small
  // window around the prediction, accepted on score and overlap alone; an
  // optimum near the window's edge falls back to match().
  LoopMatch track(const std::vector<WeightedPoint>& points, const FuzzyGrid& reference,
                  const Pose2D& predicted, uint64_t seed) const;

 private:
  LoopClosureOptions options_;
  RegistrationOptions fine_;  // the mapper's own registration, for refinement
};

// Information matrix of a loop edge from a registration covariance (x, y,
// theta, row-major), with the standard deviations floored as in the options.
Eigen::Matrix3d loopInformation(const double cov[9], const LoopClosureOptions& o);
// Information of a sequential edge with relative motion `d`.
Eigen::Matrix3d sequentialInformation(const Pose2D& d, const LoopClosureOptions& o);

}  // namespace fuzzy_slam
