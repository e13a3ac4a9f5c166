// UrgDatReader: the Hokuyo URG-04LX log format of the CoreSLAM / BreezySLAM
// examples (e.g. urg04lx-mines-exp2.dat.gz), plain or gzip. One scan per line:
//   token 0      timestamp, microseconds
//   tokens 2, 3  left and right wheel encoder counts
//   tokens 24..  682 ranges in mm, URG steps 44..725 (360/1024 deg apart,
//                counter-clockwise, step 384 straight ahead); 0 = no return
//   last token   not a range
// Odometry is integrated from the encoders (differential drive, geometry in
// UrgDatGeometry); the laser sits ahead of the axle centre.
#pragma once

#include <deque>
#include <string>
#include <utility>

#include "fuzzy_slam/io/log_reader.h"
#include "fuzzy_slam/io/text_line_source.h"

namespace fuzzy_slam {
namespace io {

// The robot of the Mines ParisTech logs (datasets README).
struct UrgDatGeometry {
  double ticks_per_revolution = 2000.0;
  double wheel_radius = 0.077;  // m
  // m, wheel to axle centre: the datasets README's value, kept though the
  // scans turn a few per cent more than these encoders say (Decisions: URG
  // log half axle, in bench/RESULTS.md).
  double half_axle = 0.165;
  double laser_offset_x = 0.145;  // m, laser ahead of the axle centre
  double range_max = 5.6;         // m, what the URG-04LX reports at most
  double range_min = 0.02;        // m
  // The encoder counts on a line are this much newer than its scan (s): a
  // record's odometry is interpolated at its stamp minus this, from the lines
  // before it (Decisions: URG log odometry lead). The line stamps jitter
  // (host receive times of periodic scans); they are used as they are
  // (Decisions: URG log stamps).
  double odometry_lead = 0.175;
};

class UrgDatReader : public LogReader {
 public:
  explicit UrgDatReader(const std::string& path, UrgDatGeometry geometry = UrgDatGeometry());
  std::string format() const override { return "urg_dat"; }
  bool hasOdometry() const override { return true; }

  static constexpr int kFirstStep = 44;
  static constexpr int kLastStep = 725;
  static constexpr int kFrontStep = 384;
  static constexpr int kStepsPerTurn = 1024;
  static constexpr int kFirstRangeToken = 24;
  static constexpr int kBeams = kLastStep - kFirstStep + 1;  // 682

 protected:
  bool read(LogRecord& record) override;

 private:
  TextLineSource source_;
  UrgDatGeometry geometry_;
  bool has_ticks_ = false;
  double last_left_ = 0.0, last_right_ = 0.0;
  Pose2D odom_;
  // (stamp, odometry) of the last lines, for the interpolation at stamp -
  // odometry_lead.
  std::deque<std::pair<double, Pose2D>> history_;
};

}  // namespace io
}  // namespace fuzzy_slam
