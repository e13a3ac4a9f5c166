// Mapper: the ROS-free SLAM front end. Scans go in one way (with optional
// odometry), poses and the global fuzzy map come out. The nodelet and the
// offline runner both drive this class.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "fuzzy_slam/confidence_model.h"
#include "fuzzy_slam/fuzzy_grid.h"
#include "fuzzy_slam/local_map_builder.h"
#include "fuzzy_slam/loop_closure.h"
#include "fuzzy_slam/motion_prediction.h"
#include "fuzzy_slam/occupancy_rule.h"
#include "fuzzy_slam/pose_graph.h"
#include "fuzzy_slam/scan.h"
#include "fuzzy_slam/scan_registration.h"
#include "fuzzy_slam/submap.h"

namespace fuzzy_slam {

// What a new scan is registered against: the developing global fuzzy map
// (scan-to-map, the default: each scan is tied to all the earlier ones, so
// errors do not add up scan after scan; Decisions: registration reference,
// in bench/RESULTS.md) or the previous scan's local map (the paper's
// flowchart, Figure 8).
enum class RegistrationReferenceKind { GlobalMap, PreviousScan };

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
  // staying lost. 0 = never write a failed scan.
  size_t max_consecutive_failures = 10;
  // Velocity-based predictions (constant_velocity, cmd_vel) extrapolate over
  // at most this long (s): after a gap of seconds the last velocity says little.
  double max_prediction_gap = 1.0;
  // Minimum valid readings for a scan to be used.
  size_t min_valid_readings = 20;
  // Submaps, loop detection and the pose graph (off: the incremental mapper).
  LoopClosureOptions loop_closure;
  // The ternary OccupancyGrid's rule (occupancy_rule.h).
  OccupancyRule occupancy;
};
// Throws std::invalid_argument naming the bad parameter (ranges: parameter_table.h).
void validate(const MapperOptions& o);

struct MapperResult {
  enum class Status { Initialized, Registered, RegistrationFailed, Rejected };
  Status status = Status::Rejected;
  std::string message;  // why, when not Registered/Initialized
  Pose2D base_pose;     // base in the map frame
  Pose2D laser_pose;    // laser in the map frame
  Pose2D predicted_base_pose;
  RegistrationResult registration;
  bool map_updated = false;
  // A failed scan written at its predicted pose after max_consecutive_failures.
  bool reanchored = false;
  double processing_ms = 0.0;
};

// One loop candidate tried, accepted or not (for logs and pictures).
struct LoopCandidate {
  double stamp = 0.0;        // of the scan that finished the query submap
  size_t query_submap = 0;   // the finished submap
  size_t target_submap = 0;  // the older one it was matched against
  bool accepted = false;
  std::string reason;
  Pose2D predicted;  // query anchor in the target's grid frame, by the estimate
  LoopMatch match;
  // The loop edge it makes (accepted) or would have made: the query anchor in
  // the target anchor's frame, and the stamps of the two anchor scans (to
  // check edges against a reference trajectory).
  Pose2D edge;
  double query_anchor_stamp = 0.0, target_anchor_stamp = 0.0;
};

struct TrajectoryEntry {
  double stamp;
  Pose2D laser_pose;
  Pose2D base_pose;
  double score;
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
  // the last scans get their loops too, and the map is rebuilt from the
  // submaps where the graph has moved them. Returns whether the graph changed.
  bool finish();
  // With loop closure the live map is rebuilt only when a submap moved more
  // than loop_closure.rebuild_shift; this rebuilds it for any move left
  // (before the map is saved). Returns whether it rebuilt.
  bool refreshMap();

  const FuzzyGrid& map() const { return grid_; }
  const std::vector<TrajectoryEntry>& trajectory() const { return trajectory_; }
  const MapperOptions& options() const { return options_; }
  const ConfidenceModel& model() const { return builder_.model(); }
  const LocalMapBuilder& builder() const { return builder_; }
  // Map-frame pose of the base at the last accepted scan.
  std::optional<Pose2D> lastPose() const;
  size_t scansIntegrated() const { return integrated_; }
  size_t registrationFailures() const { return failures_; }
  // Increments whenever the map changes (for publishers).
  uint64_t mapVersion() const { return map_version_; }

  // Loop closure (empty when loop_closure.enabled is false).
  const std::vector<Submap>& submaps() const { return submaps_; }
  const PoseGraph& poseGraph() const { return graph_; }
  const std::vector<LoopCandidate>& loopCandidates() const { return loop_log_; }
  size_t optimizations() const { return optimizations_; }
  size_t mapRebuilds() const { return rebuilds_; }
  // CPU seconds spent choosing and matching loop candidates (LoopDetector).
  double loopSearchSeconds() const { return loop_search_seconds_; }

 private:
  // The base's turn rate (rad/s) during the scan's sweep (0 for a scan with
  // no time_increment or no motion to go by).
  double sweepTurnRate(const Scan& scan, const Pose2D& predicted) const;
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
  uint64_t scan_count_ = 0;
  uint64_t map_version_ = 0;

  // Loop closure: start a submap at `base` (closing the current one first,
  // with loop detection and optimization); returns the possibly corrected
  // base pose of the scan that starts it.
  Pose2D startSubmap(const Pose2D& base, double stamp);
  bool detectLoops(size_t query, double stamp);
  // detectLoops, then, when it accepted a loop, the optimization that refuses
  // the new loop edges the graph disagrees with (LoopClosureOptions::
  // max_loop_chi2) and applyGraph(): true when the graph changed.
  bool closeLoops(size_t query, double stamp);
  void applyGraph();
  void rebuildMap();
  double staleness() const;
  std::vector<Submap> submaps_;
  PoseGraph graph_;
  std::vector<LoopCandidate> loop_log_;
  std::vector<Pose2D>
      grid_frame_base_;               // per trajectory entry: base pose in its submap's grid frame
  std::vector<size_t> entry_submap_;  // per trajectory entry: its submap
  double path_length_ = 0.0;
  size_t optimizations_ = 0, rebuilds_ = 0;
  double loop_search_seconds_ = 0.0;
  bool finished_ = false;  // finish() ran and no scan came since
};

}  // namespace fuzzy_slam
