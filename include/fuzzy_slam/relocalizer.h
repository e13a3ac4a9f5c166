// Relocalizer: where a scan lies in the whole map when its pose is unknown
// (the start of localization, a kidnapped robot, resuming a saved map). The
// global search of the method (Cuckoo search's strength is a wide window; at
// the whole map and every heading it is done exactly instead): best-first
// branch and bound over the map's translations at every heading, bounded by
// sliding-window maxima of the registration layer at full resolution (as in
// Cartographer's fast correlative matcher: each level's bound covers exactly
// its node's translations, twice as tight as MatchPyramid's decimated
// blocks; Decisions: relocalization search, in bench/RESULTS.md), the
// leaves scored as registration scores (MatchPyramid level 0). The optimum
// is polished by the mapper's
// registration and judged by the loop detector's checks (loop_closure.h:
// score, overlap, no second optimum far from it scoring nearly as well); a
// pose is given only when several scans in a row find poses that agree with
// the odometry between them, so that one lucky scan does not place the robot.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "fuzzy_slam/fuzzy_grid.h"
#include "fuzzy_slam/local_map_builder.h"
#include "fuzzy_slam/loop_closure.h"
#include "fuzzy_slam/match_pyramid.h"
#include "fuzzy_slam/odometry_error.h"
#include "fuzzy_slam/pose2d.h"
#include "fuzzy_slam/scan_registration.h"

namespace fuzzy_slam {

struct RelocalizationOptions {
  // Scans in a row that agree with a global optimum before a pose is given
  // (1: the first accepted scan places the robot): the optimum moved by the
  // odometry, each next scan registers there (the loop checks' min_score and
  // min_overlap) within agreement_* plus the odometry's plausible drift
  // since the last (odometry_error/*; without odometry the unmeasured
  // windows).
  int agreeing_scans = 3;
  double agreement_xy = 0.2;                    // m
  double agreement_theta = 3.0 * M_PI / 180.0;  // rad
  // Branch and bound: levels above the grid (the coarsest nodes 2^levels
  // cells wide), and the most bounds one scan's search may compute before
  // it gives up (lost).
  int pyramid_levels = 6;
  int max_bounds = 2000000;
  // Points of the scan searched with (a uniform subsample).
  int max_points = 60;
  // With no optimum to verify, the global search runs on every this-many-th
  // scan (its cost spread over them).
  int search_every = 1;
  // While localized, a scan that registers scoring below the loop checks'
  // ambiguity_ratio times the tracking's usual score (an average over about
  // this many scans) is checked by the global search, at most once in this
  // many scans: an accepted optimum away from the tracked pose (beyond
  // ambiguity_distance / _angle) means the tracking follows a look-alike
  // place (a kidnapped robot in a symmetric building): relocalize. 0: off.
  // Decisions: kidnapped robot check, in bench/RESULTS.md.
  int check_every = 20;
};
// Throws std::invalid_argument naming the bad relocalization/* parameter.
void validate(const RelocalizationOptions& o);

// One scan's global search.
struct GlobalMatch {
  bool accepted = false;
  std::string reason;            // why not accepted, "accepted" otherwise
  Pose2D pose;                   // the laser in the map frame
  double score = 0.0;            // the polished registration's score
  double overlap = 0.0;          // fraction of points on known cells there
  double second_score = 0.0;     // best grid score far from `pose` (ambiguity)
  double best_grid_score = 0.0;  // the grid score at `pose`, second_score's reference
  Pose2D second_pose;
  size_t bounds = 0;  // region scores computed (its cost)
};

// The relocalizer's verdict on a scan.
struct Relocalization {
  // Placed: `laser_pose` is where the robot is. Otherwise `agreeing` scans
  // in a row agree so far (0: none; the robot is lost for now).
  bool placed = false;
  int agreeing = 0;
  std::string reason;
  Pose2D laser_pose;
  GlobalMatch match;  // this scan's global search
};

class Relocalizer {
 public:
  // `map` must outlive the relocalizer and stay unchanged (a frozen map):
  // its pyramid is built once. `loops`: the thresholds of the loop checks
  // (min_score, min_overlap, ambiguity_*); `fine`: the mapper's registration
  // (polish); `odometry`: the agreement's drift allowance.
  Relocalizer(const FuzzyGrid& map, const RelocalizationOptions& options,
              const LoopClosureOptions& loops, const RegistrationOptions& fine,
              const OdometryErrorModel& odometry, const DriftBound& unmeasured);

  // The global search for one scan's points (sensor frame), no prediction.
  GlobalMatch search(const std::vector<WeightedPoint>& points, uint64_t seed) const;

  // One scan of a relocalization: its points, the laser's mounting on the
  // base and the base's odometry (nullopt: not measured). Placed once
  // agreeing_scans in a row agree with a global optimum.
  Relocalization add(const std::vector<WeightedPoint>& points, const Pose2D& sensor_pose,
                     const std::optional<Pose2D>& odom, uint64_t seed);
  // Forget the scans so far (a new relocalization).
  void reset();

  const RelocalizationOptions& options() const { return options_; }
  size_t memoryBytes() const;

 private:
  // Per pyramid level, whether a cell's translations hold a free cell of the
  // map (the laser stands where the map saw free space: eq. 7 below u).
  struct FreeLevel {
    int i0 = 0, j0 = 0, width = 0, height = 0;
    std::vector<uint8_t> cells;
    bool at(int i, int j) const {
      i -= i0, j -= j0;
      return i >= 0 && j >= 0 && i < width && j < height &&
             cells[static_cast<size_t>(j) * width + i];
    }
  };
  // Per level k >= 1, every cell a of the grid (offset by origin_) holding
  // the largest layer value over cells [a, a + 2^k + 1] in x and y (ceil(255 v)):
  // what a bilinear read of a point moved by a translation in [0, 2^k) cells
  // can read (bounds_[0] is empty: leaves are scored).
  struct BoundLevel {
    std::vector<uint8_t> cells;
  };
  int origin_i_ = 0, origin_j_ = 0, width_ = 0, height_ = 0;
  std::vector<BoundLevel> bounds_;
  friend struct RelocalizerSearch;
  void buildBounds(int top);
  // The pose the last global optimum gives the base, moved along by the
  // scans that agreed with it since; how many agreed; the odometry's motion
  // since the last of them.
  std::optional<Pose2D> hypothesis_;
  int agreeing_ = 0;
  MotionSince motion_;
  size_t scans_ = 0;  // since reset(): which scans the global search runs on
  std::optional<Pose2D> last_odom_;

  const FuzzyGrid& map_;
  RelocalizationOptions options_;
  LoopClosureOptions loops_;
  RegistrationOptions fine_;
  OdometryErrorModel odometry_;
  DriftBound unmeasured_;
  int min_ix_ = 0, min_iy_ = 0, max_ix_ = -1, max_iy_ = -1;  // the map's cells
  std::unique_ptr<MatchPyramid> pyramid_;                    // level 0 only: the leaves' scores
  std::vector<FreeLevel> free_;                              // free_[k]: level k
};

}  // namespace fuzzy_slam
