#include "fuzzy_slam/compact_scan.h"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace fuzzy_slam {

CompactScan::CompactScan(const Scan& scan, const Pose2D& laser_pose)
    : laser_pose_(laser_pose),
      angle_min_(scan.angle_min),
      angle_increment_(scan.angle_increment),
      range_min_(scan.range_min),
      range_max_(scan.range_max),
      mm_per_step_(scan.range_max > 65.0 ? 2 : 1) {
  std::vector<uint16_t> codes(scan.ranges.size());
  Scan probe;  // one reading, to check that a code decodes to the same kind
  probe.range_min = range_min_, probe.range_max = range_max_;
  probe.ranges.resize(1);
  for (size_t k = 0; k < scan.ranges.size(); ++k) {
    if (scan.isMaxRange(k)) {
      codes[k] = kNoReturn;
      continue;
    }
    if (!scan.isValid(k)) {
      codes[k] = kInvalid;
      continue;
    }
    const long code = std::lround(scan.ranges[k] * 1000.0 / mm_per_step_);
    // A valid reading stays valid: a rounding onto range_max or below
    // range_min steps back inside.
    uint16_t best = kInvalid;
    for (long c : {code, code - 1, code + 1}) {
      if (c <= kInvalid || c >= kNoReturn) continue;
      probe.ranges[0] = metres(static_cast<uint16_t>(c));
      if (probe.isValid(0)) {
        best = static_cast<uint16_t>(c);
        break;
      }
    }
    codes[k] = best;
    if (best == kInvalid || metres(best) != scan.ranges[k]) exact_ = false;
  }
  ranges_ = PackedRangeCodes(codes);
}

CompactScan::CompactScan(Stored s)
    : laser_pose_(s.laser_pose),
      angle_min_(s.angle_min),
      angle_increment_(s.angle_increment),
      range_min_(s.range_min),
      range_max_(s.range_max),
      mm_per_step_(s.mm_per_step),
      ranges_(s.ranges) {
  if (mm_per_step_ != 1 && mm_per_step_ != 2)
    throw std::invalid_argument("compact scan with a range step of " +
                                std::to_string(mm_per_step_) + " mm (1 or 2 expected)");
}

void CompactScan::decode(Scan& out) const {
  out.angle_min = angle_min_, out.angle_increment = angle_increment_;
  out.range_min = range_min_, out.range_max = range_max_;
  out.sensor_pose = Pose2D();
  out.time_increment = out.stamp_beam = 0.0;
  out.ranges.resize(ranges_.size());
  ranges_.forEach([&](size_t k, uint16_t c) {
    out.ranges[k] = c == kNoReturn  ? std::numeric_limits<float>::infinity()
                    : c == kInvalid ? std::numeric_limits<float>::quiet_NaN()
                                    : metres(c);
  });
}

void buildLocalMap(const CompactScan& scan, const Pose2D& laser, const LocalMapBuilder& builder,
                   Scan& decoded, LocalFuzzyMap& out, const TileMask* clip) {
  scan.decode(decoded);
  builder.build(decoded, laser, out, clip);
}

void drawScans(const std::vector<CompactScan>& scans, const LocalMapBuilder& builder,
               FuzzyGrid& grid, Scan& decoded, LocalFuzzyMap& local) {
  for (const CompactScan& cs : scans) {
    buildLocalMap(cs, cs.laserPose(), builder, decoded, local);
    grid.integrate(local);
  }
}

}  // namespace fuzzy_slam
