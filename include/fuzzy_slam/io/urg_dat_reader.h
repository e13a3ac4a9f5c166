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
  // m, wheel to axle centre. The scans turn about 6.6 % more than these
  // encoders say: the log cut into nine stretches, their net turns add up
  // to 644 deg by the encoders, 688 deg (1.067 times) in the runs without
  // odometry and 686 in those with it (mean of 10 seeds each): an effective
  // 0.155 m. The README's value is kept: with 0.155 / 0.156 / 0.160 the runs
  // with odometry agree better among themselves (0.147 / 0.161 / 0.199 m
  // pairwise against 0.194), but not with those without it (0.278 / 0.174 /
  // 0.202 against 0.195).
  double half_axle = 0.165;
  double laser_offset_x = 0.145;  // m, laser ahead of the axle centre
  double range_max = 5.6;         // m, what the URG-04LX reports at most
  double range_min = 0.02;        // m
  // The encoder counts on a line are this much newer than its scan (s): the
  // log's encoder turn rate leads the turn rate of the scans registered
  // without odometry by 0.175 s (correlation 0.94, against 0.71 unshifted;
  // 0.93 at 0.15 and 0.20 s). A record's odometry is interpolated at its
  // stamp minus this, from the lines before it. Uncompensated, 80 of the 640
  // scans registered more than 3.5 deg from the odometry's turn (the
  // registration window is 4 deg), compensated 7 (10 seeds each); scans
  // three apart overlay at 0.040 m mean nearest-hit distance during turns,
  // against 0.098 m (test_io_readers).
  //
  // The line stamps jitter: they fit a period of 98.7 ms with residuals of
  // 18 ms rms (-34..+43 ms; one 266 ms gap, caught up by the lines after it,
  // not a lost scan), while the scans registered without odometry move
  // smoothly from one to the next. So the scans are periodic and the stamps
  // are host receive times. Scan times from a running line fit (50 or 200
  // lines) did not bring the runs together: 0.197 and 0.299 m apart, against
  // 0.195 m with the raw stamps (10 seeds); the odometry's per-scan error
  // against the registered motion was 0.97 against 1.01 deg rms and 22.5
  // against 26.4 mm. The stamps are used as they are.
  double odometry_lead = 0.175;
};

class UrgDatReader : public LogReader {
 public:
  explicit UrgDatReader(const std::string& path, UrgDatGeometry geometry = UrgDatGeometry());
  bool next(LogRecord& record) override;
  std::string format() const override { return "urg_dat"; }
  bool hasOdometry() const override { return true; }

  static constexpr int kFirstStep = 44;
  static constexpr int kLastStep = 725;
  static constexpr int kFrontStep = 384;
  static constexpr int kStepsPerTurn = 1024;
  static constexpr int kFirstRangeToken = 24;
  static constexpr int kBeams = kLastStep - kFirstStep + 1;  // 682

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
