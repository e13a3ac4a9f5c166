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
#include <cstring>
#include <map>
#include <stdexcept>
#include <vector>

#include "fuzzy_slam/io/bag_structure.h"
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

// Walks a serialized message and checks each array and string length against
// the bytes left before roscpp deserializes it: roscpp resizes a vector to the
// length in the data before it checks the data is there, so one corrupt
// length would allocate gigabytes.
class WireCheck {
 public:
  WireCheck(const std::vector<uint8_t>& bytes) : left_(bytes.size()) {}
  void skip(uint64_t n, const char* what) {
    if (n > left_)
      throw std::runtime_error(std::string(what) + " needs " + std::to_string(n) + " bytes, " +
                               std::to_string(left_) + " are left in the message");
    left_ -= n;
  }
  uint32_t count(const std::vector<uint8_t>& bytes, const char* what) {
    const size_t at = bytes.size() - left_;
    skip(4, what);
    uint32_t n;
    std::memcpy(&n, bytes.data() + at, 4);
    return n;
  }
  void header(const std::vector<uint8_t>& b) {
    skip(12, "header seq and stamp");
    skip(count(b, "header frame_id"), "header frame_id");
  }
  size_t left() const { return left_; }

 private:
  uint64_t left_;
};

void checkWire(const std::vector<uint8_t>& b, const sensor_msgs::LaserScan*) {
  WireCheck w(b);
  w.header(b);
  w.skip(7 * 4, "angle and range fields");
  w.skip(4ull * w.count(b, "ranges"), "ranges");
  w.skip(4ull * w.count(b, "intensities"), "intensities");
}

void checkWire(const std::vector<uint8_t>& b, const tf2_msgs::TFMessage*) {
  WireCheck w(b);
  const uint32_t n = w.count(b, "transforms");
  // Each transform takes at least 76 bytes (header, child frame, 7 doubles).
  if (uint64_t(n) * 76 > w.left())
    throw std::runtime_error(std::to_string(n) + " transforms cannot fit in " +
                             std::to_string(w.left()) + " bytes");
  for (uint32_t i = 0; i < n; ++i) {
    w.header(b);
    w.skip(w.count(b, "child_frame_id"), "child_frame_id");
    w.skip(7 * 8, "transform");
  }
}

void checkWire(const std::vector<uint8_t>& b, const nav_msgs::Odometry*) {
  WireCheck w(b);
  w.header(b);
  w.skip(w.count(b, "child_frame_id"), "child_frame_id");
  w.skip((7 + 36) * 8, "pose with covariance");
  w.skip((6 + 36) * 8, "twist with covariance");
}

// The message as T, or null when it is of another type (like
// MessageInstance::instantiate); throws when its bytes do not hold a T.
template <class T>
boost::shared_ptr<T> decode(const rosbag::MessageInstance& mi) {
  if (mi.getDataType() != ros::message_traits::DataType<T>::value() ||
      (mi.getMD5Sum() != "*" && mi.getMD5Sum() != ros::message_traits::MD5Sum<T>::value()))
    return nullptr;
  std::vector<uint8_t> bytes(mi.size());
  ros::serialization::OStream out(bytes.data(), static_cast<uint32_t>(bytes.size()));
  mi.write(out);
  checkWire(bytes, static_cast<const T*>(nullptr));
  auto msg = boost::make_shared<T>();
  ros::serialization::IStream in(bytes.data(), static_cast<uint32_t>(bytes.size()));
  ros::serialization::deserialize(in, *msg);
  return msg;
}

}  // namespace

struct RosbagReader::Impl {
  std::string path;
  LogReaderOptions options;
  rosbag::Bag bag;
  std::unique_ptr<rosbag::View> scans;
  rosbag::View::iterator it;
  std::string scan_topic;
  size_t message = 0;
  std::vector<StampedPose> odom;  // from the odometry topic, by time
  std::unique_ptr<tf2::BufferCore> tf;
  bool tf_odometry = false;  // odometry from /tf instead of the topic
  std::map<std::string, Pose2D> laser_in_base;

  std::string where(const std::string& what) const {
    return path + ":message " + std::to_string(message) + " of " + scan_topic + ": " + what;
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
    checkBagStructure(path);
    m.bag.open(path, rosbag::bagmode::Read);
    rosbag::View all(m.bag);
    std::string scan_topic = options.scan_topic;
    bool has_odom_topic = false;
    std::string topics;  // for the message when there is no scan topic
    for (const rosbag::ConnectionInfo* c : all.getConnections()) {
      topics += (topics.empty() ? "" : ", ") + c->topic + " (" + c->datatype + ")";
      if (scan_topic.empty() && c->datatype == "sensor_msgs/LaserScan") scan_topic = c->topic;
      if (c->topic == options.odom_topic && c->datatype == "nav_msgs/Odometry")
        has_odom_topic = true;
    }
    if (scan_topic.empty())
      throw std::runtime_error(path + ": no sensor_msgs/LaserScan topic in the bag (it has: " +
                               (topics.empty() ? "nothing" : topics) + ")");

    const double span = (all.getEndTime() - all.getBeginTime()).toSec();
    m.tf = std::make_unique<tf2::BufferCore>(ros::Duration(std::max(10.0, span + 10.0)));
    rosbag::View tf_view(m.bag, rosbag::TopicQuery(std::vector<std::string>{"/tf", "/tf_static"}));
    size_t tf_message = 0;
    for (const rosbag::MessageInstance& mi : tf_view) {
      ++tf_message;
      boost::shared_ptr<tf2_msgs::TFMessage> msg;
      try {
        msg = decode<tf2_msgs::TFMessage>(mi);
      } catch (const std::exception& e) {
        throw std::runtime_error(path + ":message " + std::to_string(tf_message) + " of " +
                                 mi.getTopic() + ": " + e.what());
      }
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
      size_t odom_message = 0;
      for (const rosbag::MessageInstance& mi : odom_view) {
        ++odom_message;
        boost::shared_ptr<nav_msgs::Odometry> msg;
        try {
          msg = decode<nav_msgs::Odometry>(mi);
        } catch (const std::exception& e) {
          throw std::runtime_error(path + ":message " + std::to_string(odom_message) + " of " +
                                   options.odom_topic + ": " + e.what());
        }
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
    m.scan_topic = scan_topic;
    m.scans = std::make_unique<rosbag::View>(m.bag, rosbag::TopicQuery(scan_topic));
    m.it = m.scans->begin();
  } catch (const rosbag::BagException& e) {
    throw std::runtime_error(path + ": cannot read bag: " + e.what());
  } catch (const std::exception& e) {
    // Ours name the file already; others (ros::Time ranges, roscpp
    // serialization) do not.
    if (std::string(e.what()).rfind(path + ":", 0) == 0) throw;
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
      auto msg = decode<sensor_msgs::LaserScan>(mi);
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
  } catch (const std::exception& e) {
    throw std::runtime_error(m.where(std::string("corrupt message: ") + e.what()));
  }
  return false;
}

}  // namespace io
}  // namespace fuzzy_slam
