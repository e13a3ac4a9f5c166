#include "fuzzy_slam/ros/fuzzy_slam_nodelet.h"

#include <mrpt/obs/CObservation2DRangeScan.h>
#include <pluginlib/class_list_macros.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <thread>

#include <unistd.h>

#include "fuzzy_slam/io/state_mapper.h"
#include "fuzzy_slam/ros/graph_markers.h"
#include "fuzzy_slam/ros/map_saver.h"
#include "fuzzy_slam/ros/msg_conversion.h"
#include "fuzzy_slam/ros/sensor_bridge.h"

namespace fuzzy_slam {
namespace ros_layer {

namespace {
// Throttle period of repeated warnings (s): a broken input at 40 Hz must not
// flood the log, but must stay visible.
constexpr double kWarnPeriod = 5.0;
// Scans in a row with one stamp before the clock counts as standing still (a
// repeated stamp now and then is a driver's glitch, skipped with a warning).
constexpr size_t kStalledScans = 5;
// What to do when time stands still under /use_sim_time (issue 18 item 5).
constexpr const char* kSimTimeFix =
    "/use_sim_time is true (left by a bag replay?) and no /clock advances it; in driver mode run "
    "`rosparam set /use_sim_time false` and restart fuzzy_slam";
double msSince(const ros::WallTime& t) {
  return (ros::WallTime::now() - t).toSec() * 1e3;
}
}  // namespace

FuzzySlamNodelet::~FuzzySlamNodelet() {
  // Stop the producer thread before the publishers and the mapper go away.
  if (driver_) driver_->stop();
  // The output thread ends (after the output it is in) before the mapper goes;
  // the timer that wakes it first (stop() waits for a callback under way).
  map_timer_.stop();
  {
    std::lock_guard<std::mutex> lock(output_wake_mutex_);
    output_stop_ = true;
  }
  output_wake_.notify_one();
  if (output_thread_.joinable()) output_thread_.join();
}

void FuzzySlamNodelet::onInit() {
  ros::NodeHandle& nh = getNodeHandle();
  ros::NodeHandle& pnh = getPrivateNodeHandle();
  ros::NodeHandle& mt_nh = getMTNodeHandle();
  ros::NodeHandle& mt_pnh = getMTPrivateNodeHandle();

  try {
    options_ = loadRosOptions(pnh);
  } catch (const std::exception& e) {
    NODELET_FATAL("fuzzy_slam: invalid parameters: %s", e.what());
    throw std::invalid_argument(std::string("fuzzy_slam: invalid parameters: ") + e.what());
  }
  // The mode asked for: a loaded state brings its own options (mode included).
  localization_mode_ = options_.mapper.mode == MapperMode::Localization;
  mapper_ = std::make_unique<Mapper>(options_.mapper);

  tf_ = std::make_unique<TfBridge>(
      TfBridge::Frames{options_.map_frame, options_.odom_frame, options_.base_frame},
      options_.tf_timeout, mt_nh);
  if (!options_.laser_pose_from_tf)
    tf_->publishStaticLaserMount(options_.laser_frame, options_.laser_pose);

  if (localization_mode_) {
    // Localization needs its map: no state, no start (never a mapping fallback).
    std::lock_guard<std::mutex> lock(mapper_mutex_);
    try {
      NODELET_INFO("fuzzy_slam: %s", loadState(options_.state_file, std::nullopt).c_str());
    } catch (const std::exception& e) {
      const std::string what =
          "fuzzy_slam: mapper/mode localization: ~state_file not loaded: " + std::string(e.what());
      NODELET_FATAL("%s", what.c_str());
      throw std::invalid_argument(what);
    }
  } else if (!options_.state_file.empty()) {
    // Continue the saved map when there is one; a file that is there but
    // cannot be read is an error (the map starts empty, the file is kept).
    std::lock_guard<std::mutex> lock(mapper_mutex_);
    if (access(options_.state_file.c_str(), F_OK) != 0) {
      NODELET_INFO("fuzzy_slam: no state file %s yet: a new map (~save_state writes it)",
                   options_.state_file.c_str());
    } else {
      try {
        NODELET_INFO("fuzzy_slam: %s", loadState(options_.state_file, std::nullopt).c_str());
      } catch (const std::exception& e) {
        NODELET_ERROR("fuzzy_slam: ~state_file not loaded, mapping from scratch: %s", e.what());
      }
    }
  }

  map_pub_ = nh.advertise<nav_msgs::OccupancyGrid>("map", 1, true);
  map_metadata_pub_ = nh.advertise<nav_msgs::MapMetaData>("map_metadata", 1, true);
  fuzzy_map_pub_ = nh.advertise<nav_msgs::OccupancyGrid>("fuzzy_map", 1, true);
  fuzzy_occupied_pub_ = nh.advertise<nav_msgs::OccupancyGrid>("fuzzy_occupied", 1, true);
  fuzzy_space_pub_ = nh.advertise<nav_msgs::OccupancyGrid>("fuzzy_space", 1, true);
  pose_pub_ = nh.advertise<geometry_msgs::PoseWithCovarianceStamped>("pose", 10);
  path_pub_ = nh.advertise<nav_msgs::Path>("trajectory", 1, true);
  if (options_.mapper.loop_closure.enabled)
    graph_pub_ = nh.advertise<visualization_msgs::MarkerArray>("pose_graph", 1, true);

  // Services and timers on the multi-threaded handles: they are answered
  // while a scan is being mapped (and then wait for the mapper lock).
  dynamic_map_srv_ = mt_nh.advertiseService("dynamic_map", &FuzzySlamNodelet::dynamicMap, this);
  save_map_srv_ = mt_pnh.advertiseService("save_map", &FuzzySlamNodelet::saveMap, this);
  reset_srv_ = mt_pnh.advertiseService("reset", &FuzzySlamNodelet::reset, this);
  pause_srv_ = mt_pnh.advertiseService("pause", &FuzzySlamNodelet::pause, this);
  save_state_srv_ =
      mt_pnh.advertiseService("save_state", &FuzzySlamNodelet::saveStateService, this);
  load_state_srv_ =
      mt_pnh.advertiseService("load_state", &FuzzySlamNodelet::loadStateService, this);

  // Wall-clock timers: a ros::Timer under /use_sim_time stalls after the clock
  // jumps back (a looping bag) until the clock reaches its old deadline again.
  tf_timer_ = mt_nh.createWallTimer(ros::WallDuration(options_.transform_publish_period),
                                    &FuzzySlamNodelet::publishTransform, this);
  output_thread_ = std::thread([this] { outputLoop(); });
  map_timer_ = mt_nh.createWallTimer(ros::WallDuration(options_.map_update_interval),
                                     &FuzzySlamNodelet::publishMapsTimer, this);

  diagnostics_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
  diagnostics_->setHardwareID(options_.input_mode == InputMode::Driver
                                  ? "hokuyo " + (options_.driver.ip_address.empty()
                                                     ? options_.driver.port
                                                     : options_.driver.ip_address)
                                  : "scan topic");
  diagnostics_->add("scan input", this, &FuzzySlamNodelet::diagnoseInput);
  diagnostics_->add("mapping", this, &FuzzySlamNodelet::diagnoseMapping);
  diagnostics_->add("tracking quality", this, &FuzzySlamNodelet::diagnoseQuality);
  if (localization_mode_)
    diagnostics_->add("localization", this, &FuzzySlamNodelet::diagnoseLocalization);
  if (options_.input_mode == InputMode::Driver)
    diagnostics_->add("hokuyo driver", this, &FuzzySlamNodelet::diagnoseDriver);
  // The ROS 1 updater publishes only when update() is called: once a second
  // from this timer, and at once when localization is lost or regained.
  diagnostics_timer_ = nh.createWallTimer(
      ros::WallDuration(1.0), [this](const ros::WallTimerEvent&) { publishDiagnostics(); });

  if (options_.mapper.motion_model == MotionModel::CmdVel)
    cmd_vel_sub_ = nh.subscribe("cmd_vel", 10, &FuzzySlamNodelet::cmdVelCallback, this);

  // Both modes map what arrives on `scan`: in driver mode the driver thread
  // publishes there, so the device is never blocked by mapping and the scans
  // are visible to every other consumer.
  scan_sub_ = nh.subscribe("scan", options_.scan_queue_size, &FuzzySlamNodelet::scanCallback, this);
  if (options_.input_mode == InputMode::Driver) {
    scan_pub_ = nh.advertise<sensor_msgs::LaserScan>("scan", 10);
    driver_ = std::make_unique<HokuyoDriver>(
        options_.driver, [this](const mrpt::obs::CObservation2DRangeScan& o) { driverScan(o); },
        [this](const HokuyoDriver::Status& s) { driverState(s); });
    driver_->start();
  }
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    stats_.window_start = ros::WallTime::now();
  }
  NODELET_INFO("fuzzy_slam: %s, %s mode, frames %s -> %s -> %s, motion model %s",
               localization_mode_ ? "localization" : "mapping",
               toString(options_.input_mode).c_str(), options_.map_frame.c_str(),
               options_.odom_frame.empty() ? "(no odometry)" : options_.odom_frame.c_str(),
               options_.base_frame.c_str(), toString(options_.mapper.motion_model).c_str());
}

// ----------------------------------------------------------------- input

void FuzzySlamNodelet::driverScan(const mrpt::obs::CObservation2DRangeScan& obs) {
  const ros::Time stamp = ros::Time::now();
  // Under /use_sim_time with no /clock, now() is 0: every scan would be stamped 0.
  if (stamp.isZero() && ros::Time::isSimTime())
    clockProblem(std::string("driver scans are stamped 0: ") + kSimTimeFix);
  CheckedScan c = fromMrptScan(obs, stamp.toSec(), options_.mapper.sensor.range_min);
  if (!c.ok()) {
    NODELET_WARN_THROTTLE(kWarnPeriod, "fuzzy_slam: driver scan dropped: %s", c.error.c_str());
    return;
  }
  sensor_msgs::LaserScan msg = toLaserScan(c.scan, options_.laser_frame, stamp);
  msg.header.seq = driver_seq_++;  // numbered: a scan lost on the way shows (scanCallback)
  scan_pub_.publish(msg);
}

void FuzzySlamNodelet::driverState(const HokuyoDriver::Status& s) {
  switch (s.state) {
    case HokuyoDriver::State::Connected:
      NODELET_INFO("fuzzy_slam: %s", s.message.c_str());
      break;
    case HokuyoDriver::State::Disconnected:
      // The map is kept; mapping resumes with the next scan after reconnecting.
      NODELET_WARN_THROTTLE(kWarnPeriod, "fuzzy_slam: laser lost: %s (map kept)",
                            s.message.c_str());
      break;
    default:
      NODELET_DEBUG("fuzzy_slam: driver %s: %s", toString(s.state).c_str(), s.message.c_str());
  }
}

void FuzzySlamNodelet::cmdVelCallback(const geometry_msgs::Twist::ConstPtr& msg) {
  if (!std::isfinite(msg->linear.x) || !std::isfinite(msg->angular.z)) {
    NODELET_WARN_THROTTLE(kWarnPeriod, "fuzzy_slam: cmd_vel with non-finite values ignored");
    return;
  }
  std::lock_guard<std::mutex> lock(cmd_mutex_);
  last_cmd_ = *msg;
  last_cmd_time_ = ros::Time::now();
}

void FuzzySlamNodelet::scanCallback(const sensor_msgs::LaserScan::ConstPtr& msg) {
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    // A publisher numbers its messages: a jump forward is scans lost on the
    // way (a seq that does not advance says nothing: a restart, or no numbers).
    const uint32_t seq = msg->header.seq;
    if (stats_.last_seq && seq > *stats_.last_seq + 1) {
      stats_.scans_lost += seq - *stats_.last_seq - 1;
      NODELET_WARN_THROTTLE(kWarnPeriod,
                            "fuzzy_slam: %u scans lost before mapping (header.seq %u after %u; "
                            "%zu so far): the scan queue (~scan_queue_size %d) overflowed, or the "
                            "publisher dropped them",
                            seq - *stats_.last_seq - 1, seq, *stats_.last_seq, stats_.scans_lost,
                            options_.scan_queue_size);
    }
    stats_.last_seq = seq;
    ++stats_.received;
    ++stats_.window_count;
    stats_.last_scan_wall = ros::WallTime::now();
  }
  CheckedScan c = fromLaserScan(*msg);
  if (!c.ok()) {
    NODELET_WARN_THROTTLE(kWarnPeriod, "fuzzy_slam: scan rejected (frame '%s', stamp %.3f): %s",
                          msg->header.frame_id.c_str(), msg->header.stamp.toSec(), c.error.c_str());
    std::lock_guard<std::mutex> lock(stats_mutex_);
    ++stats_.rejected;
    stats_.last_problem = c.error;
    return;
  }
  const ros::WallTime start = ros::WallTime::now();
  processScan(std::move(c.scan), msg->header.frame_id, msg->header.stamp);
  const double took = msSince(start);
  std::lock_guard<std::mutex> lock(stats_mutex_);
  stats_.callback_max_ms = std::max(stats_.callback_max_ms, took);
}

bool FuzzySlamNodelet::checkTime(double stamp) {
  if (last_stamp_ && stamp < *last_stamp_) {
    // A bag played with --loop, or a clock reset: the old map is of another
    // time line. Start over rather than mixing the two.
    NODELET_WARN(
        "fuzzy_slam: time went backwards by %.3f s (looping bag or clock reset): "
        "resetting map and trajectory",
        *last_stamp_ - stamp);
    resetMapping("time went backwards");
    tf_->clearBuffer();
    std::lock_guard<std::mutex> lock(stats_mutex_);
    ++stats_.time_resets;
    return true;
  }
  if (last_stamp_ && stamp == *last_stamp_) {
    size_t stalled;
    {
      std::lock_guard<std::mutex> lock(stats_mutex_);
      stalled = ++stats_.stalled_stamps;
    }
    if (stalled + 1 >= kStalledScans) {
      char what[96];
      std::snprintf(what, sizeof(what),
                    "scan stamps do not advance (%zu scans stamped %.3f): ", stalled + 1, stamp);
      clockProblem(what + std::string(ros::Time::isSimTime()
                                          ? kSimTimeFix
                                          : "the scan source's clock stands still"));
    } else {
      NODELET_WARN_THROTTLE(kWarnPeriod,
                            "fuzzy_slam: scan with the same stamp %.6f as the last one "
                            "skipped",
                            stamp);
    }
    return false;
  }
  std::lock_guard<std::mutex> lock(stats_mutex_);
  stats_.stalled_stamps = 0;
  stats_.clock_problem.clear();
  return true;
}

void FuzzySlamNodelet::clockProblem(const std::string& why) {
  NODELET_ERROR_THROTTLE(kWarnPeriod, "fuzzy_slam: %s", why.c_str());
  std::lock_guard<std::mutex> lock(stats_mutex_);
  stats_.clock_problem = why;
  stats_.last_problem = why;
}

bool FuzzySlamNodelet::processScan(Scan scan, const std::string& laser_frame,
                                   const ros::Time& stamp) {
  if (paused_) {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    ++stats_.paused;
    return false;
  }
  auto skip = [this](const std::string& why) {
    NODELET_WARN_THROTTLE(kWarnPeriod, "fuzzy_slam: scan skipped: %s", why.c_str());
    std::lock_guard<std::mutex> lock(stats_mutex_);
    ++stats_.tf_skipped;
    ++stats_.consecutive_tf_skipped;
    stats_.last_problem = why;
    return false;
  };

  std::string error;
  std::optional<LaserMount> mount = tf_->laserMount(laser_frame, stamp, error);
  if (!mount) return skip(error);
  if (mount->upside_down) scan = mirrored(scan);
  scan.sensor_pose = mount->pose;

  std::optional<Pose2D> odom;
  if (tf_->hasOdometry()) {
    odom = tf_->odomPose(stamp, error);
    if (!odom) return skip(error);
  }
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    stats_.consecutive_tf_skipped = 0;
  }

  const std::unique_lock<std::mutex> lock = lockForScan();
  if (!checkTime(scan.stamp)) return false;
  last_stamp_ = scan.stamp;
  // The command as the scan arrives (a scan that waits for the sensor keeps it).
  Command cmd;
  if (options_.mapper.motion_model == MotionModel::CmdVel) {
    std::lock_guard<std::mutex> cmd_lock(cmd_mutex_);
    const bool fresh = !last_cmd_time_.isZero() &&
                       (ros::Time::now() - last_cmd_time_).toSec() <= options_.cmd_vel_timeout;
    if (fresh) cmd = {last_cmd_.linear.x, last_cmd_.angular.z};
  }
  if (!sensor_ready_) return probeSensor({std::move(scan), odom, stamp, cmd});
  return mapScan({std::move(scan), odom, stamp, cmd});
}

bool FuzzySlamNodelet::probeSensor(PendingScan in) {
  // Caller holds mapper_mutex_. The first scans wait until they tell the
  // sensor (io/sensor_setup.h, as in the offline runner), then all are mapped.
  pending_.push_back(std::move(in));
  const double span = pending_.back().scan.stamp - pending_.front().scan.stamp;
  if (pending_.size() < io::kSensorProbeScans && span < io::kSensorProbeSeconds) {
    if (pending_.size() == 1)
      NODELET_INFO(
          "fuzzy_slam: holding the first scans (up to %zu or %.0f s) to identify the "
          "sensor; they are mapped after",
          io::kSensorProbeScans, io::kSensorProbeSeconds);
    return false;
  }
  std::vector<Scan> probe;
  for (const PendingScan& p : pending_) probe.push_back(p.scan);
  try {
    sensor_setup_ = io::setUpSensor(probe, options_.mapper_params);
    if (state_loaded_) {
      sensor_setup_.options = mapper_->options();  // the loaded map's (loadState said so)
    } else {
      mapper_ = std::make_unique<Mapper>(sensor_setup_.options);
    }
  } catch (const std::invalid_argument& e) {
    // The parameters were valid with the placeholder profile: keep it.
    NODELET_ERROR("fuzzy_slam: %s; mapping with sensor profile %s as configured", e.what(),
                  options_.mapper.sensor.name.c_str());
    sensor_setup_ = io::SensorSetup();
    sensor_setup_.options = options_.mapper;
  }
  sensor_filter_ = sensor_setup_.filter();
  sensor_ready_ = true;
  NODELET_INFO("fuzzy_slam: %s", sensor_setup_.profileText().c_str());
  NODELET_INFO("fuzzy_slam: %s", sensor_setup_.noReturnText().c_str());
  const std::string fit = sensor_setup_.fitWarning(sensor_setup_.probe_fit);
  if (!fit.empty()) NODELET_WARN("fuzzy_slam: first scans: %s", fit.c_str());
  std::vector<PendingScan> queued;
  queued.swap(pending_);
  bool placed = false;
  for (PendingScan& p : queued) placed = mapScan(std::move(p));
  return placed;
}

bool FuzzySlamNodelet::mapScan(PendingScan in) {
  // Caller holds mapper_mutex_.
  Scan& scan = in.scan;
  const std::optional<Pose2D>& odom = in.odom;
  const ros::Time& stamp = in.stamp;
  sensor_filter_.apply(scan);
  if (sensor_filter_.fit().poor())
    NODELET_WARN_THROTTLE(kWarnPeriod, "fuzzy_slam: %s",
                          sensor_setup_.fitWarning(sensor_filter_.fit()).c_str());
  {
    std::lock_guard<std::mutex> slock(stats_mutex_);
    stats_.sensor_fit = sensor_filter_.fit();
    stats_.no_return_readings = sensor_filter_.noReturnReadings();
  }
  if (options_.mapper.motion_model == MotionModel::CmdVel)
    mapper_->setCommandedVelocity(in.cmd.v, in.cmd.w);

  const MapperResult r = mapper_->addScan(scan, odom);
  // Placed by odometry alone while the tracking is failing: a pose all the same.
  // Localizing, a pose only while localized (none while the global search runs).
  const bool placed = (r.status == MapperResult::Status::Registered ||
                       r.status == MapperResult::Status::Initialized ||
                       r.status == MapperResult::Status::DeadReckoned) &&
                      (!localization_mode_ || r.localization == LocalizationState::Localized);
  if (localization_mode_) noteLocalization(r);
  // A warning when the verdict is worse than the one last said, at most every
  // kWarnPeriod: degraded then failing a second later is said twice.
  const QualityReport recent = mapper_->quality().recent();
  const ros::WallTime now = ros::WallTime::now();
  if (recent.verdict < quality_shown_) quality_shown_ = recent.verdict;
  if (recent.verdict > quality_shown_ &&
      (quality_said_.isZero() || (now - quality_said_).toSec() >= kWarnPeriod)) {
    NODELET_WARN("fuzzy_slam: tracking quality %s: %s%s", toString(recent.verdict).c_str(),
                 recent.reason.c_str(),
                 mapper_->deadReckoning() ? "; placing scans by odometry" : "");
    quality_shown_ = recent.verdict;
    quality_said_ = now;
  }
  {
    std::lock_guard<std::mutex> slock(stats_mutex_);
    stats_.quality = recent;
    stats_.quality_worst = mapper_->quality().worst();
    stats_.dead_reckoned = mapper_->scansDeadReckoned();
    stats_.dead_reckoning = mapper_->deadReckoning();
    stats_.last_processing_ms = r.processing_ms;
    stats_.max_processing_ms = std::max(stats_.max_processing_ms, r.processing_ms);
    stats_.total_processing_ms += r.processing_ms;
    if (placed) {
      ++stats_.registered;
      stats_.consecutive_failures = 0;
      stats_.last_score = r.registration.score;
    } else {
      ++stats_.failed;
      ++stats_.consecutive_failures;
      stats_.last_problem = r.message;
    }
  }
  if (!placed) {
    NODELET_WARN_THROTTLE(kWarnPeriod, "fuzzy_slam: scan at %.3f not placed: %s", scan.stamp,
                          r.message.c_str());
    return false;
  }
  tf_->setEstimate(r.base_pose, odom);
  publishPose(r, stamp);
  if (mapper_->submapGraph().optimizations() != optimizations_seen_) {
    // A loop was closed: map -> odom goes out now, and the corrected map too
    // unless one went out less than map_update_interval ago (the timer sends
    // it then: the rate of `map` stays bounded when loops close often).
    optimizations_seen_ = mapper_->submapGraph().optimizations();
    if ((ros::WallTime::now() - map_sent_at_).toSec() >= options_.map_update_interval)
      requestMaps(true, "after a loop closed");
    tf_->broadcast(ros::Time::now(), ros::Duration(options_.transform_publish_period));
  }
  if (!map_published_ && r.map_updated) requestMaps(true, "the first map");
  return true;
}

void FuzzySlamNodelet::resetMapping(const std::string& why) {
  // Caller holds mapper_mutex_. The sensor stays as decided.
  pending_.clear();
  if (localization_mode_) {
    // The saved map stays; the pose is unknown again.
    mapper_->startLocalization();
    forgetRun();
    NODELET_INFO("fuzzy_slam: localization restarted (%s): the map kept, relocalizing",
                 why.c_str());
    return;
  }
  mapper_->reset();
  forgetRun();
  NODELET_INFO("fuzzy_slam: map and trajectory cleared (%s)", why.c_str());
}

void FuzzySlamNodelet::noteLocalization(const MapperResult& r) {
  // Caller holds mapper_mutex_. Logs each change of state once.
  const LocalizationState now = r.localization;
  const std::string& reason = mapper_->localizationReason();
  if (r.relocalized) {
    NODELET_INFO("fuzzy_slam: relocalized at (%.3f, %.3f, %.1f deg): %s", r.base_pose.x,
                 r.base_pose.y, r.base_pose.theta * 180 / M_PI, reason.c_str());
  } else if (now != localization_said_ && localization_said_ == LocalizationState::Localized) {
    NODELET_WARN("fuzzy_slam: %s: %s%s", toString(now).c_str(), reason.c_str(),
                 tf_->hasEstimate() ? "; the last good transform stays on tf" : "");
  }
  // Lost or regained: on /diagnostics now, not at the next second (a
  // relocalization can take less than one).
  const bool changed =
      (now == LocalizationState::Localized) != (localization_said_ == LocalizationState::Localized);
  localization_said_ = now;
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    stats_.localization = now;
    stats_.localization_reason = reason;
    if (r.relocalized) {
      ++stats_.relocalizations;
      stats_.relocalized_at = r.base_pose;
    }
    stats_.global_search_bounds =
        now == LocalizationState::Localized && !r.relocalized ? 0 : r.registration.evaluations;
  }
  if (changed) publishDiagnostics();
}

const std::vector<TrajectoryEntry>& FuzzySlamNodelet::path() const {
  return mapper_->localizing() ? mapper_->localizedPath() : mapper_->trajectory();
}

std::string FuzzySlamNodelet::loadState(const std::string& path,
                                        const std::optional<Pose2D>& start) {
  // Caller holds mapper_mutex_. Decoded whole into a fresh mapper first.
  std::unique_ptr<Mapper> loaded = io::loadMapperState(path, &options_.mapper);
  // The mode is the parameters', whatever mode the state was saved in.
  io::startFromState(*loaded, localization_mode_ ? MapperMode::Localization : MapperMode::Mapping,
                     start);
  // The saved map was shaped by the state's options: they win over the parameters.
  for (const std::string& d : io::optionDifferences(loaded->options(), options_.mapper))
    NODELET_WARN("fuzzy_slam: %s: the state's option is used: %s", path.c_str(), d.c_str());
  options_.mapper = sensor_setup_.options = loaded->options();
  if (options_.mapper.loop_closure.enabled && !graph_pub_)
    graph_pub_ = getNodeHandle().advertise<visualization_msgs::MarkerArray>("pose_graph", 1, true);
  mapper_ = std::move(loaded);
  state_loaded_ = true;
  forgetRun();
  optimizations_seen_ = mapper_->submapGraph().optimizations();
  const std::string counts =
      "loaded " + path + ": " + std::to_string(mapper_->trajectory().size()) + " poses, " +
      std::to_string(mapper_->submapGraph().submaps().size()) + " submaps, " +
      std::to_string(mapper_->submapGraph().poseGraph().loopEdgeCount()) + " loop edges";
  if (localization_mode_)
    return counts + "; localizing in it, the pose unknown: the global search places the robot" +
           (start ? " (initial_pose not used)" : "");
  if (!start) return counts + "; mapping on once the global search places the next scans in it";
  char buf[160];
  std::snprintf(buf, sizeof(buf), "; the next scan registered from (%.3f, %.3f, %.1f deg)",
                start->x, start->y, start->theta * 180 / M_PI);
  return counts + buf;
}

void FuzzySlamNodelet::forgetRun() {
  // Caller holds mapper_mutex_.
  quality_shown_ = QualityVerdict::Good;
  localization_said_ = mapper_->localizationState();
  last_stamp_.reset();
  map_dirty_ = true;
  map_published_ = false;
  tf_->clearEstimate();
  graph_sent_.reset();
  optimizations_seen_ = 0;
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    stats_.consecutive_failures = 0;
    stats_.localization = mapper_->localizationState();
    stats_.localization_reason = mapper_->localizationReason();
  }
}

// ----------------------------------------------------------------- output

void FuzzySlamNodelet::publishPose(const MapperResult& r, const ros::Time& stamp) {
  pose_pub_.publish(
      toPoseWithCovariance(r.base_pose, r.registration.cov, options_.map_frame, stamp));
  if (path_pub_.getNumSubscribers() > 0)
    path_pub_.publish(toPath(path(), options_.map_frame, stamp));
}

void FuzzySlamNodelet::publishTransform(const ros::WallTimerEvent&) {
  const ros::Duration ahead(options_.transform_publish_period);
  tf_->broadcast(ros::Time::now(), ahead);
}

void FuzzySlamNodelet::publishMapsTimer(const ros::WallTimerEvent&) {
  requestMaps(false, "map timer");
}

void FuzzySlamNodelet::requestMaps(bool force, const char* by) {
  // The output runs on a thread of its own: the nodelet manager's worker
  // threads (two on a two-core machine) also run the scan callbacks, which
  // would wait while both ran outputs. Requests made meanwhile are one more.
  {
    std::lock_guard<std::mutex> lock(output_wake_mutex_);
    output_due_ = true;
    output_forced_ = output_forced_ || force;
    output_by_ = by;
  }
  output_wake_.notify_one();
}

void FuzzySlamNodelet::outputLoop() {
  std::unique_lock<std::mutex> lock(output_wake_mutex_);
  for (;;) {
    output_wake_.wait(lock, [this] { return output_due_ || output_stop_; });
    if (output_stop_) return;
    const bool force = output_forced_;
    const char* by = output_by_;
    output_due_ = output_forced_ = false;
    lock.unlock();
    publishMaps(force, by);
    lock.lock();
  }
}

std::string FuzzySlamNodelet::LockHold::text() const {
  char buf[200];
  std::snprintf(buf, sizeof(buf),
                "%s: %.1f ms (drawing %.1f, copying %.1f, converting %.1f, publishing %.1f)", by,
                total_ms, draw_ms, copy_ms, convert_ms, publish_ms);
  return buf;
}

void FuzzySlamNodelet::noteHold(const LockHold& hold) {
  std::lock_guard<std::mutex> lock(stats_mutex_);
  if (hold.total_ms > stats_.longest_hold.total_ms) stats_.longest_hold = hold;
}

std::unique_lock<std::mutex> FuzzySlamNodelet::lockForScan() {
  ++scans_waiting_;
  const ros::WallTime asked = ros::WallTime::now();
  std::unique_lock<std::mutex> lock(mapper_mutex_);
  --scans_waiting_;
  ++scans_locked_;
  const double waited = msSince(asked);
  std::lock_guard<std::mutex> slock(stats_mutex_);
  stats_.scan_wait_max_ms = std::max(stats_.scan_wait_max_ms, waited);
  return lock;
}

void FuzzySlamNodelet::letScansIn() {
  // A scan blocked on the mapper lock takes it before the output again.
  const uint64_t seen = scans_locked_;
  while (scans_waiting_ > 0 && scans_locked_ == seen)
    std::this_thread::sleep_for(std::chrono::microseconds(100));
}

void FuzzySlamNodelet::drawStaleInParts(const char* by, bool refresh) {
  // The mapper lock is held for one part at a time (map_draw_part_size), and
  // waiting scans go between the parts: each part is drawn whole under the
  // lock, so a scan never reads a half-drawn one.
  for (bool first = true;; first = false) {
    LockHold hold;
    hold.by = by;
    bool more;
    ros::WallTime t0;
    {
      std::lock_guard<std::mutex> lock(mapper_mutex_);
      t0 = ros::WallTime::now();  // holds are timed from the lock taken
      if (refresh && first) mapper_->markRefresh();
      const double tile = FuzzyGrid::kTileSize * mapper_->map().resolution();
      const int part_tiles =
          std::max(1, static_cast<int>(std::lround(options_.map_draw_part_size / tile)));
      more = mapper_->drawStalePart(part_tiles);
    }
    hold.total_ms = hold.draw_ms = msSince(t0);
    noteHold(hold);
    if (!more) return;
    letScansIn();
  }
}

void FuzzySlamNodelet::publishMaps(bool force, const char* by, const FuzzyGrid* drawn) {
  // One output at a time: what goes out goes out in order.
  std::lock_guard<std::mutex> output_lock(output_mutex_);
  // What goes out shows every submap where the graph puts it: the parts a
  // loop correction left away from the robot are drawn first (in parts), then
  // what goes out is copied under the lock and converted outside it. (Also
  // with `drawn`: the live map is then up to date with what went out.)
  drawStaleInParts(by, false);
  LockHold hold;
  hold.by = by;
  std::unique_lock<std::mutex> lock(mapper_mutex_);
  ros::WallTime t = ros::WallTime::now();
  const ros::Time stamp = ros::Time::now();
  const uint64_t version = mapper_->mapVersion();
  const bool changed = force || map_dirty_ || version != published_version_;
  // The fuzzy layers cost as much again each: only for someone listening,
  // and also when that someone arrived after the map stopped changing.
  ros::Publisher* layer_pubs[3] = {&fuzzy_map_pub_, &fuzzy_occupied_pub_, &fuzzy_space_pub_};
  const Layer layers[3] = {Layer::Combined, Layer::Occupied, Layer::Space};
  bool layer_due[3] = {false, false, false};
  for (int k = 0; k < 3; ++k) {
    if (layer_pubs[k]->getNumSubscribers() == 0) {
      fuzzy_sent_[k].reset();  // a later subscriber gets a fresh copy
      continue;
    }
    layer_due[k] = changed || fuzzy_sent_[k] != version;
    if (layer_due[k]) fuzzy_sent_[k] = version;
  }
  std::optional<FuzzyGrid> grid;
  if (changed || layer_due[0] || layer_due[1] || layer_due[2])
    grid = drawn ? drawn->copy() : mapper_->map().copy();
  const OccupancyRule rule = mapper_->options().occupancy;
  hold.copy_ms = msSince(t);
  t = ros::WallTime::now();
  std::optional<nav_msgs::Path> path_msg;
  if (changed && path_pub_.getNumSubscribers() > 0)
    path_msg = toPath(path(), options_.map_frame, stamp);
  std::optional<visualization_msgs::MarkerArray> markers;
  if (graph_pub_) {
    const uint64_t graph_version = mapper_->submapGraph().version();
    if (force || graph_version != graph_sent_) {
      markers = toGraphMarkers(*mapper_, options_.map_frame, stamp);
      graph_sent_ = graph_version;
    }
  }
  if (changed) map_sent_at_ = ros::WallTime::now();
  published_version_ = version;
  map_dirty_ = false;
  map_published_ = !mapper_->map().empty();
  hold.convert_ms = msSince(t);
  lock.unlock();
  hold.total_ms = hold.copy_ms + hold.convert_ms;
  noteHold(hold);

  // Outside the lock: one version of the map, the one copied.
  if (changed) {
    // At most map_max_cells cells: a large map goes out coarser.
    const int step = io::occupancyStep(*grid, static_cast<size_t>(options_.map_max_cells));
    const nav_msgs::OccupancyGrid map =
        toOccupancyGrid(io::occupancyFrom(*grid, rule, step), options_.map_frame, stamp);
    map_pub_.publish(map);
    map_metadata_pub_.publish(map.info);
  }
  if (path_msg) path_pub_.publish(*path_msg);
  for (int k = 0; k < 3; ++k)
    if (layer_due[k])
      layer_pubs[k]->publish(toFuzzyLayerGrid(*grid, layers[k], options_.map_frame, stamp));
  if (markers) graph_pub_.publish(*markers);
}

// ----------------------------------------------------------------- services

FuzzySlamNodelet::MapCopy FuzzySlamNodelet::refreshedCopy(const char* by, bool& drew) {
  const uint64_t before = [this] {
    std::lock_guard<std::mutex> lock(mapper_mutex_);
    return mapper_->mapVersion();
  }();
  drawStaleInParts(by, true);  // the whole map where the graph puts it
  LockHold hold;
  hold.by = by;
  std::lock_guard<std::mutex> lock(mapper_mutex_);
  const ros::WallTime t0 = ros::WallTime::now();
  MapCopy c{mapper_->map().copy(), mapper_->options().occupancy};
  drew = mapper_->mapVersion() != before;
  hold.total_ms = hold.copy_ms = msSince(t0);
  noteHold(hold);
  return c;
}

bool FuzzySlamNodelet::dynamicMap(nav_msgs::GetMap::Request&, nav_msgs::GetMap::Response& res) {
  bool drew = false;
  const MapCopy c = refreshedCopy("dynamic_map", drew);
  // At full resolution, converted outside the mapper lock.
  res.map =
      toOccupancyGrid(io::occupancyFrom(c.grid, c.rule), options_.map_frame, ros::Time::now());
  return true;
}

bool FuzzySlamNodelet::saveMap(fuzzy_slam::SaveMap::Request& req,
                               fuzzy_slam::SaveMap::Response& res) {
  const std::string prefix = req.path.empty() ? options_.map_file_prefix : req.path;
  try {
    bool drew = false;
    const MapCopy c = refreshedCopy("save_map", drew);
    if (drew) publishMaps(true, "save_map");  // saved and published: the latest corrections
    res.files = saveMapFiles(c.grid, c.rule, prefix);  // outside the mapper lock
    res.success = true;
    res.message = "wrote " + std::to_string(res.files.size()) + " files with prefix " + prefix;
    NODELET_INFO("fuzzy_slam: %s", res.message.c_str());
  } catch (const std::exception& e) {
    // Errors go back to the caller; the service call itself succeeds.
    res.success = false;
    res.message = e.what();
    NODELET_WARN("fuzzy_slam: save_map failed: %s", e.what());
  }
  return true;
}

bool FuzzySlamNodelet::saveStateService(fuzzy_slam::SaveState::Request& req,
                                        fuzzy_slam::SaveState::Response& res) {
  const std::string path = req.path.empty() ? options_.state_file : req.path;
  try {
    if (path.empty()) throw std::invalid_argument("no path given and ~state_file is not set");
    io::StateFile state;
    state.path = path;
    {
      // The whole state at one moment: the sections copied under the lock,
      // the live mapper left as it is (not settled: the sections load alike
      // either way).
      LockHold hold;
      hold.by = "save_state";
      std::lock_guard<std::mutex> lock(mapper_mutex_);
      const ros::WallTime t0 = ros::WallTime::now();
      state.sections = io::mapperSections(*mapper_);
      res.message = "saved " + std::to_string(mapper_->trajectory().size()) + " poses, " +
                    std::to_string(mapper_->submapGraph().submaps().size()) + " submaps to " + path;
      hold.total_ms = hold.copy_ms = msSince(t0);
      noteHold(hold);
    }
    io::writeStateFile(path, state.sections);
    // Outside the lock: the map a load of the file draws (drawn whole from
    // the kept scans, by the load itself), published as the saved map.
    // Only its map is kept (the rest freed before the map is converted).
    const FuzzyGrid drawn = io::mapperFromState(state, &options_.mapper)->map().copy();
    state.sections.clear();
    publishMaps(true, "save_state", &drawn);
    res.success = true;
    NODELET_INFO("fuzzy_slam: %s", res.message.c_str());
  } catch (const std::exception& e) {
    res.success = false;
    res.message = e.what();
    NODELET_WARN("fuzzy_slam: save_state failed: %s", e.what());
  }
  return true;
}

bool FuzzySlamNodelet::loadStateService(fuzzy_slam::LoadState::Request& req,
                                        fuzzy_slam::LoadState::Response& res) {
  const std::string path = req.path.empty() ? options_.state_file : req.path;
  try {
    if (path.empty()) throw std::invalid_argument("no path given and ~state_file is not set");
    std::optional<Pose2D> start;
    if (req.use_initial_pose)
      start = Pose2D(req.initial_pose.x, req.initial_pose.y, req.initial_pose.theta);
    {
      std::lock_guard<std::mutex> lock(mapper_mutex_);
      res.message = loadState(path, start);
    }
    res.success = true;
    publishMaps(true, "load_state");
    NODELET_INFO("fuzzy_slam: %s", res.message.c_str());
  } catch (const std::exception& e) {
    res.success = false;
    res.message = e.what();
    NODELET_WARN("fuzzy_slam: load_state failed (the map is as it was): %s", e.what());
  }
  return true;
}

bool FuzzySlamNodelet::reset(std_srvs::Empty::Request&, std_srvs::Empty::Response&) {
  {
    std::lock_guard<std::mutex> lock(mapper_mutex_);
    resetMapping("reset service");
  }
  publishMaps(true, "reset");
  return true;
}

bool FuzzySlamNodelet::pause(std_srvs::SetBool::Request& req, std_srvs::SetBool::Response& res) {
  // Taking the mapper lock makes the answer exact: once paused is returned,
  // no scan is in flight and none will change the map.
  std::lock_guard<std::mutex> lock(mapper_mutex_);
  const bool was = paused_.exchange(req.data);
  res.success = true;
  res.message =
      std::string(req.data ? "paused" : "running") + (was == req.data ? " (no change)" : "");
  NODELET_INFO("fuzzy_slam: mapping %s", res.message.c_str());
  return true;
}

// ----------------------------------------------------------------- diagnostics

void FuzzySlamNodelet::publishDiagnostics() {
  // force_update: update() paces itself on ros::Time, which stalls after a
  // jump back of simulated time.
  std::lock_guard<std::mutex> lock(diagnostics_mutex_);
  diagnostics_->force_update();
}

void FuzzySlamNodelet::diagnoseInput(diagnostic_updater::DiagnosticStatusWrapper& stat) {
  std::lock_guard<std::mutex> lock(stats_mutex_);
  const ros::WallTime now = ros::WallTime::now();
  const double window = (now - stats_.window_start).toSec();
  if (window > 0.5) {
    stats_.rate_hz = stats_.window_count / window;
    stats_.window_count = 0;
    stats_.window_start = now;
  }
  const double silent =
      stats_.last_scan_wall.isZero() ? -1.0 : (now - stats_.last_scan_wall).toSec();
  if (!stats_.clock_problem.empty())
    stat.summary(diagnostic_msgs::DiagnosticStatus::ERROR, stats_.clock_problem);
  else if (stats_.received == 0)
    stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, "no scan received yet");
  else if (silent > 2.0)
    stat.summaryf(diagnostic_msgs::DiagnosticStatus::WARN, "no scan for %.1f s", silent);
  else if (stats_.scans_lost > stats_.scans_lost_reported)
    stat.summaryf(diagnostic_msgs::DiagnosticStatus::WARN,
                  "%zu scans lost before mapping since the last report (header.seq gaps, %zu in "
                  "all): the scan queue overflowed",
                  stats_.scans_lost - stats_.scans_lost_reported, stats_.scans_lost);
  else if (stats_.consecutive_tf_skipped > 0)
    // Every scan since the last good one lacked a transform (laser mount, odometry).
    stat.summaryf(diagnostic_msgs::DiagnosticStatus::WARN, "scans skipped: %s",
                  stats_.last_problem.c_str());
  else if (stats_.rejected + stats_.tf_skipped > 0 && !stats_.last_problem.empty())
    stat.summaryf(diagnostic_msgs::DiagnosticStatus::OK, "%.1f Hz (last problem: %s)",
                  stats_.rate_hz, stats_.last_problem.c_str());
  else
    stat.summaryf(diagnostic_msgs::DiagnosticStatus::OK, "%.1f Hz", stats_.rate_hz);
  stat.add("scan rate (Hz)", stats_.rate_hz);
  stat.add("scans received", stats_.received);
  stat.add("scans rejected (malformed)", stats_.rejected);
  stat.add("scans skipped (tf)", stats_.tf_skipped);
  stat.add("scans ignored while paused", stats_.paused);
  stat.add("consecutive scans skipped (tf)", stats_.consecutive_tf_skipped);
  stat.add("time resets", stats_.time_resets);
  stat.add("scans with a stamp that did not advance", stats_.stalled_stamps);
  stat.add("scans lost (header.seq gaps)", stats_.scans_lost);
  stats_.scans_lost_reported = stats_.scans_lost;
  stat.add("clock problem", stats_.clock_problem);
  stat.add("last problem", stats_.last_problem);
}

void FuzzySlamNodelet::diagnoseMapping(diagnostic_updater::DiagnosticStatusWrapper& stat) {
  std::lock_guard<std::mutex> lock(stats_mutex_);
  const size_t processed = stats_.registered + stats_.failed;
  // Lost from the count at which the mapper gives up on the map and writes a
  // scan at its prediction; when it never does (0), from the default count.
  const size_t lost_after = options_.mapper.max_consecutive_failures > 0
                                ? options_.mapper.max_consecutive_failures
                                : MapperOptions().max_consecutive_failures;
  if (paused_)
    stat.summary(diagnostic_msgs::DiagnosticStatus::OK, "paused");
  else if (localization_mode_)
    // Scans not placed there are the `localization` task's to report (lost,
    // relocalizing), bad registrations `tracking quality`'s: said once each.
    stat.summary(diagnostic_msgs::DiagnosticStatus::OK,
                 "map frozen: localizing (the state on the localization task)");
  else if (stats_.consecutive_failures >= lost_after)
    // The estimate no longer meets the map (a long gap, a kidnapped robot).
    stat.summaryf(diagnostic_msgs::DiagnosticStatus::WARN,
                  "lost: the last %zu scans were not placed", stats_.consecutive_failures);
  else if (processed > 0 && stats_.failed * 2 > processed)
    stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, "most scans fail to register");
  else
    stat.summary(diagnostic_msgs::DiagnosticStatus::OK, "mapping");
  stat.add("scans placed", stats_.registered);
  stat.add("scans not placed", stats_.failed);
  stat.add("consecutive scans not placed", stats_.consecutive_failures);
  stat.add("processing time last (ms)", stats_.last_processing_ms);
  stat.add("processing time max (ms)", stats_.max_processing_ms);
  stat.add("longest scan callback (ms)", stats_.callback_max_ms);
  stat.add("processing time mean (ms)",
           processed ? stats_.total_processing_ms / static_cast<double>(processed) : 0.0);
  stat.add("registration score", stats_.last_score);
  stat.add("longest wait of a scan for the mapper (ms)", stats_.scan_wait_max_ms);
  stat.add("longest hold of the mapper by an output (ms)", stats_.longest_hold.total_ms);
  stat.add("longest hold of the mapper by an output", stats_.longest_hold.text());
  stat.add("paused", paused_ ? "true" : "false");
}

void FuzzySlamNodelet::diagnoseQuality(diagnostic_updater::DiagnosticStatusWrapper& stat) {
  std::lock_guard<std::mutex> lock(stats_mutex_);
  const QualityReport& q = stats_.quality;
  const unsigned char level =
      q.verdict == QualityVerdict::Good       ? diagnostic_msgs::DiagnosticStatus::OK
      : q.verdict == QualityVerdict::Degraded ? diagnostic_msgs::DiagnosticStatus::WARN
                                              : diagnostic_msgs::DiagnosticStatus::ERROR;
  stat.summary(level, toString(q.verdict) + ": " + q.reason +
                          (stats_.dead_reckoning ? "; placing scans by odometry" : ""));
  const QualityFigures& f = q.figures;
  stat.add("verdict", toString(q.verdict));
  stat.add("registrations judged", f.registrations);
  stat.add("failed share", f.failedShare());
  stat.add("weak share", f.weakShare());
  stat.add("implausible share", f.implausibleShare());
  stat.add("refused", f.refused);
  stat.add("reacquired after a gap", f.reacquired);
  stat.add("placing scans by odometry", stats_.dead_reckoning ? "true" : "false");
  stat.add("scans placed by odometry alone", stats_.dead_reckoned);
  stat.add("worst verdict of the run", toString(stats_.quality_worst.verdict));
  stat.add("worst window", stats_.quality_worst.reason);
}

void FuzzySlamNodelet::diagnoseLocalization(diagnostic_updater::DiagnosticStatusWrapper& stat) {
  std::lock_guard<std::mutex> lock(stats_mutex_);
  const unsigned char level = stats_.localization == LocalizationState::Localized
                                  ? diagnostic_msgs::DiagnosticStatus::OK
                              : stats_.localization == LocalizationState::Relocalizing
                                  ? diagnostic_msgs::DiagnosticStatus::WARN
                                  : diagnostic_msgs::DiagnosticStatus::ERROR;
  const bool stale = stats_.localization != LocalizationState::Localized && tf_->hasEstimate();
  stat.summary(level, toString(stats_.localization) + ": " + stats_.localization_reason +
                          (stale ? " (the last good transform stays on tf)" : ""));
  stat.add("state", toString(stats_.localization));
  stat.add("reason", stats_.localization_reason);
  stat.add("relocalizations", stats_.relocalizations);
  stat.add("last relocalized x (m)", stats_.relocalized_at.x);
  stat.add("last relocalized y (m)", stats_.relocalized_at.y);
  stat.add("last relocalized yaw (rad)", stats_.relocalized_at.theta);
  stat.add("global search bounds last scan", stats_.global_search_bounds);
  stat.add("transform", stats_.localization == LocalizationState::Localized ? "current"
                        : stale ? "last good (not updated)"
                                : "none yet");
}

void FuzzySlamNodelet::diagnoseDriver(diagnostic_updater::DiagnosticStatusWrapper& stat) {
  const HokuyoDriver::Status s = driver_->status();
  const unsigned char level =
      s.state == HokuyoDriver::State::Connected    ? diagnostic_msgs::DiagnosticStatus::OK
      : s.state == HokuyoDriver::State::Connecting ? diagnostic_msgs::DiagnosticStatus::WARN
                                                   : diagnostic_msgs::DiagnosticStatus::ERROR;
  stat.summary(level, toString(s.state) + ": " + s.message);
  stat.add("device", driver_->deviceName());
  stat.add("state", toString(s.state));
  stat.add("connections", s.connections);
  stat.add("failures", s.failures);
  stat.add("scans", s.scans);
  stat.add("next attempt in (s)", s.next_attempt_delay);
}

}  // namespace ros_layer
}  // namespace fuzzy_slam

PLUGINLIB_EXPORT_CLASS(fuzzy_slam::ros_layer::FuzzySlamNodelet, nodelet::Nodelet)
