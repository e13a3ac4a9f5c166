// TfBridge: everything the nodelet asks of tf or tells it. Lookups of the
// odometry (odom -> base) at a scan's stamp and of the laser mount (base ->
// laser, cached: lasers do not move on the robot), and the broadcast of the
// SLAM correction map -> odom (map -> base without odometry), re-sent every
// transform_publish_period and stamped that far ahead, as slam_gmapping does,
// so that consumers never extrapolate past the last correction.
#pragma once

#include <tf2_ros/buffer.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>
#include <tf2_ros/transform_listener.h>

#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "fuzzy_slam/pose2d.h"
#include "fuzzy_slam/ros/msg_conversion.h"

namespace fuzzy_slam {
namespace ros_layer {

// Whether tf can give target <- source at `stamp` now, may later (its data has
// not reached the stamp yet, or the frames are not connected yet), or never
// (its data already goes past the stamp yet does not cover it: the stamp is
// older than what the buffer holds, so waiting cannot help).
enum class TfAvailability { Now, Later, Never };
TfAvailability tfAvailability(const tf2::BufferCore& buffer, const std::string& target,
                              const std::string& source, const ros::Time& stamp);

class TfBridge {
 public:
  struct Frames {
    std::string map, odom, base;  // odom empty: no odometry
  };

  TfBridge(const Frames& frames, double lookup_timeout, ros::NodeHandle& nh);

  bool hasOdometry() const { return !frames_.odom.empty(); }

  // odom -> base at `stamp`. nullopt with `error` set when tf cannot answer.
  std::optional<Pose2D> odomPose(const ros::Time& stamp, std::string& error);
  // base -> laser_frame (cached per frame after the first success).
  std::optional<LaserMount> laserMount(const std::string& laser_frame, const ros::Time& stamp,
                                       std::string& error);
  // Fixed laser mount from parameters: announced on /tf_static.
  void publishStaticLaserMount(const std::string& laser_frame, const Pose2D& base_to_laser);

  // New estimate of the base in the map at a scan, with the odometry pose of
  // the base at the same scan (nullopt without odometry).
  void setEstimate(const Pose2D& map_to_base, const std::optional<Pose2D>& odom_to_base);
  void clearEstimate();
  // An estimate is set (and broadcast by broadcast()).
  bool hasEstimate();
  // Broadcast the current correction stamped `now + ahead`; nothing before
  // the first estimate.
  void broadcast(const ros::Time& now, const ros::Duration& ahead);
  // Forget buffered transforms (time went backwards: a looping bag).
  void clearBuffer();

  tf2_ros::Buffer& buffer() { return buffer_; }

 private:
  Frames frames_;
  // Wait (wall time) until tf can answer, the timeout passed, or tf never
  // will (a stamp older than the buffer's data fails at once: waiting for it
  // would only make the next scans older still).
  void waitFor(const std::string& target, const std::string& source, const ros::Time& stamp);

  ros::WallDuration timeout_;
  tf2_ros::Buffer buffer_;
  tf2_ros::TransformListener listener_;
  tf2_ros::TransformBroadcaster broadcaster_;
  tf2_ros::StaticTransformBroadcaster static_broadcaster_;

  std::mutex mutex_;                  // guards the fields below (scan path vs. timer)
  std::optional<Pose2D> correction_;  // map -> odom (or map -> base)
  std::map<std::string, LaserMount> mounts_;
  ros::Time last_broadcast_;
};

}  // namespace ros_layer
}  // namespace fuzzy_slam
