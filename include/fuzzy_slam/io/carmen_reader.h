// CarmenReader: CARMEN text logs (plain or gzip).
//
// Used lines: FLASER (front laser with the odometry pose of the robot),
// ROBOTLASER1 (laser with its own angles, max range and poses), PARAM (laser
// geometry and maximum range). ODOM lines are checked but not needed: every
// laser line carries the odometry at the scan itself. RLASER, RAWLASER*, # and
// other message types are skipped.
//
// Beam angles: FLASER beams from the PARAM lines laser_front_laser_fov and
// laser_front_laser_resolution (documented in degrees), a ROBOTLASER1 line
// from its own start angle, field of view and resolution (radians), each
// cross-checked against the line's beam count (beam_geometry.h): a header
// that does not fit its scans is a warning, naming the file and the line.
//
// Max range: readings at or beyond the maximum (PARAM robot_front_laser_max,
// laser_front_laser_maxrange or laser_laser1_maxrange when given, else 81.8
// m: a SICK LMS reports 81.83 / 81.91 m for "no return") are no-return
// readings, not obstacles.
#pragma once

#include <string>
#include <vector>

#include "fuzzy_slam/io/beam_geometry.h"
#include "fuzzy_slam/io/log_reader.h"
#include "fuzzy_slam/io/text_line_source.h"

namespace fuzzy_slam {
namespace io {

class CarmenReader : public LogReader {
 public:
  explicit CarmenReader(const std::string& path);
  std::string format() const override { return "carmen"; }
  bool hasOdometry() const override { return true; }

  // SICK LMS no-return value and below-it threshold used without PARAM.
  static constexpr double kDefaultMaxRange = 81.8;

 protected:
  bool read(LogRecord& record) override;

 private:
  void parseParam(const std::vector<std::string>& tok);
  void parseFlaser(const std::vector<std::string>& tok, LogRecord& record);
  void parseRobotLaser(const std::vector<std::string>& tok, LogRecord& record);
  void checkOdom(const std::vector<std::string>& tok) const;

  TextLineSource source_;
  HeaderAngle fov_, resolution_;
  double max_range_ = kDefaultMaxRange;
  std::string max_range_source_ = "the default 81.8 m (a SICK LMS's no-return; no PARAM)";
  double front_laser_offset_ = 0.0;  // m ahead of the robot origin
  // FLASER geometry of the beam count last seen, until a PARAM changes it.
  size_t geometry_beams_ = 0;
  BeamGeometry flaser_geometry_;
  bool robot_laser_warned_ = false;
};

}  // namespace io
}  // namespace fuzzy_slam
