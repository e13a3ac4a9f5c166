#include "fuzzy_slam/ros/tf_bridge.h"

#include <tf2/exceptions.h>

#include "fuzzy_slam/ros/msg_conversion.h"

namespace fuzzy_slam {
namespace ros_layer {

TfAvailability tfAvailability(const tf2::BufferCore& buffer, const std::string& target,
                              const std::string& source, const ros::Time& stamp) {
  if (buffer.canTransform(target, source, stamp)) return TfAvailability::Now;
  try {
    // The newest time the whole chain covers (time 0: the latest common time).
    const ros::Time newest = buffer.lookupTransform(target, source, ros::Time(0)).header.stamp;
    // Static chains (stamp 0) answer any time; past data never comes back.
    if (!newest.isZero() && newest > stamp) return TfAvailability::Never;
  } catch (const tf2::TransformException&) {
    // Not connected (yet): a frame may still appear.
  }
  return TfAvailability::Later;
}

TfBridge::TfBridge(const Frames& frames, double lookup_timeout, ros::NodeHandle& nh)
    : frames_(frames),
      timeout_(lookup_timeout),
      buffer_(ros::Duration(30.0)),
      listener_(buffer_, nh, true) {}

void TfBridge::waitFor(const std::string& target, const std::string& source,
                       const ros::Time& stamp) {
  // Waits in wall time: tf2's own timeout runs on ros::Time, which under a bag
  // played at 25x leaves the listener thread 1/25 of the intended time.
  const ros::WallTime deadline = ros::WallTime::now() + timeout_;
  while (tfAvailability(buffer_, target, source, stamp) == TfAvailability::Later &&
         ros::WallTime::now() < deadline && ros::ok())
    ros::WallDuration(0.002).sleep();
}

std::optional<Pose2D> TfBridge::odomPose(const ros::Time& stamp, std::string& error) {
  if (!hasOdometry()) return std::nullopt;
  try {
    waitFor(frames_.odom, frames_.base, stamp);
    const auto t = buffer_.lookupTransform(frames_.odom, frames_.base, stamp);
    return fromTransformMsg(t.transform);
  } catch (const tf2::TransformException& e) {
    error = "no odometry " + frames_.odom + " -> " + frames_.base + ": " + e.what();
    return std::nullopt;
  }
}

std::optional<LaserMount> TfBridge::laserMount(const std::string& laser_frame,
                                               const ros::Time& stamp, std::string& error) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = mounts_.find(laser_frame);
    if (it != mounts_.end()) return it->second;
  }
  if (laser_frame.empty()) {
    error = "the scan has an empty frame_id";
    return std::nullopt;
  }
  geometry_msgs::TransformStamped t;
  try {
    waitFor(frames_.base, laser_frame, stamp);
    t = buffer_.lookupTransform(frames_.base, laser_frame, stamp);
  } catch (const tf2::TransformException& e) {
    error = "no laser pose " + frames_.base + " -> " + laser_frame + ": " + e.what();
    return std::nullopt;
  }
  const LaserMount m = laserMountFrom(t.transform);
  std::lock_guard<std::mutex> lock(mutex_);
  mounts_[laser_frame] = m;
  return m;
}

void TfBridge::publishStaticLaserMount(const std::string& laser_frame,
                                       const Pose2D& base_to_laser) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    mounts_[laser_frame] = LaserMount{base_to_laser, false};
  }
  static_broadcaster_.sendTransform(
      toTransformStamped(base_to_laser, frames_.base, laser_frame, ros::Time::now()));
}

void TfBridge::setEstimate(const Pose2D& map_to_base, const std::optional<Pose2D>& odom_to_base) {
  std::lock_guard<std::mutex> lock(mutex_);
  correction_ = odom_to_base ? map_to_base.compose(odom_to_base->inverse()) : map_to_base;
}

bool TfBridge::hasEstimate() {
  std::lock_guard<std::mutex> lock(mutex_);
  return correction_.has_value();
}

void TfBridge::clearEstimate() {
  std::lock_guard<std::mutex> lock(mutex_);
  correction_.reset();
}

void TfBridge::broadcast(const ros::Time& now, const ros::Duration& ahead) {
  std::optional<Pose2D> c;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    c = correction_;
  }
  if (!c) return;
  // Under simulated time the timer can fire again before the clock moved
  // (a bag played fast): tf2 drops a repeated stamp with a warning each time.
  const ros::Time stamp = now + ahead;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    // A stamp far behind the last one is the clock jumping back: go on from there.
    if (stamp <= last_broadcast_ && (last_broadcast_ - stamp).toSec() < 1.0) return;
    last_broadcast_ = stamp;
  }
  const std::string& child = hasOdometry() ? frames_.odom : frames_.base;
  broadcaster_.sendTransform(toTransformStamped(*c, frames_.map, child, stamp));
}

void TfBridge::clearBuffer() {
  // Cached laser mounts stay: a looping bag replays the same robot.
  buffer_.clear();
  std::lock_guard<std::mutex> lock(mutex_);
  last_broadcast_ = ros::Time();
}

}  // namespace ros_layer
}  // namespace fuzzy_slam
