// Loop detection: register a finished submap's points against an older
// submap with Cuckoo search over a wide window (metres, tens of degrees: the
// global search Cuckoo search suits, no good initial guess needed), coarse to
// fine on a max-pooled pyramid of the older submap's registration layer
// (match_pyramid.h), then accept the match only when its overlap score is
// high and no second optimum far from it scores nearly as well (long
// corridors, repeated rooms). The window grows with the uncertainty the pose
// graph has accumulated between the two submaps.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "fuzzy_slam/fuzzy_grid.h"
#include "fuzzy_slam/local_map_builder.h"
#include "fuzzy_slam/pose2d.h"
#include "fuzzy_slam/pose_graph.h"
#include "fuzzy_slam/registration_spread.h"
#include "fuzzy_slam/scan_registration.h"

namespace fuzzy_slam {

struct LoopClosureOptions {
  // Submaps, loop detection and the pose graph (Decisions: loop closure on by
  // default, in bench/RESULTS.md); false: the scan-to-map mapper alone.
  bool enabled = true;
  // A new submap (and pose graph node) after this much path or turning.
  double submap_distance = 5.0;              // m
  double submap_angle = 120.0 * M_PI / 180;  // rad
  // Candidates: older submaps whose anchor is within search_radius of the
  // finished submap's anchor and at least min_path_separation of path behind
  // it (not its recent neighbours); the nearest max_candidates are tried
  // (Decisions: loop candidates, in bench/RESULTS.md).
  double search_radius = 4.0;         // m
  double min_path_separation = 10.0;  // m
  int max_candidates = 2;
  // A candidate next to (within this many submaps of) the target of a loop
  // accepted for the previous submap is only tracked (LoopDetector::track),
  // not searched for widely; -1 = always search widely.
  int track_neighbours = 1;
  // The wide search: half-widths at least window_xy / window_theta, grown to
  // window_sigmas times the uncertainty of the pose graph's most certain
  // chain of edges between the two submaps (chainUncertainty), at most
  // max_window_xy / max_window_theta (a candidate whose position window
  // would be wider is not searched, unless hold_beyond_window); the
  // candidates' search_radius grows by as much as the window (Decisions: loop
  // window).
  double window_xy = 1.0;                       // m, half-width
  double window_theta = 20.0 * M_PI / 180;      // rad, half-width
  double window_sigmas = 3.0;                   // times the chain's sigma
  double max_window_xy = 20.0;                  // m
  double max_window_theta = 30.0 * M_PI / 180;  // rad
  // Coarse-to-fine: Cuckoo search on the coarsest pyramid level whose cells
  // are at most window / coarse_cells_per_window wide (and at most
  // max_pyramid_levels above the grid), the best optima refined level by
  // level (Decisions: loop pyramid).
  int max_pyramid_levels = 3;
  double coarse_cells_per_window = 4.0;
  int evaluations = 1500;  // Cuckoo budget on the coarse level
  int nests = 20;
  int refine_evaluations = 150;  // Cuckoo budget per finer level and optimum
  int refined_optima = 3;        // coarse optima refined
  // Early refusal: a candidate whose coarse search has found no pose scoring
  // early_min_bound on the coarse level (an upper bound of overlap x score)
  // after early_evaluations (0: never) is refused there; the loops accepted
  // score far above it by then (Decisions: loop early refusal).
  int early_evaluations = 300;
  double early_min_bound = 0.2;
  // Reference smoothing for the wide search (cells, sigma; 0: none), off
  // (Decisions: loop search smoothing).
  double smoothing_sigma_cells = 0.0;
  int max_points = 250;
  // Acceptance (Decisions: loop acceptance thresholds): the normalized fuzzy
  // overlap after refinement, and the fraction of points on known cells of
  // the older submap.
  double min_score = 0.6;
  double min_overlap = 0.3;
  // Loop consistency (LoopConsistency, loop_consistency.h): a candidate
  // scoring in [weak_min_score, min_score) (none when weak_min_score >=
  // min_score), or whose correction exceeds hold_correction times its
  // window's half-width (0: none), is held pending until another candidate
  // agrees with it: their cycle closes within a chi^2 of consistency_chi2.
  // A pending candidate expires consistency_submaps submaps after its own
  // (Decisions: loop consistency, in bench/RESULTS.md).
  // With hold_beyond_window, a candidate whose uncertainty exceeds the
  // largest window is searched in the largest window and, found there, held
  // the same way instead of refused (a single optimum in a cut window says
  // nothing of the place beyond it, a second query agreeing with it does);
  // it stands only with the loops it agreed with: one of them refused by
  // max_loop_chi2 takes it along (Decisions: loop window).
  double weak_min_score = 0.4;
  double hold_correction = 0.0;
  bool hold_beyond_window = true;
  double consistency_chi2 = 9.0;
  int consistency_submaps = 3;
  // Ambiguity: the best optimum at least this far from the first (m or rad)
  // must score below ambiguity_ratio times the first (Decisions: loop
  // ambiguity angle).
  double ambiguity_distance = 0.4;            // m
  double ambiguity_angle = 3.0 * M_PI / 180;  // rad
  double ambiguity_ratio = 0.85;
  // Edges. Sequential edges (the registered path between two anchors):
  // sigma = sigma_xy + sigma_xy_per_m * distance, likewise for theta.
  double sequential_sigma_xy = 0.02;                       // m
  double sequential_sigma_xy_per_m = 0.01;                 // m per m
  double sequential_sigma_theta = 0.3 * M_PI / 180;        // rad
  double sequential_sigma_theta_per_m = 0.2 * M_PI / 180;  // rad per m
  // ... plus sequential_registration_weight times the registrations'
  // covariances over the submap's scans (RegistrationSpread), accumulated as
  // sequential_registration_accumulation says (0: the isotropic edge alone).
  double sequential_registration_weight = 0.0;
  RegistrationAccumulation sequential_registration_accumulation = RegistrationAccumulation::Sum;
  // Whether the loop windows and the consistency check (chainUncertainty)
  // see the registrations' part of the sequential edges too.
  bool sequential_registration_window = false;
  // Loop edges: information = inverse of the registration's covariance, its
  // standard deviations held at least at these floors (the curvature
  // estimate is optimistic).
  double loop_sigma_xy_min = 0.03;                 // m
  double loop_sigma_theta_min = 0.5 * M_PI / 180;  // rad
  PoseGraphOptions graph;
  // A loop edge just accepted whose chi^2 (its squared Mahalanobis distance)
  // is still above this after the optimization is refused, and the graph
  // optimized again without it (PoseGraph::optimizeRefusing; 0 = no check):
  // the robust kernel alone discounts a wrong edge, it does not drop it. 9 is
  // a Mahalanobis distance of 3 (Decisions: loop edge chi^2 check).
  double max_loop_chi2 = 9.0;
  // The global map is rebuilt from the submaps when a submap moved farther
  // than this since the last rebuild (m; angles count as the motion of a point
  // rebuild_radius away). Each rebuild is a pass over every submap
  // (Decisions: map rebuilds); Mapper::finish() rebuilds for any move left.
  double rebuild_shift = 0.1;
  double rebuild_radius = 5.0;
  // A rebuild draws again only the submaps whose scans moved more than this
  // anywhere (half a cell by default), and the tiles they cover: the others
  // stay drawn where they were (Decisions: redraw only what moved).
  double redraw_shift = 0.025;
  // A closed submap keeps no matching layer (it is no loop target) when at
  // least this fraction of the cells it saw lie in tiles that older submaps'
  // layers already cover, where the graph now puts them: a robot driving the
  // same building again adds scans, not layers, so memory follows the area
  // (Decisions: matching layers, in bench/RESULTS.md). 1: every submap keeps one.
  double layer_coverage = 0.9;
};
// Throws std::invalid_argument naming the bad loop_closure/* parameter.
void validate(const LoopClosureOptions& o);

// Half-widths of a loop search around the prediction.
struct LoopWindow {
  double xy = 1.0;                   // m
  double theta = 20.0 * M_PI / 180;  // rad
  // Whether the window spans the uncertainty it was grown for (not cut at
  // max_window_*): only then does a single optimum inside it say that no
  // lookalike lies where the submap may be.
  bool covers_uncertainty = true;
};

// How uncertain each node's pose is relative to node `from`, along the pose
// graph's most certain chain of edges between them (Dijkstra on the edges'
// position sigma, from their information matrices scaled by the robust
// weight): position sigmas add up along the chain (the drift of a log grows
// with the path: a scale error, a heading error's lever arm), heading sigmas
// add in quadrature (walls re-align the heading). Unreachable nodes: infinite.
struct ChainUncertainty {
  double xy = 0.0;     // m
  double theta = 0.0;  // rad
};
// With `o`, sequential edges count with their isotropic part alone
// (sequentialInformation without the registrations) unless
// o.sequential_registration_window.
std::vector<ChainUncertainty> chainUncertainty(const PoseGraph& graph, size_t from,
                                               const LoopClosureOptions* o = nullptr);
// The window for that uncertainty (LoopClosureOptions: window_*), cut at
// max_window_xy / max_window_theta (then it does not cover it).
LoopWindow loopWindow(const ChainUncertainty& u, const LoopClosureOptions& o);

// Candidate selection: what it needs to know of a submap.
struct SubmapPlace {
  size_t node = 0;                          // its pose graph node
  Pose2D anchor;                            // anchor pose in the map frame
  double path_start = 0.0, path_end = 0.0;  // m of path when started / last extended
  bool matchable = true;                    // has a layer to match against
  // The place whose layer stands for this one (SIZE_MAX: itself).
  size_t holder = SIZE_MAX;
};
struct LoopTarget {
  size_t submap = 0;      // index into the places
  double distance = 0.0;  // m between the anchors, by the estimate
  LoopWindow window;
};
// The older submaps to try for a loop with places[query]: at least
// min_path_separation of path behind it, their anchor within search_radius
// plus the window's growth of the query's, each as the holder of the layer
// standing for it (at the nearest of those it stands for), the nearest
// max_candidates.
std::vector<LoopTarget> chooseLoopTargets(const std::vector<SubmapPlace>& places, size_t query,
                                          const PoseGraph& graph, const LoopClosureOptions& o);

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
  LoopWindow window;  // the window searched
};

class LoopDetector {
 public:
  explicit LoopDetector(LoopClosureOptions options, RegistrationOptions fine);
  // `points` in the query frame; `predicted`: the query frame in the
  // reference's frame by the current estimate; `window` the half-widths
  // searched around it (without: the options' window_xy / window_theta).
  LoopMatch match(const std::vector<WeightedPoint>& points, const FuzzyGrid& reference,
                  const Pose2D& predicted, uint64_t seed, const LoopWindow& window) const;
  LoopMatch match(const std::vector<WeightedPoint>& points, const FuzzyGrid& reference,
                  const Pose2D& predicted, uint64_t seed) const;
  // The cheap check for a loop that continues one just accepted (the
  // previous submap was closed against this one's neighbour, so the estimate
  // is already consistent there): registration in the mapper's own small
  // window around the prediction, accepted on score and overlap alone; an
  // optimum near the window's edge falls back to match() in `window`.
  LoopMatch track(const std::vector<WeightedPoint>& points, const FuzzyGrid& reference,
                  const Pose2D& predicted, uint64_t seed, const LoopWindow& window) const;
  LoopMatch track(const std::vector<WeightedPoint>& points, const FuzzyGrid& reference,
                  const Pose2D& predicted, uint64_t seed) const;

 private:
  LoopWindow fixedWindow() const { return {options_.window_xy, options_.window_theta}; }
  LoopClosureOptions options_;
  RegistrationOptions fine_;  // the mapper's own registration, for refinement
};

// Why a polished match fails the loop thresholds (min_overlap, then
// min_score), or empty when it passes them.
std::string loopThresholdFailure(double overlap, double score, const LoopClosureOptions& o);
// The lowest score a loop candidate of the submap graph may have: min_score,
// or weak_min_score below it (those wait for another loop to agree:
// LoopConsistency); the other users of LoopDetector keep min_score.
double loopScoreFloor(const LoopClosureOptions& o);

// Information matrix of a loop edge from a registration covariance (x, y,
// theta, row-major), with the standard deviations floored as in the options.
Eigen::Matrix3d loopInformation(const double cov[9], const LoopClosureOptions& o);
// Information of a sequential edge with relative motion `d`: the inverse of
// the isotropic covariance plus sequential_registration_weight times
// `registration_cov` (in the frame of the edge's residual, the end anchor's).
Eigen::Matrix3d sequentialInformation(
    const Pose2D& d, const LoopClosureOptions& o,
    const Eigen::Matrix3d& registration_cov = Eigen::Matrix3d::Zero());

}  // namespace fuzzy_slam
