// log_to_rosbag: turns a recorded laser log (CARMEN, URG-04LX .dat, MRPT
// rawlog: whatever io::openLog reads) into a ROS bag that the nodelet maps
// as if it came from a robot:
//   /scan       sensor_msgs/LaserScan in the laser frame, stamped with the log time
//   /tf         odom -> base_link at every scan stamp (when the log has odometry)
//   /tf_static  base_link -> laser (the log's laser mount), latched
//
//   log_to_rosbag INPUT OUTPUT.bag [--max-scans N] [--laser-frame F]
//                 [--odom-frame F] [--base-frame F] [--scan-topic T]
//
// Exit codes: 0 done, 1 bad input log (the message names file and line),
// 2 usage error or output not writable.
#include <geometry_msgs/TransformStamped.h>
#include <rosbag/bag.h>
#include <sensor_msgs/LaserScan.h>
#include <tf2_msgs/TFMessage.h>

#include <boost/make_shared.hpp>

#include <cmath>
#include <cstdlib>
#include <iostream>
#include <stdexcept>
#include <string>

#include "fuzzy_slam/io/log_reader.h"
#include "fuzzy_slam/ros/msg_conversion.h"
#include "fuzzy_slam/ros/sensor_bridge.h"

using namespace fuzzy_slam;
using ros_layer::toTransformStamped;

namespace {

struct Args {
  std::string input, output;
  std::string laser_frame = "laser", odom_frame = "odom", base_frame = "base_link";
  std::string scan_topic = "/scan";
  size_t max_scans = 0;  // 0 = all
};

const char* kUsage =
    "usage: log_to_rosbag INPUT OUTPUT.bag [--max-scans N] [--laser-frame F]\n"
    "                     [--odom-frame F] [--base-frame F] [--scan-topic T]\n";

[[noreturn]] void usage(const std::string& msg) {
  std::cerr << "log_to_rosbag: " << msg << "\n" << kUsage;
  std::exit(2);
}

Args parse(int argc, char** argv) {
  Args a;
  std::vector<std::string> positional;
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage(k + " needs a value");
      return argv[++i];
    };
    if (k == "--max-scans") {
      const std::string v = value();
      char* end = nullptr;
      const long n = std::strtol(v.c_str(), &end, 10);
      if (v.empty() || *end || n < 0) usage("--max-scans needs a count >= 0, got '" + v + "'");
      a.max_scans = static_cast<size_t>(n);
    } else if (k == "--laser-frame") {
      a.laser_frame = value();
    } else if (k == "--odom-frame") {
      a.odom_frame = value();
    } else if (k == "--base-frame") {
      a.base_frame = value();
    } else if (k == "--scan-topic") {
      a.scan_topic = value();
    } else if (k == "-h" || k == "--help") {
      std::cout << kUsage;
      std::exit(0);
    } else if (!k.empty() && k[0] == '-') {
      usage("unknown option " + k);
    } else {
      positional.push_back(k);
    }
  }
  if (positional.size() != 2) usage("needs INPUT and OUTPUT.bag");
  a.input = positional[0];
  a.output = positional[1];
  return a;
}

// The connection of /tf_static, latched as tf2's static broadcaster publishes
// it: rosbag play then hands the one mount message to a nodelet that
// subscribes after it was played (a slow start under bag.launch).
boost::shared_ptr<ros::M_string> latchedConnection() {
  auto h = boost::make_shared<ros::M_string>();
  (*h)["type"] = ros::message_traits::datatype<tf2_msgs::TFMessage>();
  (*h)["md5sum"] = ros::message_traits::md5sum<tf2_msgs::TFMessage>();
  (*h)["message_definition"] = ros::message_traits::definition<tf2_msgs::TFMessage>();
  (*h)["callerid"] = "/log_to_rosbag";
  (*h)["latching"] = "1";
  return h;
}

}  // namespace

int main(int argc, char** argv) {
  const Args args = parse(argc, argv);
  std::unique_ptr<io::LogReader> reader;
  try {
    reader = io::openLog(args.input);
  } catch (const std::exception& e) {
    std::cerr << "log_to_rosbag: " << e.what() << "\n";
    return 1;
  }
  rosbag::Bag bag;
  try {
    bag.open(args.output, rosbag::bagmode::Write);
  } catch (const std::exception& e) {
    std::cerr << "log_to_rosbag: " << args.output << ": cannot write: " << e.what() << "\n";
    return 2;
  }

  size_t scans = 0;
  double last_stamp = -1.0;
  // Say where for the first few skipped scans, count the rest: a log of bad
  // scans or a stalled clock must not flood the terminal.
  constexpr size_t kSkipsShown = 10;
  size_t skipped = 0;
  auto skip = [&](const io::LogRecord& rec, const std::string& why) {
    if (++skipped <= kSkipsShown)
      std::cerr << "log_to_rosbag: " << args.input << ":" << rec.line << ": scan skipped: " << why
                << (skipped == kSkipsShown ? " (further skips are only counted)" : "") << "\n";
  };
  try {
    io::LogRecord rec;
    while ((args.max_scans == 0 || scans < args.max_scans) && reader->next(rec)) {
      const Scan& s = rec.scan;
      if (!rec.rejected.empty()) {
        skip(rec, rec.rejected);
        continue;
      }
      if (s.stamp <= 0.0 || s.stamp <= last_stamp) {
        // ros::Time cannot be negative, and the nodelet treats time going
        // backwards as a new run: say where instead of writing such a bag.
        skip(rec, "stamp " + std::to_string(s.stamp) + " is not after the previous one (" +
                      std::to_string(last_stamp) + ")");
        continue;
      }
      last_stamp = s.stamp;
      ros::Time stamp;
      stamp.fromSec(s.stamp);
      if (scans == 0) {
        tf2_msgs::TFMessage mount;
        mount.transforms.push_back(
            toTransformStamped(s.sensor_pose, args.base_frame, args.laser_frame, stamp));
        bag.write("/tf_static", stamp, mount, latchedConnection());
      }
      if (rec.odom) {
        tf2_msgs::TFMessage odom;
        odom.transforms.push_back(
            toTransformStamped(*rec.odom, args.odom_frame, args.base_frame, stamp));
        bag.write("/tf", stamp, odom);
      }
      sensor_msgs::LaserScan msg = ros_layer::toLaserScan(s, args.laser_frame, stamp);
      msg.header.seq = static_cast<uint32_t>(scans);
      bag.write(args.scan_topic, stamp, msg);
      ++scans;
    }
  } catch (const std::exception& e) {
    std::cerr << "log_to_rosbag: " << e.what() << "\n";
    bag.close();
    return 1;
  }
  bag.close();
  if (skipped > 0)
    std::cerr << "log_to_rosbag: " << args.input << ": " << skipped << " scans skipped in all\n";
  std::cout << "log_to_rosbag: wrote " << scans << " scans (" << reader->format() << ", "
            << (reader->hasOdometry() ? "with" : "without") << " odometry) to " << args.output
            << "\n";
  return scans > 0 ? 0 : 1;
}
