#include "fuzzy_slam/io/rosbag_reader.h"

#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/LaserScan.h>
#include <tf2/buffer_core.h>
#include <tf2/exceptions.h>
#include <tf2_msgs/TFMessage.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <vector>

#include "fuzzy_slam/io/laser_scan_message.h"

namespace fuzzy_slam {
namespace io {

namespace {

double yawOf(const geometry_msgs::Quaternion& q) {
  return std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
}

Pose2D toPose(const geometry_msgs::Transform& t) {
  return Pose2D(t.translation.x, t.translation.y, yawOf(t.rotation));
}

std::string stripSlash(const std::string& f) {
  return !f.empty() && f[0] == '/' ? f.substr(1) : f;
}

struct StampedPose {
  double t;
  Pose2D pose;
};

}  // namespace

struct RosbagReader::Impl {
  std::string path;
  LogReaderOptions options;
  rosbag::Bag bag;
  std::unique_ptr<rosbag::View> scans;
  rosbag::View::iterator it;
  size_t message = 0;
  std::vector<StampedPose> odom;  // from the odometry topic, by time
  std::unique_ptr<tf2::BufferCore> tf;
  bool tf_odometry = false;  // odometry from /tf instead of the topic
  std::map<std::string, Pose2D> laser_in_base;

  std::string where(const std::string& what) const {
    return path + ":message " + std::to_string(message) + ": " + what;
  }

  std::optional<Pose2D> odomAt(double t) const {
    if (!odom.empty()) {
      auto hi = std::lower_bound(odom.begin(), odom.end(), t,
                                 [](const StampedPose& s, double v) { return s.t < v; });
      if (hi == odom.end() || (hi == odom.begin() && hi->t > t)) {
        // Outside the odometry's time span: do not extrapolate.
        return std::nullopt;
      }
      if (hi->t == t || hi == odom.begin()) return hi->pose;
      const auto lo = hi - 1;
      return interpolate(lo->pose, hi->pose, (t - lo->t) / (hi->t - lo->t));
    }
    if (tf_odometry) {
      try {
        return toPose(
            tf->lookupTransform(options.odom_frame, options.base_frame, ros::Time(t)).transform);
      } catch (const tf2::TransformException&) {
        return std::nullopt;
      }
    }
    return std::nullopt;
  }

  Pose2D laserPose(const std::string& frame, double t) {
    const std::string f = stripSlash(frame);
    if (f.empty() || f == options.base_frame) return Pose2D();
    auto found = laser_in_base.find(f);
    if (found != laser_in_base.end()) return found->second;
    Pose2D p;
    try {
      p = toPose(tf->lookupTransform(options.base_frame, f, ros::Time(0)).transform);
    } catch (const tf2::TransformException&) {
      // No transform to the laser in the bag: take the laser as the base.
    }
    laser_in_base[f] = p;  // mounts are rigid: look it up once
    return p;
  }
};

RosbagReader::RosbagReader(const std::string& path, const LogReaderOptions& options)
    : LogReader(path), impl_(new Impl) {
  Impl& m = *impl_;
  m.path = path;
  m.options = options;
  m.options.odom_frame = stripSlash(options.odom_frame);
  m.options.base_frame = stripSlash(options.base_frame);
  try {
    m.bag.open(path, rosbag::bagmode::Read);
    rosbag::View all(m.bag);
    std::string scan_topic = options.scan_topic;
    bool has_odom_topic = false;
    for (const rosbag::ConnectionInfo* c : all.getConnections()) {
      if (scan_topic.empty() && c->datatype == "sensor_msgs/LaserScan") scan_topic = c->topic;
      if (c->topic == options.odom_topic && c->datatype == "nav_msgs/Odometry")
        has_odom_topic = true;
    }
    if (scan_topic.empty())
      throw std::runtime_error(path + ": no sensor_msgs/LaserScan topic in the bag");

    const double span = (all.getEndTime() - all.getBeginTime()).toSec();
    m.tf = std::make_unique<tf2::BufferCore>(ros::Duration(std::max(10.0, span + 10.0)));
    rosbag::View tf_view(m.bag, rosbag::TopicQuery(std::vector<std::string>{"/tf", "/tf_static"}));
    for (const rosbag::MessageInstance& mi : tf_view) {
      auto msg = mi.instantiate<tf2_msgs::TFMessage>();
      if (!msg) continue;
      const bool is_static = mi.getTopic() == "/tf_static";
      for (auto t : msg->transforms) {
        t.header.frame_id = stripSlash(t.header.frame_id);
        t.child_frame_id = stripSlash(t.child_frame_id);
        m.tf->setTransform(t, "rosbag", is_static);
      }
    }
    if (has_odom_topic) {
      rosbag::View odom_view(m.bag, rosbag::TopicQuery(options.odom_topic));
      for (const rosbag::MessageInstance& mi : odom_view) {
        auto msg = mi.instantiate<nav_msgs::Odometry>();
        if (!msg) continue;
        const auto& p = msg->pose.pose;
        m.odom.push_back(
            {msg->header.stamp.toSec(), Pose2D(p.position.x, p.position.y, yawOf(p.orientation))});
      }
      std::stable_sort(m.odom.begin(), m.odom.end(),
                       [](const StampedPose& a, const StampedPose& b) { return a.t < b.t; });
    }
    if (m.odom.empty()) {
      std::string err;
      m.tf_odometry =
          m.tf->_frameExists(m.options.odom_frame) && m.tf->_frameExists(m.options.base_frame) &&
          m.tf->canTransform(m.options.odom_frame, m.options.base_frame, ros::Time(0), &err);
    }
    m.scans = std::make_unique<rosbag::View>(m.bag, rosbag::TopicQuery(scan_topic));
    m.it = m.scans->begin();
  } catch (const rosbag::BagException& e) {
    throw std::runtime_error(path + ": cannot read bag: " + e.what());
  }
}

RosbagReader::~RosbagReader() = default;

bool RosbagReader::hasOdometry() const {
  return !impl_->odom.empty() || impl_->tf_odometry;
}

bool RosbagReader::read(LogRecord& record) {
  Impl& m = *impl_;
  try {
    while (m.it != m.scans->end()) {
      const rosbag::MessageInstance& mi = *m.it;
      ++m.message;
      auto msg = mi.instantiate<sensor_msgs::LaserScan>();
      ++m.it;
      if (!msg) continue;
      // The nodelet's conversion and checks (laser_scan_message.h): a scan
      // it would reject comes back rejected, with the same reason.
      CheckedScan c = fromLaserScan(*msg);
      record.line = m.message;
      record.rejected = c.error;
      record.scan = std::move(c.scan);
      record.scan.stamp = msg->header.stamp.toSec();
      record.scan.sensor_pose = m.laserPose(msg->header.frame_id, record.scan.stamp);
      record.odom = m.odomAt(record.scan.stamp);
      if (geometry_source_.empty() && c.ok())
        geometry_source_ = "sensor_msgs/LaserScan on " + m.scans->getConnections()[0]->topic +
                           " (the message's angle_min, angle_increment, range limits)";
      return true;
    }
  } catch (const rosbag::BagException& e) {
    throw std::runtime_error(m.where(std::string("corrupt bag: ") + e.what()));
  } catch (const ros::Exception& e) {
    throw std::runtime_error(m.where(std::string("cannot decode message: ") + e.what()));
  }
  return false;
}

}  // namespace io
}  // namespace fuzzy_slam
