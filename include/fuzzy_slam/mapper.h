// Mapper: the ROS-free SLAM front end. Scans go in one way (with optional
// odometry), poses and the global fuzzy map come out. The nodelet and the
// offline runner both drive this class.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "fuzzy_slam/compact_scan.h"
#include "fuzzy_slam/confidence_model.h"
#include "fuzzy_slam/fuzzy_grid.h"
#include "fuzzy_slam/local_map_builder.h"
#include "fuzzy_slam/loop_closure.h"
#include "fuzzy_slam/motion_prediction.h"
#include "fuzzy_slam/occupancy_rule.h"
#include "fuzzy_slam/odometry_error.h"
#include "fuzzy_slam/pose_graph.h"
#include "fuzzy_slam/relocalizer.h"
#include "fuzzy_slam/scan.h"
#include "fuzzy_slam/scan_registration.h"
#include "fuzzy_slam/submap_graph.h"
#include "fuzzy_slam/tracking_quality.h"

namespace fuzzy_slam {

// What a new scan is registered against: the developing global fuzzy map
// (scan-to-map, the default: each scan is tied to all the earlier ones, so
// errors do not add up scan after scan; Decisions: registration reference,
// in bench/RESULTS.md) or the previous scan's local map (the paper's
// flowchart, Figure 8).
enum class RegistrationReferenceKind { GlobalMap, PreviousScan };

// Mapping, or localization in a frozen map (Mapper::startLocalization).
enum class MapperMode { Mapping, Localization };

// Where localization stands after a scan: Off (mapping); Localized (tracked
// in the map); Relocalizing (no pose yet: the global search has not placed
// the robot, some scans in a row agree so far or a first search is under
// way); Lost (the last finished global search found no acceptable pose, e.g.
// a map of another building, while the next one is under way).
enum class LocalizationState { Off, Localized, Relocalizing, Lost };
std::string toString(LocalizationState s);  // "off", "localized", "relocalizing", "lost"

struct MapperOptions {
  // Confidence model of the laser; "auto": the drivers pick it from the scans.
  SensorProfile sensor = sensorProfile(kAutoSensorProfile);
  LocalMapOptions local_map;
  RegistrationOptions registration;
  MotionModel motion_model = MotionModel::Odometry;
  // Fold the turn during the sweep into the scan's beam angles (scans with a
  // time_increment, e.g. the URG-04LX's 67 ms sweep; see scan_deskew.h).
  bool deskew = true;
  RegistrationReferenceKind reference = RegistrationReferenceKind::GlobalMap;
  double unknown_level = 0.3;  // u of eq. (7)
  // The map is updated when the robot moved this far since the last update
  // (like GMapping's linearUpdate / angularUpdate): integrating every scan of
  // a 10-20 Hz log costs more than it brings (Decisions: map updates).
  double map_update_distance = 0.1;  // m (0: every scan)
  double map_update_angle = 0.05;    // rad (0: every scan)
  // ... and at least this fraction of the median range of the last scan
  // integrated (0: off): moving a given fraction of what the sensor sees
  // renews about that fraction of its view, and a far-seeing scan costs the
  // most to draw (its long free cones).
  double map_update_range_fraction = 0.03;
  uint64_t seed = 1;  // registration of scan i uses seed + i
  // Search windows used when the motion is not measured: motion models
  // constant_velocity, cmd_vel and none (and odometry missing for
  // a scan). A velocity model misses a turn that speeds up by more than the
  // 4 deg registration window (Decisions: unmeasured-motion window).
  double unmeasured_window_xy = 0.25;
  double unmeasured_window_theta = 12.0 * M_PI / 180.0;
  // After this many scans in a row failed to register, the next one is
  // written into the map at its predicted pose: a robot that left the mapped
  // area during a gap (a reconnect, a kidnapping) maps on from there instead of
  // staying lost. 0 = never write a failed scan. Rejected scans (too few
  // readings, time backwards) are not failed registrations and do not count.
  size_t max_consecutive_failures = 10;
  // With measured odometry, a scan that fails to register because fewer than
  // this fraction of its points land on known cells at the predicted pose is
  // beyond the map: written there at once (waiting only adds dead reckoning
  // while the robot drives on into the unmapped part). After a gap a scan
  // registers when this fraction overlaps (registration/min_overlap
  // otherwise). 0 = off (Decisions: gaps, in bench/RESULTS.md).
  double beyond_map_overlap = 0.1;
  // What measured odometry can drift (odometry_error.h). After a gap (scans
  // since the last placed one rejected or failed, and the drift since then
  // beyond the registration window; unmeasured motion: more than
  // max_prediction_gap) the scan is re-acquired by wider searches before
  // anything is written (Mapper::reacquire). A registration that takes the
  // estimate further from the odometry than it can drift over the last
  // odometry_error.stretch is refused unless the loop detector's wide search
  // with its ambiguity check finds the same pose.
  OdometryErrorModel odometry_error;
  // The self-check of the registrations (tracking_quality.h).
  QualityOptions quality;
  // With measured odometry, while the self-check's verdict on the recent
  // registrations is failing, scans are placed by the odometry alone (and
  // mapped there): a run that goes wrong is no worse than dead reckoning.
  // Registration still runs and is judged; a good verdict ends it.
  bool odometry_fallback = true;
  // Velocity-based predictions (constant_velocity, cmd_vel) extrapolate over
  // at most this long (s): after a gap of seconds the last velocity says little.
  double max_prediction_gap = 1.0;
  // Minimum valid readings for a scan to be used.
  size_t min_valid_readings = 20;
  // Submaps, loop detection and the pose graph (off: the incremental mapper).
  LoopClosureOptions loop_closure;
  // The ternary OccupancyGrid's rule (occupancy_rule.h).
  OccupancyRule occupancy;
  // Localization: the map frozen, every scan located in it, the robot placed
  // by the global search (relocalizer.h) at the start and after being lost:
  // max_consecutive_failures scans in a row not registered, the quality
  // verdict failing, or the global search placing a weakly registered scan
  // elsewhere (RelocalizationOptions::check_every): a kidnapped robot. Needs
  // reference global_map.
  MapperMode mode = MapperMode::Mapping;
  RelocalizationOptions relocalization;
};
// Throws std::invalid_argument naming the bad parameter (ranges: parameter_table.h).
void validate(const MapperOptions& o);

struct MapperResult {
  // DeadReckoned: placed at the odometry prediction because tracking is
  // failing (MapperOptions::odometry_fallback); the registration was still
  // run and judged.
  enum class Status { Initialized, Registered, RegistrationFailed, Rejected, DeadReckoned };
  Status status = Status::Rejected;
  std::string message;  // why, when not Registered/Initialized
  Pose2D base_pose;     // base in the map frame
  Pose2D laser_pose;    // laser in the map frame
  Pose2D predicted_base_pose;
  RegistrationResult registration;
  bool map_updated = false;
  // A failed scan written at its predicted pose after max_consecutive_failures.
  bool reanchored = false;
  // Placed by the wide search after a gap (MapperOptions::odometry_error).
  bool reacquired = false;
  // Localization: the state after this scan, and whether the global search
  // placed it (relocalizer.h).
  LocalizationState localization = LocalizationState::Off;
  bool relocalized = false;
  // The registration corrected the odometry prediction by more than the
  // odometry can drift; `refused`: and the ambiguity check refused it.
  bool implausible = false;
  bool refused = false;
  double processing_ms = 0.0;
};

struct TrajectoryEntry {
  double stamp;
  Pose2D laser_pose;
  Pose2D base_pose;
  double score;
};

// What addScan tracks from scan to scan (a state file keeps it to continue
// the same log as if the run had not stopped; Mapper::resumeAt starts a new one).
struct MapperTracking {
  std::optional<double> last_stamp;
  std::optional<Pose2D> last_update_pose;
  double update_distance = 0.0;
  size_t integrated = 0, failures = 0, consecutive_failures = 0;
  MotionSince since_placed;
  size_t scans_since_placed = 0;
  MotionSince odometry_so_far;
  std::deque<OdometryStretch::Placed> stretch;
  std::optional<Pose2D> motion_odom;
  std::optional<double> last_placed_stamp;
  TrackingQuality::State quality;
  bool dead_reckoning = false;
  size_t dead_reckoned_since = 0, dead_reckoned = 0;
  uint64_t scan_count = 0;  // the next scan's registration seed is seed + scan_count
  uint64_t map_version = 0;
  bool finished = false;
  MotionPredictor::State predictor;
};

// A mapper's whole state but its options (io/state_mapper.h reads and writes it).
struct MapperState {
  MapperTracking tracking;
  std::vector<TrajectoryEntry> trajectory;
  SubmapGraph::State graph;  // loop closure on: the map is drawn from its submaps
  // Loop closure off: every integrated scan, its laser pose in the map frame
  // (the map is drawn from them, as they were integrated).
  std::vector<CompactScan> scans;
  FuzzyGrid previous;  // reference previous_scan: the last scan's map
};

class Mapper {
 public:
  explicit Mapper(MapperOptions options = MapperOptions());

  // The scan's base pose in the odometry frame, when there is odometry.
  MapperResult addScan(const Scan& scan, const std::optional<Pose2D>& odom = std::nullopt);

  void setCommandedVelocity(double v, double w) { predictor_.setCommand(v, w); }
  void reset();
  // End of the input (a log's last scan): with loop closure, the current
  // submap is closed like every other one (loop detection, optimization), so
  // the last scans get their loops too, and the map is drawn again where the
  // graph has moved the submaps. Returns whether the graph changed.
  bool finish();
  // With loop closure the live map is drawn again only when a submap moved
  // more than loop_closure.rebuild_shift, and at once only around the robot;
  // this draws the rest, and for any move left (before the map is saved).
  // Returns whether it drew.
  bool refreshMap();
  // Draws what the last corrections left stale (the parts away from the
  // robot), without refreshMap's redraw of the smaller moves: what a published
  // map needs to show every submap where the graph puts it. Returns whether it drew.
  bool drawStale();
  // refreshMap() for an output that lets scans in between: markRefresh()
  // marks what refreshMap() draws, and drawStalePart() draws what is stale
  // one square of part_tiles x part_tiles tiles per call
  // (SubmapGraph::renderStalePart), the map ending as drawStale() leaves it;
  // it returns whether it drew a part (false: nothing was left).
  void markRefresh();
  bool drawStalePart(int part_tiles);

  const FuzzyGrid& map() const { return grid_; }
  const std::vector<TrajectoryEntry>& trajectory() const { return trajectory_; }
  const MapperOptions& options() const { return options_; }
  const ConfidenceModel& model() const { return builder_.model(); }
  const LocalMapBuilder& builder() const { return builder_; }
  // Map-frame pose of the base at the last accepted scan.
  std::optional<Pose2D> lastPose() const;
  size_t scansIntegrated() const { return integrated_; }
  size_t registrationFailures() const { return failures_; }
  // The self-check of the registrations so far.
  const TrackingQuality& quality() const { return quality_; }
  // Whether scans are being placed by odometry alone (odometry_fallback).
  bool deadReckoning() const { return dead_reckoning_; }
  size_t scansDeadReckoned() const { return dead_reckoned_; }
  // Increments whenever the map changes (for publishers).
  uint64_t mapVersion() const { return map_version_; }
  // Submaps, pose graph and loops (empty when loop_closure.enabled is false).
  const SubmapGraph& submapGraph() const { return graph_; }
  // Without loop closure: every integrated scan at its laser pose (map
  // frame), in order, what a state file keeps to draw the map again (with
  // loop closure the submaps keep them); and the memory they take.
  const std::vector<CompactScan>& keptScans() const { return kept_scans_; }
  size_t keptScansBytes() const;
  const FuzzyGrid& previousScanMap() const { return previous_; }

  // Saving and resuming (issue 21). settle() draws the map whole from the
  // submaps, and the open submap's grid from its kept scans: what restore()
  // draws, so that this mapper and one restored from its state continue
  // alike (call it before the state is taken). Without loop closure the
  // map is drawn again from the kept scans only when one of them does not
  // give its readings back exactly (CompactScan::exact: ranges that are not
  // whole millimetres); otherwise the live map already is what restore()
  // draws from them.
  void settle();
  MapperTracking tracking() const;
  // Takes a saved state (into a mapper built with the options it was saved
  // with). Throws std::invalid_argument naming what disagrees (the
  // trajectory and the submaps' path of different lengths, ...), before
  // anything changes.
  void restore(MapperState state);
  // A new log starts with the base at `base` (map frame): the next scan is
  // registered against the map from there; what tracked the old log's
  // odometry and time is forgotten. Without it, a restored mapper continues
  // the saved log (its odometry and time).
  void resumeAt(const Pose2D& base);
  // A restored mapper goes on with a new log from an unknown pose (issue 21
  // item 2): the next scans are located in the map as it is by the global
  // search (as localization does, nothing written), and once one is placed
  // mapping goes on from there. localizing() until then.
  void resumeByRelocalization();

  // Localization (MapperOptions::mode): freeze the map as it is (finished
  // and drawn: no integration, no submaps, no loops from now on) and locate
  // the following scans in it, from an unknown pose. A mapper made with mode
  // localization starts so on its empty map; call it again once a map is in
  // place (a mapper that just mapped, a loaded state).
  void startLocalization();
  bool localizing() const { return relocalizer_ != nullptr; }
  // What the relocalizer's search holds now (levels, place index, open nodes).
  size_t relocalizationBytes() const { return relocalizer_ ? relocalizer_->memoryBytes() : 0; }
  LocalizationState localizationState() const { return localization_; }
  const std::string& localizationReason() const { return localization_reason_; }
  // The scans localized so far (the mapped trajectory() stays as it was).
  const std::vector<TrajectoryEntry>& localizedPath() const { return localized_; }

 private:
  // The steps of addScan.
  // Why `scan` is not used (a message), or empty.
  std::string rejection(const Scan& scan) const;
  // The opening of both addScan paths: the rated range applied to `scan`,
  // the odometry's motion tracked; the scan's index, or none when it is
  // rejected (res.message says why).
  std::optional<uint64_t> admitScan(Scan& scan, const std::optional<Pose2D>& odom,
                                    MapperResult& res);
  // The base's turn rate (rad/s) during the scan's sweep (0 for a scan with
  // no time_increment or no motion to go by).
  double sweepTurnRate(const Scan& scan, const Pose2D& predicted,
                       const std::vector<TrajectoryEntry>& path) const;
  // The odometry's motion since the last placed scan, rejected scans included.
  void trackMotion(const std::optional<Pose2D>& odom);
  // After a gap: `near_reg` in three times its window with the loop
  // detector's budget; when that fails or its optimum is at the window's
  // edge, confirm() in a window that holds `bound` (the odometry's plausible
  // error).
  RegistrationResult reacquire(const std::vector<WeightedPoint>& points, const FuzzyGrid& reference,
                               const Pose2D& predicted_laser, const DriftBound& bound,
                               const ScanRegistration& near_reg, uint64_t seed) const;
  // The loop detector's wide search with its ambiguity check for one scan,
  // in its window or one holding `bound`.
  LoopMatch confirm(const std::vector<WeightedPoint>& points, const FuzzyGrid& reference,
                    const Pose2D& predicted_laser, const DriftBound& bound, uint64_t seed) const;
  // Register the scan's points against the reference from the prediction;
  // sets res's status, registration and message; returns the base pose.
  Pose2D registerScan(const Scan& scan, const std::vector<WeightedPoint>& points, bool measured,
                      const std::optional<Pose2D>& odom, uint64_t index, MapperResult& res);
  // Loop closure: extend the path and start a submap when one is due (which
  // may optimize the graph and move the map frame under the robot: `base`
  // and the mapper's poses are carried along). Returns whether one started.
  bool placeInGraph(Pose2D& base, double stamp, const MapperResult& res);
  bool mapUpdateDue(const MapperResult& res, const Pose2D& base, bool new_submap) const;
  void integrate(const Scan& scan, const std::vector<WeightedPoint>& points,
                 const MapperResult& res);
  // The trajectory where the graph now puts it, and the map marked to be
  // drawn again when a submap moved more than rebuild_shift.
  void applyGraph();
  // Draw what a loop correction left stale (SubmapGraph::renderNear) where a
  // search for `points` from the laser at `laser` in a window of window_xy /
  // window_theta reads the map: the footprint ScanRegistration and the loop
  // detector crop to (eq. 9); and where the local map `local` writes. Nothing
  // to do (and nothing computed) when nothing is stale.
  void drawWhereRead(const std::vector<WeightedPoint>& points, const Pose2D& laser,
                     double window_xy, double window_theta);
  void drawWhereWritten(const LocalFuzzyMap& local);
  // Loop closure off: the map drawn from the kept scans alone, in order.
  void drawKeptScans();
  // addScan in localization (mapper_localization.cpp).
  MapperResult localizeScan(const Scan& input, const std::optional<Pose2D>& odom);
  // Localized: why a scan registered at `laser` with `score` is elsewhere in
  // the map (RelocalizationOptions::check_every), or empty.
  std::string trackedElsewhere(const std::vector<WeightedPoint>& points, const Pose2D& laser,
                               double score, uint64_t seed);
  // The tracking state starts afresh (a new localization, a relocalized pose).
  void restartTracking();

  MapperOptions options_;
  LocalMapBuilder builder_;
  ScanRegistration registration_;
  ScanRegistration unmeasured_registration_;  // the same in the unmeasured_window_*
  MotionPredictor predictor_;
  FuzzyGrid grid_;
  FuzzyGrid previous_;  // the last scan alone, for RegistrationReferenceKind::PreviousScan
  std::optional<double> last_stamp_;
  std::vector<TrajectoryEntry> trajectory_;
  std::optional<Pose2D> last_update_pose_;
  // map_update_range_fraction x the last integrated scan's median range (m)
  double update_distance_ = 0.0;
  LocalFuzzyMap scratch_;
  size_t integrated_ = 0;
  size_t failures_ = 0;
  size_t consecutive_failures_ = 0;
  MotionSince since_placed_;       // odometry since the last placed scan
  size_t scans_since_placed_ = 0;  // rejected or failed since then
  MotionSince odometry_so_far_;    // ... and since the start
  OdometryStretch stretch_;
  std::optional<Pose2D> motion_odom_;
  std::optional<double> last_placed_stamp_;
  TrackingQuality quality_;
  bool dead_reckoning_ = false;
  size_t dead_reckoned_since_ = 0;  // registrations judged since the last failing verdict
  size_t dead_reckoned_ = 0;
  uint64_t scan_count_ = 0;
  uint64_t map_version_ = 0;
  SubmapGraph graph_;
  std::vector<CompactScan> kept_scans_;  // loop closure off (keptScans)
  bool map_is_kept_scans_ = true;        // ... and grid_ is them drawn in order
  bool finished_ = false;                // finish() ran and no scan came since
  // Localization (startLocalization): the global search over the frozen map.
  std::unique_ptr<Relocalizer> relocalizer_;
  bool map_when_placed_ = false;  // resumeByRelocalization: mapping once placed
  LocalizationState localization_ = LocalizationState::Off;
  std::string localization_reason_;
  size_t unregistered_in_a_row_ = 0;
  double tracking_score_ = 0.0;  // the tracking's usual score (trackedElsewhere)
  size_t scans_since_check_ = 0;
  std::vector<TrajectoryEntry> localized_;
};

}  // namespace fuzzy_slam
