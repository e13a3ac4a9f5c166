#include "fuzzy_slam/io/carmen_reader.h"

#include <cmath>
#include <stdexcept>

#include "text_tokens.h"

namespace fuzzy_slam {
namespace io {

CarmenReader::CarmenReader(const std::string& path) : LogReader(path), source_(path) {}

bool CarmenReader::read(LogRecord& record) {
  std::string line;
  while (source_.next(line)) {
    if (line.empty() || line[0] == '#') continue;
    const auto tok = splitWhitespace(line);
    if (tok.empty()) continue;
    const std::string& type = tok[0];
    record.line = source_.lineNumber();
    if (type == "PARAM") {
      parseParam(tok);
    } else if (type == "ODOM") {
      checkOdom(tok);
    } else if (type == "FLASER") {
      parseFlaser(tok, record);
      return true;
    } else if (type == "ROBOTLASER1") {
      parseRobotLaser(tok, record);
      return true;
    }
    // Anything else (RLASER: the rear laser, RAWLASER*, TRUEPOS, SONAR, ...)
    // is not an input of this mapper.
  }
  return false;
}

void CarmenReader::parseParam(const std::vector<std::string>& tok) {
  if (tok.size() < 3) return;
  const std::string& name = tok[1];
  double v;
  if (!parseNumber(tok[2], v)) return;  // text-valued parameters are not ours
  const size_t line = source_.lineNumber();
  const std::string said = "PARAM " + name + " " + tok[2] + " (line " + std::to_string(line) + ")";
  if (name == "robot_frontlaser_offset" || name == "robot_front_laser_offset") {
    front_laser_offset_ = v;
  } else if (name == "laser_front_laser_fov" || name == "laser_laser1_fov") {
    if (!(v > 0 && v <= 360))
      throw std::runtime_error(where(line, name + " must be in (0, 360] (deg or rad)"));
    fov_ = {true, v, AngleUnit::Degrees, said};
    geometry_beams_ = 0;
  } else if (name == "laser_front_laser_resolution" || name == "laser_laser1_resolution") {
    if (!(v > 0 && v <= 10))
      throw std::runtime_error(where(line, name + " must be in (0, 10] (deg or rad)"));
    resolution_ = {true, v, AngleUnit::Degrees, said};
    geometry_beams_ = 0;
  } else if (name == "laser_front_laser_maxrange" || name == "laser_laser1_maxrange" ||
             name == "robot_front_laser_max") {
    if (!(v > 0)) throw std::runtime_error(where(line, name + " must be > 0 m"));
    max_range_ = v;
    max_range_source_ = said;
  }
}

void CarmenReader::checkOdom(const std::vector<std::string>& tok) const {
  // ODOM x y theta tv rv accel timestamp host logger_timestamp
  if (tok.size() < 8) throw std::runtime_error(where(source_.lineNumber(), "ODOM line too short"));
  double v;
  for (size_t i = 1; i < 8; ++i)
    if (!parseNumber(tok[i], v))
      throw std::runtime_error(where(source_.lineNumber(), "ODOM: bad number '" + tok[i] + "'"));
}

namespace {

// Reads tokens [first, first + n) as numbers into `out`.
template <typename Fail>
void readNumbers(const std::vector<std::string>& tok, size_t first, size_t n,
                 std::vector<double>& out, const Fail& fail) {
  out.resize(n);
  for (size_t i = 0; i < n; ++i)
    if (!parseNumber(tok[first + i], out[i])) fail("bad number '" + tok[first + i] + "'");
}

}  // namespace

void CarmenReader::parseFlaser(const std::vector<std::string>& tok, LogRecord& record) {
  // FLASER n r1..rn x y theta odom_x odom_y odom_theta timestamp [host logger_timestamp]
  auto fail = [&](const std::string& what) {
    throw std::runtime_error(where(source_.lineNumber(), "FLASER: " + what));
  };
  if (tok.size() < 2) fail("no beam count");
  double nd;
  if (!parseNumber(tok[1], nd) || nd < 1 || nd > 100000 || nd != std::floor(nd))
    fail("bad beam count '" + tok[1] + "'");
  const size_t n = static_cast<size_t>(nd);
  if (tok.size() < n + 9)
    fail(std::to_string(n) + " beams need " + std::to_string(n + 9) + " fields, the line has " +
         std::to_string(tok.size()));
  std::vector<double> ranges, tail;
  readNumbers(tok, 2, n, ranges, fail);
  readNumbers(tok, 2 + n, 7, tail, fail);

  if (n != geometry_beams_) {
    flaser_geometry_ = resolveBeamGeometry(n, fov_, resolution_);
    geometry_beams_ = n;
    if (!flaser_geometry_.warning.empty()) warn(source_.lineNumber(), flaser_geometry_.warning);
  }
  if (geometry_source_.empty())
    geometry_source_ = "FLASER: " + flaser_geometry_.source + "; range_max " + max_range_source_;

  Scan& s = record.scan;
  s = Scan();
  s.stamp = tail[6];
  s.ranges.assign(ranges.begin(), ranges.end());
  s.angle_min = flaser_geometry_.angle_min;
  s.angle_increment = flaser_geometry_.angle_increment;
  s.range_min = 0.0;
  s.range_max = max_range_;
  s.sensor_pose = Pose2D(front_laser_offset_, 0.0, 0.0);
  record.odom = Pose2D(tail[3], tail[4], tail[5]);
}

void CarmenReader::parseRobotLaser(const std::vector<std::string>& tok, LogRecord& record) {
  // ROBOTLASER1 type start_angle fov resolution max_range accuracy remission_mode
  //   n r1..rn m rem1..remm laser_x laser_y laser_theta robot_x robot_y robot_theta
  //   tv rv forward_safety side_safety turn_axis timestamp [host logger_timestamp]
  auto fail = [&](const std::string& what) {
    throw std::runtime_error(where(source_.lineNumber(), "ROBOTLASER1: " + what));
  };
  if (tok.size() < 9) fail("line too short");
  std::vector<double> head;
  readNumbers(tok, 1, 8, head, fail);
  const double nd = head[7];
  if (nd < 1 || nd > 100000 || nd != std::floor(nd)) fail("bad beam count '" + tok[8] + "'");
  const size_t n = static_cast<size_t>(nd);
  if (tok.size() < 10 + n) fail("fewer ranges than the beam count");
  std::vector<double> ranges, md, tail;
  readNumbers(tok, 9, n, ranges, fail);
  readNumbers(tok, 9 + n, 1, md, fail);
  if (md[0] < 0 || md[0] != std::floor(md[0])) fail("bad remission count");
  const size_t m = static_cast<size_t>(md[0]);
  const size_t p = 10 + n + m;
  if (tok.size() < p + 12) fail("line too short for its beam and remission counts");
  readNumbers(tok, p, 12, tail, fail);
  // The line's own angles, documented in radians, checked against its beam count.
  const std::string at = " (line " + std::to_string(source_.lineNumber()) + ")";
  const HeaderAngle start{true, head[1], AngleUnit::Radians,
                          "ROBOTLASER1 start_angle " + tok[2] + at};
  const HeaderAngle fov{true, head[2], AngleUnit::Radians, "ROBOTLASER1 fov " + tok[3] + at};
  const HeaderAngle res{true, head[3], AngleUnit::Radians, "ROBOTLASER1 resolution " + tok[4] + at};
  const BeamGeometry g = resolveBeamGeometry(n, fov, res, start);
  if (!g.warning.empty() && !robot_laser_warned_) {
    warn(source_.lineNumber(), g.warning);  // once: every line would say it
    robot_laser_warned_ = true;
  }
  if (geometry_source_.empty())
    geometry_source_ = "ROBOTLASER1: " + g.source + "; range_max " +
                       (head[4] > 0 ? "ROBOTLASER1 max_range " + tok[5] + at : max_range_source_);

  Scan& s = record.scan;
  s = Scan();
  s.stamp = tail[11];
  s.ranges.assign(ranges.begin(), ranges.end());
  s.angle_min = g.angle_min;
  s.angle_increment = g.angle_increment;
  s.range_min = 0.0;
  s.range_max = head[4] > 0 ? head[4] : max_range_;
  const Pose2D laser(tail[0], tail[1], tail[2]);
  const Pose2D robot(tail[3], tail[4], tail[5]);
  s.sensor_pose = robot.between(laser);
  record.odom = robot;
}

}  // namespace io
}  // namespace fuzzy_slam
