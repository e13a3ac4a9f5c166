#include "fuzzy_slam/io/urg_dat_reader.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "text_tokens.h"

namespace fuzzy_slam {
namespace io {

UrgDatReader::UrgDatReader(const std::string& path, UrgDatGeometry geometry)
    : LogReader(path), source_(path), geometry_(geometry) {
  char what[160];
  std::snprintf(what, sizeof(what),
                "URG-04LX .dat: %d beams, steps %d..%d of %d per turn (fixed by the format); "
                "range_max %.3g m",
                kBeams, kFirstStep, kLastStep, kStepsPerTurn, geometry_.range_max);
  geometry_source_ = what;
}

bool UrgDatReader::read(LogRecord& record) {
  std::string line;
  std::vector<std::string> tok;
  do {
    if (!source_.next(line)) return false;
    tok = splitWhitespace(line);
  } while (tok.empty());
  record.line = source_.lineNumber();
  auto fail = [&](const std::string& what) { throw std::runtime_error(where(record.line, what)); };
  const size_t needed = kFirstRangeToken + kBeams + 1;  // + the trailing non-range token
  if (tok.size() != needed)
    fail("expected " + std::to_string(needed) + " fields (timestamp, encoders, " +
         std::to_string(kBeams) + " ranges), found " + std::to_string(tok.size()));
  double stamp_us, left, right;
  if (!parseNumber(tok[0], stamp_us)) fail("bad timestamp '" + tok[0] + "'");
  if (!parseNumber(tok[2], left) || !parseNumber(tok[3], right))
    fail("bad encoder counts '" + tok[2] + "' '" + tok[3] + "'");

  Scan& s = record.scan;
  s = Scan();
  s.stamp = stamp_us * 1e-6;
  s.ranges.resize(kBeams);
  for (int k = 0; k < kBeams; ++k) {
    double mm;
    const std::string& t = tok[kFirstRangeToken + k];
    if (!parseNumber(t, mm) || mm < 0)
      fail("bad range '" + t + "' (beam " + std::to_string(k) + ")");
    // 0 is the URG's "no return": a max-range reading, not an obstacle at 0.
    s.ranges[k] = mm == 0 ? std::numeric_limits<float>::infinity() : static_cast<float>(mm * 1e-3);
  }
  const double step = 2.0 * M_PI / kStepsPerTurn;
  s.angle_min = (kFirstStep - kFrontStep) * step;
  s.angle_increment = step;
  // The URG-04LX sweeps 1024 steps per 100 ms. The log's stamp fits the
  // middle of the 682-step sweep best (registration against the scans'
  // own motion: stamp at the first beam and at the last both did worse).
  s.time_increment = 0.1 / kStepsPerTurn;
  s.stamp_beam = 0.5 * (kBeams - 1);
  s.range_min = geometry_.range_min;
  s.range_max = geometry_.range_max;
  s.sensor_pose = Pose2D(geometry_.laser_offset_x, 0.0, 0.0);

  // Differential-drive odometry. Sign conventions, checked against exp2:
  // both counts grow while the robot drives forward (they rise together, by
  // about equal amounts, along the straight corridors), and the robot turns
  // counter-clockwise when the right count grows faster: with that sign, and
  // the datasets README's scale (2000 ticks per revolution, r = 77 mm, half
  // axle 165 mm), scans a few apart overlay best (Decisions: URG log encoder
  // sign, in bench/RESULTS.md). test_io_readers checks the sign
  // (UrgDatReader.EncoderTurnMatchesScans).
  if (has_ticks_) {
    const double m_per_tick = 2.0 * M_PI * geometry_.wheel_radius / geometry_.ticks_per_revolution;
    const double dl = (left - last_left_) * m_per_tick;
    const double dr = (right - last_right_) * m_per_tick;
    const double ds = 0.5 * (dl + dr);
    const double dth = (dr - dl) / (2.0 * geometry_.half_axle);
    odom_ = odom_.compose(Pose2D(ds * std::cos(0.5 * dth), ds * std::sin(0.5 * dth), dth));
  }
  has_ticks_ = true;
  last_left_ = left;
  last_right_ = right;
  // The odometry at the scan's time (UrgDatGeometry::odometry_lead): linear
  // between the two lines around it; before the first line, the first. The
  // history keeps the last line at or before that time and those after it.
  history_.emplace_back(s.stamp, odom_);
  const double t = s.stamp - geometry_.odometry_lead;
  while (history_.size() > 2 && history_[1].first <= t) history_.pop_front();
  const auto& [t0, a] = history_.front();
  record.odom = a;
  if (history_.size() > 1 && t > t0) {
    const auto& [t1, b] = history_[1];
    record.odom = interpolate(a, b, t1 > t0 ? std::min(1.0, (t - t0) / (t1 - t0)) : 1.0);
  }
  return true;
}

}  // namespace io
}  // namespace fuzzy_slam
