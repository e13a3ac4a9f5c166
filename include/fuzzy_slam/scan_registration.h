// ScanRegistration: find the SE(2) pose of a new scan that maximizes the fuzzy
// overlap of its occupied layer with a reference, searching with CuckooSearch
// in a window around the predicted pose, after cropping both sides to their
// predicted overlap (eqs. 8-9).
#pragma once

#include <string>
#include <vector>

#include "fuzzy_slam/cuckoo_search.h"
#include "fuzzy_slam/fuzzy_grid.h"
#include "fuzzy_slam/local_map_builder.h"
#include "fuzzy_slam/pose2d.h"

namespace fuzzy_slam {

struct RegistrationOptions {
  // The search box is fixed, not scaled with the predicted motion. Scaling
  // the translation half-width as odometry's error grows (a + b * metres +
  // c * radians, at most 0.15 m) did not beat it on intel (10 seeds, 0.062
  // (0.090) m fixed; 0.057-0.064 (0.078-0.100) for four (a, b, c)), though an
  // in-place turn there has 3-6 mm of odometry translation error. How good
  // the prediction is hardly matters there: with the reference's own motion
  // as odometry (bench/double_odometry_error.py --factor 0) intel is 0.066
  // (0.115) m, with loop closure 0.061 (0.087), with its odometry's 2 % / 3 %
  // bias taken out 0.066 (0.101) / 0.060 (0.096), against 0.062 (0.090) /
  // 0.060 (0.075) as it is (10 seeds): the error is the registration's
  // against the map as it grows, not the prediction's.
  double window_xy = 0.15;                  // m, half-width of the search box
  double window_theta = 4.0 * M_PI / 180.;  // rad, half-width
  // The budget: 800 instead of 400 made intel worse, 0.068 (0.130) against
  // 0.062 (0.090) m (10 seeds): the optimum of the cost is no closer to the
  // truth than what 400 evaluations find. On the URG-04LX log 3000 (5.4 ms
  // per scan) leave the runs with odometry 0.158 (0.457) m apart pairwise,
  // against 0.207 (0.359) at 400 (5 seeds): their spread is the map's
  // feedback (a heading spread of 1 deg that builds up at one turn, scans
  // 100-130, and stays), not the search's.
  CuckooOptions cuckoo;  // budget, nests, seed
  // Reference layer smoothing for the search (cells, Gaussian sigma; 0 =
  // none): widens the basin of the cost. Off by default: on intel it cost
  // 1 ms per scan and did not improve the ATE (5 seeds).
  double smoothing_sigma_cells = 0.0;
  // Local refinement after the search on the unsmoothed layer: coordinate
  // descent with shrinking steps, this many evaluations (0 = off). It matters:
  // without it intel is 0.109 (0.201) m against 0.062 (0.090) (10 seeds).
  // More did not help: 120 0.069 (0.080), 250 0.071 (0.096), and 150 after a
  // 250-evaluation search 0.077 (0.100). Refining from the score-weighted mean
  // of every pose the search tried (exp(-cost / tau); tau 0.003 / 0.01 / 0.03)
  // instead of from its best: 0.066 / 0.060 / 0.076 m, worst 0.083-0.120.
  int refine_evaluations = 60;
  // Final sub-cell refinement on the map's mean hit positions (point-to-point
  // Gauss-Newton, this many iterations; 0 = off). Off by default: with 10,
  // intel 0.082 (0.127) -> 0.067 (0.102) m and simul 0.099 (0.180) -> 0.093
  // (0.150) m over 20 seeds, but intel with every second scan had a seed at
  // 0.39 m, the simulated corridor loop with loop closure went 0.005 -> 0.022
  // m, the driver test's path 0.047 -> 0.07-0.09 m rms, and since scans are
  // deskewed as one (scan_deskew.h) the URG runs agree worse with it (0.86
  // against 0.66 m apart, 10 seeds). 2, 3 and 5 iterations: no better. Those
  // numbers are with the old strict crop; with crop_tolerance's one cell it
  // only hurts: intel 0.068 (0.105) -> 0.088 (0.132) m (20 seeds), the
  // corridor loop 0.004 -> 0.031 m (10).
  int hit_refine_iterations = 0;
  double hit_match_distance = 0.075;  // m: a point pairs with a mean hit this close
  int max_points = 200;               // registration points kept (uniform subsample; 200 of a
                                      // 682-beam URG scan: same accuracy, a third less time)
  double min_overlap = 0.25;          // fraction of points landing on known reference cells
  // Eq. (8) keeps a point when a cell the reference has seen lies within this
  // distance (m) of where the prediction puts it (0: its own cell only). With
  // 0 the crop is lopsided at every wall: a point just in front of it (seen
  // free space) is kept, scoring 0 until the scan moves it onto the wall, and
  // one just behind it (never seen) is dropped, so the points that stay pull
  // the scan one way. One cell, 0.05 m: intel 0.082 (0.127) -> 0.068 (0.105)
  // m over 20 seeds; intel with loop closure 0.074 -> 0.063, with doubled
  // odometry error 0.125 -> 0.089, the simulated corridor loop 0.024 -> 0.004
  // m (10 seeds); simul unchanged (0.097). 0.1 m did as well on intel and
  // better on simul (0.092) but put the URG runs 0.85 m apart (0.71 at 0.05).
  double crop_tolerance = 0.05;
  // Weight each registration point by its reading's confidence K(rho) (eq. 1,
  // as the local map's obstacle values are) or count every point the same.
  // Uniform by default: K falls with range, so it mutes the far points that
  // fix the heading best. 10 seeds, mean registration layer, K-weighted ->
  // uniform: MRPT simul.rawlog 0.041 (0.065) -> 0.035 (0.045) m, the simulated
  // corridor loop 0.005 (0.024) -> 0.005 (0.005), intel 0.063 (0.078) -> 0.062
  // (0.090), doubled odometry error 0.057 (0.101) -> 0.055 (0.075), every second
  // scan 0.088 (0.143) -> 0.094 (0.127). On test_scan_registration's small
  // synthetic office (URG profile: bands 1 % of the range wide) K-weighting
  // gets the heading closer (0.1-0.5 against 0.05-0.65 deg).
  bool confidence_weights = false;
  // The reference layer matched against (fuzzy_grid.h: why the mean).
  Layer match_layer = Layer::OccupiedMean;
  // Normalized fuzzy overlap in [0, 1]. The mean registration layer reads
  // about 1/K higher than the max-union of K * shape did (true matches
  // 0.9-0.95 where they read 0.6-0.7), so 0.15 became 0.2: at 0.15 a scan of an
  // unrelated corridor registered at 0.154 in test_mapper's lost-robot case.
  double min_score = 0.2;
  double margin = 0.5;  // m added around the predicted footprint when cropping
  // Weight of a quadratic prior toward the prediction, in score units at the
  // window's edge: cost = -score + w * ((dx^2 + dy^2) / window_xy^2 +
  // dtheta^2 / window_theta^2). Keeps a lookalike far from a good prediction
  // (a corridor, a repeated doorway) from winning by a hair. 0 = off.
  // Off by default: 0.05 made intel worse over 5 seeds (0.13 m against 0.07);
  // 0.02 too (intel 0.094 m, simul 0.137 against 0.101). It did make the URG
  // runs with odometry agree better among themselves (0.25 m pairwise against
  // 0.58), not with the runs without odometry. On the mean registration
  // layer (10 seeds, intel / intel with loop closure, against 0.062 (0.090) /
  // 0.060 (0.075) m off): 0.02 0.068 / 0.066, 0.035 0.061 / 0.058, 0.05
  // 0.050 (0.085) / 0.051 (0.075), 0.065 0.065 / 0.058, 0.08 0.054 (0.133) /
  // 0.055 (0.101), 0.1 0.069 / 0.056: no trend beyond the seeds' spread.
  double prior_weight = 0.0;
};

struct RegistrationResult {
  bool ok = false;
  std::string failure;   // why it failed, empty when ok
  Pose2D pose;           // sensor pose in the reference frame
  double score = 0.0;    // normalized fuzzy overlap at `pose`
  double overlap = 0.0;  // fraction of points on known cells at the prediction
  double cov[9] = {0};   // x, y, theta covariance (row-major)
  int evaluations = 0;
  size_t points = 0;
};

// The cropped reference (eq. 9 side) for a smoothed search: a dense window of
// the reference's registration layer (Layer::OccupiedMean) around the new scan's predicted
// footprint, unsmoothed and smoothed.
struct RegistrationReference {
  DenseLayer occupied;  // smoothed (empty when smoothing is off)
  DenseLayer sharp;     // unsmoothed
};

// At most n of `points`, evenly spaced along the scan (keeps the geometry's
// spread); all of them when there are no more than n.
std::vector<WeightedPoint> uniformSubsample(const std::vector<WeightedPoint>& points, size_t n);

class ScanRegistration {
 public:
  explicit ScanRegistration(RegistrationOptions options = RegistrationOptions());
  const RegistrationOptions& options() const { return options_; }

  // Register `points` (sensor frame, weighted) against `reference`, searching
  // around `predicted` (sensor pose in the reference frame).
  RegistrationResult registerScan(const std::vector<WeightedPoint>& points,
                                  const FuzzyGrid& reference, const Pose2D& predicted,
                                  uint64_t seed) const;

  // Normalized fuzzy overlap of `points` placed at `pose` over `layer`, or
  // over the layer of the grid registration matches against (Layer::OccupiedMean).
  static double overlapScore(const std::vector<WeightedPoint>& points, const DenseLayer& layer,
                             const Pose2D& pose);
  static double overlapScore(const std::vector<WeightedPoint>& points, const GridWindow& window,
                             const Pose2D& pose);

  // Eq. (8): keep the points that, at the predicted pose, land on cells the
  // reference has seen. Eq. (9): crop the reference to the points' footprint.
  std::vector<WeightedPoint> cropPoints(const std::vector<WeightedPoint>& points,
                                        const GridWindow& reference, const Pose2D& predicted) const;
  GridWindow referenceWindow(const std::vector<WeightedPoint>& points, const FuzzyGrid& reference,
                             const Pose2D& predicted) const;
  RegistrationReference cropReference(const std::vector<WeightedPoint>& points,
                                      const FuzzyGrid& reference, const Pose2D& predicted) const;

 private:
  // Gauss-Newton on point-to-mean-hit distances from `pose`; the pose is left
  // unchanged when too few points pair up.
  Pose2D refineOnHits(const std::vector<WeightedPoint>& points, const GridWindow& window,
                      const Pose2D& pose) const;
  // The predicted footprint of `points` grown by the search window (cells).
  void footprint(const std::vector<WeightedPoint>& points, const FuzzyGrid& reference,
                 const Pose2D& predicted, int& ix0, int& iy0, int& ix1, int& iy1) const;

  RegistrationOptions options_;
};

}  // namespace fuzzy_slam
