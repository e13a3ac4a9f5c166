// LogReader: one interface over the recorded-log formats (CARMEN, URG-04LX
// .dat, MRPT rawlog, rosbag). Each reader converts its format once into the
// core's Scan plus the odometry pose of the base at that scan, so the offline
// runner and the tests never see a format.
//
// Errors: a corrupt input throws std::runtime_error "file:line: what" (for
// rawlogs "file:entry N: what", for bags "file:message N of TOPIC: what" or
// "file: corrupt bag: ... at offset N"), so the user can find the spot.
#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <string>

#include "fuzzy_slam/pose2d.h"
#include "fuzzy_slam/scan.h"

namespace fuzzy_slam {
namespace io {

struct LogRecord {
  Scan scan;
  // Pose of the robot base in the odometry frame at the scan, when the log
  // has odometry.
  std::optional<Pose2D> odom;
  // Where the scan came from: line number of text logs, entry/message number
  // (1-based) of binary ones. For messages naming the spot.
  size_t line = 0;
};

// Options for the readers that need them (rosbag topics and frames).
struct LogReaderOptions {
  // "auto" (by extension and content), "carmen", "urg_dat", "rawlog", "rosbag".
  std::string format = "auto";
  // rosbag: the scan topic; empty = the first sensor_msgs/LaserScan topic.
  std::string scan_topic;
  // rosbag: nav_msgs/Odometry topic, used when present in the bag; otherwise
  // odometry comes from /tf (odom_frame -> base_frame).
  std::string odom_topic = "/odom";
  std::string odom_frame = "odom";
  std::string base_frame = "base_link";
};

class LogReader {
 public:
  virtual ~LogReader() = default;
  // Fills `record` with the next scan; false at the end of the log.
  virtual bool next(LogRecord& record) = 0;
  // Short format name ("carmen", "urg_dat", "rawlog", "rosbag").
  virtual std::string format() const = 0;
  // Whether the scans of this log come with odometry (known after opening).
  virtual bool hasOdometry() const = 0;
  const std::string& path() const { return path_; }

 protected:
  explicit LogReader(std::string path) : path_(std::move(path)) {}
  // "path:line: what", the one format of every reader error.
  std::string where(size_t line, const std::string& what) const;

 private:
  std::string path_;
};

// Detects the format from the extension and the first bytes. Throws
// std::runtime_error when the file cannot be opened or the format is unknown.
std::string detectLogFormat(const std::string& path);

// Opens `path` with the reader for its format (options.format or detected).
std::unique_ptr<LogReader> openLog(const std::string& path,
                                   const LogReaderOptions& options = LogReaderOptions());

}  // namespace io
}  // namespace fuzzy_slam
