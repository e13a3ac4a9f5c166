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

// "Decisions: X" names the section of bench/RESULTS.md with the evidence for
// a default.
struct RegistrationOptions {
  // Half-widths of the search box around the prediction. Fixed, not scaled
  // with the predicted motion: the error is the registration's against the
  // growing map, not the prediction's (Decisions: registration search window).
  double window_xy = 0.15;                  // m
  double window_theta = 4.0 * M_PI / 180.;  // rad
  CuckooOptions cuckoo;                     // budget, nests, seed (Decisions: Cuckoo budget)
  // Gaussian smoothing of the reference for the search (sigma in cells, 0 =
  // none): widens the cost's basin; off (Decisions: reference smoothing).
  double smoothing_sigma_cells = 0.0;
  // Coordinate descent with shrinking steps on the unsmoothed layer after the
  // search, this many evaluations; 0 = off (Decisions: local refinement).
  int refine_evaluations = 60;
  // Sub-cell refinement on the map's mean hit positions: point-to-point
  // Gauss-Newton, this many iterations; 0 = off, the default (Decisions:
  // sub-cell refinement).
  int hit_refine_iterations = 0;
  double hit_match_distance = 0.075;  // m: a point pairs with a mean hit this close
  // Registration points kept, a uniform subsample of the scan's occupied
  // points: the search's cost is linear in them (Decisions: registration points).
  int max_points = 200;
  double min_overlap = 0.25;  // fraction of points landing on known reference cells
  // Eq. (8) keeps a point when a cell the reference has seen lies within this
  // distance (m) of where the prediction puts it (0: its own cell only). With
  // 0 the crop is lopsided at a wall, keeping the points just in front of it
  // and dropping those just behind, and pulls the scan one way (Decisions:
  // crop tolerance).
  double crop_tolerance = 0.05;
  // Weight each point by its reading's confidence K(rho) (eq. 4) instead of
  // counting every point the same. Off: K falls with range and would mute the
  // far points that fix the heading best (Decisions: registration point weights).
  bool confidence_weights = false;
  // The reference layer matched against (fuzzy_grid.h: why the mean).
  Layer match_layer = Layer::OccupiedMean;
  // Least normalized fuzzy overlap in [0, 1] for a registration to count:
  // below it a scan of an unrelated place can match (Decisions: registration
  // min_score).
  double min_score = 0.2;
  double margin = 0.5;  // m added around the predicted footprint when cropping (eq. 9)
  // Weight of a quadratic prior toward the prediction, in score units at the
  // window's edge: cost = -score + w * ((dx^2 + dy^2) / window_xy^2 +
  // dtheta^2 / window_theta^2), against a lookalike far from a good
  // prediction winning by a hair. 0 = off, the default (Decisions: prediction
  // prior).
  double prior_weight = 0.0;
  // Surface reads: a point on a straight stretch of surface (it and its two
  // neighbouring hits in the scan on a line) reads the reference's largest
  // value along the segments toward the neighbours at least surface_min_gap
  // away, up to half-way and at most surface_reach (m; 0 = off). A wall seen
  // at grazing incidence is drawn as blobs one beam apart that move with the
  // robot; a point read alone prefers the pose the blobs were drawn from
  // (Decisions: surface reads).
  double surface_reach = 1.0;
  double surface_min_gap = 0.1;  // m
  // Whether surface reads score the search, its refinement and the
  // covariance (true), or only the flatness test of
  // degenerate_curvature_ratio at the point-by-point optimum (false): the
  // search then finds the same optimum as without them (Decisions: surface
  // reads).
  bool surface_reads_in_search = false;
  // When the score's curvature along one direction of translation is below
  // this fraction of that across it (a corridor, a road between parallel
  // walls), the correction along it is dropped: the prediction holds there.
  // Not in the loop detector's fine registration. 0 = off (Decisions:
  // surface reads).
  double degenerate_curvature_ratio = 0.1;
  // The flatness test applies only when at least this share of the points
  // read along surfaces: elsewhere the surface reads leave the point-by-point
  // curvature nearly as it is, and a weakly curved direction there is
  // information the prediction would lose (Decisions: surface reads). 0 =
  // always (the only way to test point by point, with surface_reach 0).
  double flatness_min_surface_share = 0.5;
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

// What a reference grid must keep for this registration: the hit positions
// only for the hit refinement (hit_refine_iterations > 0).
inline HitPositions hitPositionsFor(const RegistrationOptions& o) {
  return o.hit_refine_iterations > 0 ? HitPositions::Kept : HitPositions::Dropped;
}

// At most n of `points`, evenly spaced along the scan (keeps the geometry's
// spread); all of them when there are no more than n.
std::vector<WeightedPoint> uniformSubsample(const std::vector<WeightedPoint>& points, size_t n);

// Points prepared for scoring many poses (ScanRegistration::overlapScore):
// split by coordinate, with their weight sum, the score's denominator (summed
// in the points' order, as scoring them one by one sums it).
struct OverlapPoints {
  std::vector<double> x, y, w;
  double weight_sum = 0.0;
  bool unit_weights = true;  // every weight 1: each product w * value is the value
  explicit OverlapPoints(const std::vector<WeightedPoint>& points = {});
};

// Points with their surface reads (RegistrationOptions::surface_reach): the
// samples of point k (sensor frame) are [begin[k], begin[k + 1]), the point
// itself first.
struct SurfacePoints {
  std::vector<double> x, y;
  std::vector<uint32_t> begin;
  std::vector<float> w;
  double weight_sum = 0.0;
  size_t read_along = 0;  // points with samples beyond their own
};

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
  static double overlapScore(const OverlapPoints& points, const GridWindow& window,
                             const Pose2D& pose);
  // The same with surface reads: each point scores its largest sample.
  static double overlapScore(const SurfacePoints& points, const GridWindow& window,
                             const Pose2D& pose);

  // Eq. (8): keep the points that, at the predicted pose, land on cells the
  // reference has seen. Eq. (9): crop the reference to the points' footprint.
  std::vector<WeightedPoint> cropPoints(const std::vector<WeightedPoint>& points,
                                        const GridWindow& reference, const Pose2D& predicted) const;
  // The indices of the points cropPoints keeps.
  std::vector<size_t> cropIndices(const std::vector<WeightedPoint>& points,
                                  const GridWindow& reference, const Pose2D& predicted) const;
  // Points `kept` of `points` (in beam order) with their surface reads, every
  // `step` m up to surface_reach.
  SurfacePoints surfacePoints(const std::vector<WeightedPoint>& points,
                              const std::vector<size_t>& kept, double step) const;
  // How many of them read along a surface (SurfacePoints::read_along),
  // without making the samples.
  size_t surfaceReadCount(const std::vector<WeightedPoint>& points, const std::vector<size_t>& kept,
                          double step) const;
  GridWindow referenceWindow(const std::vector<WeightedPoint>& points, const FuzzyGrid& reference,
                             const Pose2D& predicted) const;
  RegistrationReference cropReference(const std::vector<WeightedPoint>& points,
                                      const FuzzyGrid& reference, const Pose2D& predicted) const;
  // The predicted footprint of `points` grown by the search window (cells).
  void footprint(const std::vector<WeightedPoint>& points, const FuzzyGrid& reference,
                 const Pose2D& predicted, int& ix0, int& iy0, int& ix1, int& iy1) const;

 private:
  // Point k's reads along the straight surface through it and its neighbouring
  // hits: the unit direction toward the next hit and the samples, every `step`
  // m, toward the previous and the next one (none off a straight surface).
  struct SurfaceRun {
    double ux = 0, uy = 0;
    int samples[2] = {0, 0};
    bool any() const { return samples[0] + samples[1] > 0; }
  };
  SurfaceRun surfaceRun(const std::vector<WeightedPoint>& points, size_t k, double step) const;
  // Gauss-Newton on point-to-mean-hit distances from `pose`; the pose is left
  // unchanged when too few points pair up.
  Pose2D refineOnHits(const std::vector<WeightedPoint>& points, const GridWindow& window,
                      const Pose2D& pose) const;
  RegistrationOptions options_;
};

}  // namespace fuzzy_slam
