// FuzzySlamNodelet: the ROS plumbing around fuzzy_slam::Mapper. It wires the
// pieces together and owns no algorithm: scans arrive on `scan` (from any
// driver, or from the HokuyoDriver thread that publishes there in driver
// mode), the SensorBridge and TfBridge turn them into a core Scan with its
// laser mount and odometry, the Mapper places them, and the results go out as
// tf, pose, trajectory, maps, services and diagnostics.
#pragma once

#include <diagnostic_updater/diagnostic_updater.h>
#include <geometry_msgs/Twist.h>
#include <nav_msgs/GetMap.h>
#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <sensor_msgs/LaserScan.h>
#include <std_srvs/Empty.h>
#include <std_srvs/SetBool.h>

#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "fuzzy_slam/LoadState.h"
#include "fuzzy_slam/SaveMap.h"
#include "fuzzy_slam/SaveState.h"
#include "fuzzy_slam/io/sensor_setup.h"
#include "fuzzy_slam/mapper.h"
#include "fuzzy_slam/ros/hokuyo_driver.h"
#include "fuzzy_slam/ros/ros_options.h"
#include "fuzzy_slam/ros/tf_bridge.h"

namespace fuzzy_slam {
namespace ros_layer {

class FuzzySlamNodelet : public nodelet::Nodelet {
 public:
  FuzzySlamNodelet() = default;
  ~FuzzySlamNodelet() override;

 private:
  // Throws (std::invalid_argument) on invalid parameters: the nodelet loader
  // reports the message and the nodelet is not loaded.
  void onInit() override;

  void scanCallback(const sensor_msgs::LaserScan::ConstPtr& msg);
  void cmdVelCallback(const geometry_msgs::Twist::ConstPtr& msg);
  void driverScan(const mrpt::obs::CObservation2DRangeScan& obs);
  void driverState(const HokuyoDriver::Status& status);

  // The scan path after conversion; returns false when the scan was skipped.
  bool processScan(Scan scan, const std::string& laser_frame, const ros::Time& stamp);
  // A scan ready for the mapper: its laser mount set, its odometry and the
  // command (cmd_vel model, zero when stale) at its arrival.
  struct Command {
    double v = 0.0, w = 0.0;
  };
  struct PendingScan {
    Scan scan;
    std::optional<Pose2D> odom;
    ros::Time stamp;
    Command cmd;
  };
  // Until the sensor is decided, scans wait for it.
  bool probeSensor(PendingScan scan);
  // A scan into the mapper, and the results out.
  bool mapScan(PendingScan scan);
  // True when the scan should be mapped; resets on a backwards time jump.
  bool checkTime(double stamp);
  // Mapping: the map and trajectory cleared. Localization: the saved map
  // kept, the pose unknown again (Mapper::startLocalization).
  void resetMapping(const std::string& why);
  // Localization: the state after a scan into the log and the diagnostics.
  void noteLocalization(const MapperResult& r);
  // The poses published on `trajectory`: the mapped trajectory, or the
  // localized path (caller holds mapper_mutex_).
  const std::vector<TrajectoryEntry>& path() const;
  // What the nodelet tracks of the mapper's run (published maps, tf, the
  // stamps checked): forgotten when the mapper is reset or replaced.
  void forgetRun();
  // Takes the state in `path` in place of the mapper (issue 21), going on
  // as io::startFromState decides (`start` or the global search). Returns the
  // message; throws io::StateFileError, leaving the mapper as it was.
  std::string loadState(const std::string& path, const std::optional<Pose2D>& start);

  void publishTransform(const ros::WallTimerEvent&);
  void publishMapsTimer(const ros::WallTimerEvent&);
  // How long an output (the map timer, a service) held the mapper lock, and
  // on what (ms): diagnostics "mapping" keeps the longest.
  struct LockHold {
    const char* by = "";
    double total_ms = 0.0, draw_ms = 0.0, copy_ms = 0.0, convert_ms = 0.0, publish_ms = 0.0;
    std::string text() const;
  };
  void noteHold(const LockHold& hold);
  // The mapper lock as a scan takes it (its wait measured), and an output's
  // pause between two holds until the scans waiting for it have had it.
  std::unique_lock<std::mutex> lockForScan();
  void letScansIn();
  // What a loop correction left stale drawn in parts of map_draw_part_size,
  // the lock released between them (with `refresh`: Mapper::markRefresh
  // first, what refreshMap draws).
  void drawStaleInParts(const char* by, bool refresh);
  // The maps, the path and the pose graph out (when changed, or all with
  // `force`): drawn in parts, copied under the lock, converted and published
  // outside it; with `drawn`, that map goes out instead of the live one
  // (~save_state: the map a load of the file draws). Takes the locks itself:
  // call it without mapper_mutex_.
  void publishMaps(bool force, const char* by, const FuzzyGrid* drawn = nullptr);
  // publishMaps on the output thread (outputLoop), soon: from the scan
  // callback and the map timer, which do not wait for it.
  void requestMaps(bool force, const char* by);
  void outputLoop();
  // The map refreshed (drawn whole where the graph puts it, in parts) and
  // copied for a service; `drew`: whether the refresh changed it.
  struct MapCopy {
    FuzzyGrid grid;
    OccupancyRule rule;
  };
  MapCopy refreshedCopy(const char* by, bool& drew);
  void publishPose(const MapperResult& r, const ros::Time& stamp);

  bool dynamicMap(nav_msgs::GetMap::Request& req, nav_msgs::GetMap::Response& res);
  bool saveMap(fuzzy_slam::SaveMap::Request& req, fuzzy_slam::SaveMap::Response& res);
  bool reset(std_srvs::Empty::Request& req, std_srvs::Empty::Response& res);
  bool saveStateService(fuzzy_slam::SaveState::Request& req, fuzzy_slam::SaveState::Response& res);
  bool loadStateService(fuzzy_slam::LoadState::Request& req, fuzzy_slam::LoadState::Response& res);
  bool pause(std_srvs::SetBool::Request& req, std_srvs::SetBool::Response& res);

  void diagnoseInput(diagnostic_updater::DiagnosticStatusWrapper& stat);
  void diagnoseMapping(diagnostic_updater::DiagnosticStatusWrapper& stat);
  void diagnoseDriver(diagnostic_updater::DiagnosticStatusWrapper& stat);
  void diagnoseQuality(diagnostic_updater::DiagnosticStatusWrapper& stat);
  // Localization mode: OK localized, WARN relocalizing, ERROR lost, with the reason.
  void diagnoseLocalization(diagnostic_updater::DiagnosticStatusWrapper& stat);
  // Scan stamps that stand still (issue 18 item 5): an ERROR, logged and on
  // /diagnostics, naming the cause and what to do; cleared by a stamp that
  // advances.
  void clockProblem(const std::string& why);

  RosOptions options_;
  std::unique_ptr<TfBridge> tf_;
  std::unique_ptr<HokuyoDriver> driver_;
  std::unique_ptr<diagnostic_updater::Updater> diagnostics_;
  // The updater is not thread-safe: every publication goes through
  // publishDiagnostics, which holds this.
  std::mutex diagnostics_mutex_;
  void publishDiagnostics();

  ros::Publisher scan_pub_, map_pub_, map_metadata_pub_, pose_pub_, path_pub_;
  ros::Publisher fuzzy_map_pub_, fuzzy_occupied_pub_, fuzzy_space_pub_;
  ros::Publisher graph_pub_;            // loop closure's pose graph (MarkerArray), when enabled
  std::optional<uint64_t> graph_sent_;  // SubmapGraph::version() last published
  size_t optimizations_seen_ = 0;
  ros::Subscriber scan_sub_, cmd_vel_sub_;
  ros::ServiceServer dynamic_map_srv_, save_map_srv_, reset_srv_, pause_srv_;
  ros::ServiceServer save_state_srv_, load_state_srv_;
  // The mapper came from a state file: the sensor probe keeps it (its
  // options are the state's).
  bool state_loaded_ = false;
  // mapper/mode localization as the parameters asked (a loaded state's
  // options carry the mode it was saved in), and the state last logged.
  bool localization_mode_ = false;
  LocalizationState localization_said_ = LocalizationState::Off;
  ros::WallTimer tf_timer_, map_timer_, diagnostics_timer_;
  // One output (publishMaps) at a time; the output thread and what it is
  // asked for (requestMaps).
  std::mutex output_mutex_;
  std::thread output_thread_;
  std::mutex output_wake_mutex_;
  std::condition_variable output_wake_;
  bool output_due_ = false, output_forced_ = false, output_stop_ = false;
  const char* output_by_ = "";
  // Scans waiting for the mapper lock, and how many took it (letScansIn).
  std::atomic<int> scans_waiting_{0};
  std::atomic<uint64_t> scans_locked_{0};
  uint32_t driver_seq_ = 0;  // the driver's scans, numbered as it publishes them

  // The mapper and everything derived from it; scans, services and the map
  // timer run on different threads.
  std::mutex mapper_mutex_;
  std::unique_ptr<Mapper> mapper_;
  std::optional<double> last_stamp_;
  uint64_t published_version_ = 0;
  bool map_dirty_ = true;  // publish even if the version did not change (after reset)
  bool map_published_ = false;
  ros::WallTime map_sent_at_;  // when `map` last went out
  // Map version each fuzzy layer was last published for (nullopt: not since
  // its last subscriber left).
  std::optional<uint64_t> fuzzy_sent_[3];

  // The sensor profile and no-return value, decided from the first scans
  // (io/sensor_setup.h); the scans that wait for it.
  std::vector<PendingScan> pending_;
  bool sensor_ready_ = false;
  io::SensorSetup sensor_setup_;
  SensorInputFilter sensor_filter_;

  std::atomic<bool> paused_{false};
  // The verdict last said in the log (lowered as it improves) and when: a
  // warning when it worsens.
  QualityVerdict quality_shown_ = QualityVerdict::Good;
  ros::WallTime quality_said_;

  std::mutex cmd_mutex_;
  geometry_msgs::Twist last_cmd_;
  ros::Time last_cmd_time_;

  // Counters for diagnostics (guarded by stats_mutex_).
  std::mutex stats_mutex_;
  struct Stats {
    size_t received = 0, rejected = 0, tf_skipped = 0, paused = 0, time_resets = 0;
    size_t registered = 0, failed = 0, consecutive_failures = 0;
    double last_processing_ms = 0.0, max_processing_ms = 0.0, total_processing_ms = 0.0;
    double last_score = 0.0;
    ros::WallTime last_scan_wall;
    size_t window_count = 0;
    ros::WallTime window_start;
    double rate_hz = 0.0;
    std::string last_problem;
    RangeFit sensor_fit;  // readings the sensor profile drops (a poor fit: wrong profile)
    size_t no_return_readings = 0;
    // Scans in a row whose stamp did not advance, and what that means.
    size_t stalled_stamps = 0;
    std::string clock_problem;
    // Scans in a row skipped for want of a transform (laser mount, odometry).
    size_t consecutive_tf_skipped = 0;
    // The mapper's self-check (tracking_quality.h): the last window, the
    // run's worst, and the scans placed by odometry alone.
    QualityReport quality, quality_worst;
    size_t dead_reckoned = 0;
    bool dead_reckoning = false;
    // Localization mode: the state and its reason after the last scan, the
    // times the global search placed the robot and where it last did, and
    // the bounds the last scan's global search computed.
    LocalizationState localization = LocalizationState::Off;
    std::string localization_reason;
    size_t relocalizations = 0;
    Pose2D relocalized_at;
    int global_search_bounds = 0;
    // Scans lost before the callback (header.seq gaps: the subscription queue
    // overflowed, or the publisher dropped them), and the last seq seen.
    size_t scans_lost = 0, scans_lost_reported = 0;
    std::optional<uint32_t> last_seq;
    // The mapper lock: a scan's longest wait for it, an output's longest hold.
    double scan_wait_max_ms = 0.0;
    // The longest scan callback (tf lookups, the wait, the mapping, the pose out).
    double callback_max_ms = 0.0;
    LockHold longest_hold;
  } stats_;
};

}  // namespace ros_layer
}  // namespace fuzzy_slam
