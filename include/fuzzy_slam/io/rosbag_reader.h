// RosbagReader: sensor_msgs/LaserScan messages of a ROS 1 bag, with the
// odometry of the base at each scan from a nav_msgs/Odometry topic when the
// bag has one, otherwise from /tf (odom_frame -> base_frame), interpolated at
// the scan stamp. The laser pose in the base frame comes from /tf_static or
// /tf (base_frame -> the scan's frame_id), identity when absent.
#pragma once

#include <memory>
#include <string>

#include "fuzzy_slam/io/log_reader.h"

namespace fuzzy_slam {
namespace io {

class RosbagReader : public LogReader {
 public:
  RosbagReader(const std::string& path, const LogReaderOptions& options);
  ~RosbagReader() override;
  std::string format() const override { return "rosbag"; }
  bool hasOdometry() const override;

 protected:
  bool read(LogRecord& record) override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace io
}  // namespace fuzzy_slam
