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
#include "fuzzy_slam/submap_graph.h"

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
  // the last scans get their loops too, and the map is drawn again where the
  // graph has moved the submaps. Returns whether the graph changed.
  bool finish();
  // With loop closure the live map is drawn again only when a submap moved
  // more than loop_closure.rebuild_shift, and at once only around the robot;
  // this draws the rest, and for any move left (before the map is saved).
  // Returns whether it drew.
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
  // Submaps, pose graph and loops (empty when loop_closure.enabled is false).
  const SubmapGraph& submapGraph() const { return graph_; }

 private:
  // The steps of addScan.
  // Why `scan` is not used (a message), or empty.
  std::string rejection(const Scan& scan) const;
  // The base's turn rate (rad/s) during the scan's sweep (0 for a scan with
  // no time_increment or no motion to go by).
  double sweepTurnRate(const Scan& scan, const Pose2D& predicted) const;
  // Register the scan's points against the reference from the prediction;
  // sets res's status, registration and message; returns the base pose.
  Pose2D registerScan(const Scan& scan, const std::vector<WeightedPoint>& points, bool measured,
                      uint64_t index, MapperResult& res);
  // Loop closure: extend the path and start a submap when one is due (which
  // may optimize the graph and move the map frame under the robot: `base`
  // and the mapper's poses are carried along). Returns whether one started.
  bool placeInGraph(Pose2D& base, const Pose2D& sensor, double stamp, const MapperResult& res);
  bool mapUpdateDue(const MapperResult& res, const Pose2D& base, bool new_submap) const;
  void integrate(const Scan& scan, const std::vector<WeightedPoint>& points,
                 const MapperResult& res);
  // The trajectory where the graph now puts it, and the map marked to be
  // drawn again when a submap moved more than rebuild_shift.
  void applyGraph();
  // Draw what is stale of the map around the laser at `laser` (what its
  // registration and integration read and write).
  void renderNear(const Pose2D& laser);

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
  SubmapGraph graph_;
  bool finished_ = false;  // finish() ran and no scan came since
};

}  // namespace fuzzy_slam
