// LogReader: one interface over the recorded-log formats (CARMEN, URG-04LX
// .dat, MRPT rawlog, rosbag). Each reader converts its format once into the
// core's Scan plus the odometry pose of the base at that scan, so the offline
// runner and the tests never see a format.
//
// Errors: a corrupt input throws std::runtime_error "file:line: what" (for
// rawlogs "file:entry N: what", for bags "file:message N of TOPIC: what" or
// "file: corrupt bag: ... at offset N"), so the user can find the spot. A
// scan whose geometry cannot be used (scanGeometryError: the check the
// nodelet's sensor bridge makes too) is not an error of the file: it comes
// back with LogRecord::rejected saying why, for the caller to count and skip.
#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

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
  // Why the scan cannot be used (empty: it can); the scan is then not mapped.
  std::string rejected;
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
  // Fills `record` with the next scan, checked (LogRecord::rejected); false
  // at the end of the log.
  bool next(LogRecord& record);
  // Short format name ("carmen", "urg_dat", "rawlog", "rosbag").
  virtual std::string format() const = 0;
  // Whether the scans of this log come with odometry (known after opening).
  virtual bool hasOdometry() const = 0;
  const std::string& path() const { return path_; }
  // How the reader placed the beams and chose the range limit ("361 beams
  // 0.5 deg apart from -90 deg: PARAM ... (line 5) in radians, ..."); empty
  // before the first scan.
  const std::string& geometrySource() const { return geometry_source_; }
  // Problems with the file that do not stop it ("path:line: what"), each
  // once: a header that does not fit its scans, say.
  const std::vector<std::string>& warnings() const { return warnings_; }

 protected:
  explicit LogReader(std::string path) : path_(std::move(path)) {}
  // The format's reading of the next scan (next() checks it).
  virtual bool read(LogRecord& record) = 0;
  // "path:line: what", the one format of every reader error.
  std::string where(size_t line, const std::string& what) const;
  // Adds "path:line: what" to warnings() unless `what` was said already.
  void warn(size_t line, const std::string& what);
  std::string geometry_source_;

 private:
  std::string path_;
  std::vector<std::string> warnings_;
  std::set<std::string> warned_;
};

// Detects the format from the extension and the first bytes. Throws
// std::runtime_error when the file cannot be opened or the format is unknown.
std::string detectLogFormat(const std::string& path);

// Opens `path` with the reader for its format (options.format or detected).
std::unique_ptr<LogReader> openLog(const std::string& path,
                                   const LogReaderOptions& options = LogReaderOptions());

}  // namespace io
}  // namespace fuzzy_slam
