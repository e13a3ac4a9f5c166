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
// is polished by the mapper's registration and judged by the loop
// detector's checks (loop_closure.h: score, overlap, no second optimum far
// from it scoring nearly as well, searched on from the same open nodes); a
// pose is given only when several scans in a row find poses that agree with
// the odometry between them, so that one lucky scan does not place the robot.
// A search computes a bounded number of bounds per scan and goes on with the
// next scans (its scan's optimum carried by the odometry), so that a scan's
// CPU stays bounded while relocalizing or lost (Decisions: relocalization
// search).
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
#include "fuzzy_slam/place_index.h"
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
  // The most bounds a global search computes per scan (0: no limit): it
  // goes on with the next scans, its optimum moved by the odometry since
  // (without odometry it runs on its scan alone). lost_bounds_per_scan once
  // a search found nothing like the scan (no optimum, or one refused for
  // other reasons than ambiguity): the robot is likely outside the map, and
  // is searched for in the background until a search finds an optimum.
  int bounds_per_scan = 1000000;
  int lost_bounds_per_scan = 3000;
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
  // The prefilter (PlaceIndex): the map's free cells place_spacing apart,
  // each with a range profile clipped at place_range; a search opens only
  // nodes within place_spacing of the place_candidates places whose profile
  // best matches the scan's, at headings near each one's place_headings best
  // rotations (0 candidates: the whole map at every heading). Off by
  // default: the ambiguity check then sees only the candidates, and a map
  // holding a place twice (drift) was placed in one copy where the whole
  // search refuses both (Decisions: relocalization prefilter, in
  // bench/RESULTS.md).
  int place_candidates = 0;
  int place_headings = 2;
  double place_spacing = 0.5;  // m
  double place_range = 8.0;    // m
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
  size_t bounds = 0;  // region scores computed (its cost, over all its scans)
};

// The relocalizer's verdict on a scan.
struct Relocalization {
  // Placed: `laser_pose` is where the robot is. Otherwise `agreeing` scans
  // in a row agree so far (0: none), and `lost` when the last finished
  // global search found no acceptable pose.
  bool placed = false;
  int agreeing = 0;
  bool lost = false;
  size_t bounds = 0;  // region bounds computed on this scan (its cost)
  std::string reason;
  Pose2D laser_pose;
  GlobalMatch match;  // this scan's global search
};

class Relocalizer {
 public:
  // `map` must outlive the relocalizer and stay unchanged (a frozen map).
  // The search's levels (and place index) are built by the first search and
  // freed by reset() (the robot placed or a new relocalization), so a
  // tracked robot does not hold them. `loops`: the thresholds of the loop checks (min_score,
  // min_overlap, ambiguity_*); `fine`: the mapper's registration (polish);
  // `odometry`: the agreement's drift allowance.
  Relocalizer(const FuzzyGrid& map, const RelocalizationOptions& options,
              const LoopClosureOptions& loops, const RegistrationOptions& fine,
              const OdometryErrorModel& odometry, const DriftBound& unmeasured);
  ~Relocalizer();

  // The whole global search for one scan's points (sensor frame), no
  // prediction, in this call.
  GlobalMatch search(const std::vector<WeightedPoint>& points, uint64_t seed);

  // One scan of a relocalization: its points, the laser's mounting on the
  // base and the base's odometry (nullopt: not measured). A global search
  // computes at most bounds_per_scan bounds a scan and goes on with the
  // next scans; its optimum, moved by the odometry since the searched scan,
  // is what they verify. Placed once agreeing_scans in a row agree with it.
  Relocalization add(const std::vector<WeightedPoint>& points, const Pose2D& sensor_pose,
                     const std::optional<Pose2D>& odom, uint64_t seed);
  // Forget the scans so far and the search in progress (a new
  // relocalization), and free the search's levels and place index.
  void reset();

  const RelocalizationOptions& options() const { return options_; }
  // The search's levels, place index and open nodes held now.
  size_t memoryBytes() const;

 private:
  struct Levels;  // the branch and bound's levels over the map (relocalizer.cpp)
  struct Search;  // one global search, resumable
  const Levels& levels();
  const PlaceIndex& places();
  std::unique_ptr<Search> start(const std::vector<WeightedPoint>& points, uint64_t seed);
  // This scan found where the hypothesis, moved by the odometry since its
  // scan, puts it: agreeing scans counted, placed, or the hypothesis dropped.
  Relocalization verify(const std::vector<WeightedPoint>& points, const Pose2D& sensor_pose,
                        const std::optional<Pose2D>& odom, uint64_t seed);
  // `out` with agreeing_ scans agreeing on the laser at `laser`: placed
  // there (`placed_reason`) once agreeing_scans do, else "N of M scans agree"
  // after `prefix`.
  Relocalization& countAgreement(Relocalization& out, const Pose2D& laser,
                                 const std::string& placed_reason, const std::string& prefix);

  // The pose the last global optimum gives the base, moved along by the
  // scans that agreed with it since; the odometry at its scan; how many
  // agreed; the odometry's motion since its scan.
  std::optional<Pose2D> hypothesis_;
  std::optional<Pose2D> hypothesis_odom_;
  int agreeing_ = 0;
  MotionSince motion_;
  size_t scans_ = 0;  // since reset(): which scans a global search starts on
  std::optional<Pose2D> last_odom_;
  // The search in progress: its scan's odometry and laser mounting, the
  // motion since, and whether the last finished one found no pose (lost).
  std::unique_ptr<Search> search_;
  std::optional<Pose2D> search_odom_;
  Pose2D search_sensor_;
  MotionSince search_motion_;
  size_t search_scan_ = 0;
  bool lost_ = false;
  bool outside_ = false;  // the last finished search found nothing like its scan

  const FuzzyGrid& map_;
  RelocalizationOptions options_;
  LoopClosureOptions loops_;
  RegistrationOptions fine_;
  OdometryErrorModel odometry_;
  DriftBound unmeasured_;
  int min_ix_ = 0, min_iy_ = 0, max_ix_ = -1, max_iy_ = -1;  // the map's cells
  bool has_map_ = false;
  std::unique_ptr<Levels> levels_;
  std::unique_ptr<PlaceIndex> places_;
};

}  // namespace fuzzy_slam
