#include "fuzzy_slam/scan_checks.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

namespace fuzzy_slam {

namespace {
constexpr double kDeg = M_PI / 180.0;
}  // namespace

std::string scanGeometryError(const Scan& s, std::optional<double> angle_max) {
  std::ostringstream e;
  if (s.ranges.empty()) return "scan has no ranges";
  if (!std::isfinite(s.angle_min) || !std::isfinite(s.angle_increment) ||
      (angle_max && !std::isfinite(*angle_max)))
    return "scan angles are not finite";
  if (s.angle_increment == 0.0) return "angle_increment is zero";
  if (std::abs(s.angle_increment * static_cast<double>(s.ranges.size())) > 2.0 * M_PI + 1e-3) {
    e << "angle_increment " << s.angle_increment << " times " << s.ranges.size()
      << " ranges spans more than a full turn";
    return e.str();
  }
  if (!std::isfinite(s.range_max) || !std::isfinite(s.range_min) || s.range_min < 0.0 ||
      s.range_max <= s.range_min) {
    e << "range limits [" << s.range_min << ", " << s.range_max << "] are not a valid interval";
    return e.str();
  }
  if (angle_max) {
    const double span = *angle_max - s.angle_min;
    if (span != 0.0 && (span > 0.0) != (s.angle_increment > 0.0)) {
      e << "angle_increment " << s.angle_increment << " runs against angle_min " << s.angle_min
        << " -> angle_max " << *angle_max;
      return e.str();
    }
    const double expected = span / s.angle_increment + 1.0;  // beams incl. both ends
    const double n = static_cast<double>(s.ranges.size());
    if (std::abs(n - expected) > 1.5) {
      e << "wrong range count: " << s.ranges.size() << " ranges but angle_min " << s.angle_min
        << ", angle_max " << *angle_max << ", angle_increment " << s.angle_increment << " give "
        << std::lround(expected);
      return e.str();
    }
  }
  return "";
}

CheckedScan checkScan(Scan scan, std::optional<double> angle_max) {
  CheckedScan c;
  c.error = scanGeometryError(scan, angle_max);
  if (!c.ok()) return c;
  c.scan = scan.angle_increment < 0.0 ? reversed(scan) : std::move(scan);
  return c;
}

SensorIdentification identifySensor(const Scan& s) {
  const size_t n = s.ranges.size();
  const double step = std::abs(s.angle_increment) / kDeg;
  const double fov = step * static_cast<double>(n > 0 ? n - 1 : 0);
  char what[160];
  std::snprintf(what, sizeof(what), "%zu beams %.3g deg apart over %.4g deg, range_max %.4g m", n,
                step, fov, s.range_max);
  auto is = [&](double v) { return std::abs(step - v) <= 0.01 * v; };
  if (is(360.0 / 1024.0))
    return {"urg04lx", std::string(what) + ": 1024 steps per turn, a Hokuyo URG-04LX"};
  if (is(0.25) && (fov > 181.0 || (s.range_max > 0 && s.range_max <= 35.0)))
    return {"utm30lx", std::string(what) + ": 0.25 deg steps, a Hokuyo UTM-30LX"};
  if (is(0.25) || is(0.5) || is(1.0))
    return {"sick_lms", std::string(what) + ": a SICK LMS's 0.25 / 0.5 / 1 deg steps"};
  const double r = s.range_max;
  const std::string by = std::string(what) + ": no known step, by range_max";
  if (r > 0 && r <= 6.0) return {"urg04lx", by + " (<= 6 m)"};
  if (r > 0 && r <= 35.0) return {"utm30lx", by + " (<= 35 m)"};
  return {"sick_lms", by + " (beyond 35 m)"};
}

NoReturnPeak findNoReturnPeak(const std::vector<Scan>& scans) {
  NoReturnPeak p;
  auto usable = [](const Scan& s, float v) {
    return std::isfinite(v) && v > 0.f && v >= static_cast<float>(s.range_min);
  };
  size_t total = 0;
  for (const Scan& s : scans)
    for (const float v : s.ranges)
      if (usable(s, v)) {
        p.top = std::max(p.top, static_cast<double>(v));
        ++total;
      }
  if (total == 0) {
    p.reason = "no finite readings to look at";
    return p;
  }
  const double low = p.top - kNoReturnPeakWidth;
  double first = INFINITY, last = -INFINITY;  // beam directions of the peak
  for (const Scan& s : scans)
    for (size_t k = 0; k < s.ranges.size(); ++k) {
      const float v = s.ranges[k];
      if (!usable(s, v)) continue;
      if (v >= low) {
        ++p.readings;
        first = std::min(first, s.angle(k));
        last = std::max(last, s.angle(k));
      } else if (v >= low - kNoReturnBackground) {
        ++p.below;
      }
    }
  p.spread = last - first;
  // Densities per metre of the peak and of the stretch below it.
  const double peak_density = p.readings / kNoReturnPeakWidth;
  const double below_density = p.below / kNoReturnBackground;
  char what[240];
  std::snprintf(what, sizeof(what),
                "%zu of %zu readings within %.2g m of the largest, %.2f m, %zu in the %.3g m "
                "below, over %.0f deg",
                p.readings, total, kNoReturnPeakWidth, p.top, p.below, kNoReturnBackground,
                p.spread / kDeg);
  const bool sharp =
      p.readings >= kNoReturnMinReadings && peak_density >= kNoReturnMinSharpness * below_density;
  p.found = sharp && p.spread >= kNoReturnMinSpread;
  if (p.found) {
    p.low = low;
    p.high = p.top + 0.5 * kNoReturnPeakWidth;  // the value jitters a little from scan to scan
  }
  p.reason = std::string(what) + (p.found ? ": a no-return value"
                                  : sharp ? ": a sharp peak, but in a few neighbouring beams"
                                          : ": no sharp peak");
  return p;
}

void countRangeFit(const Scan& s, double profile_range_max, const NoReturnPeak& no_return,
                   RangeFit& fit) {
  for (size_t k = 0; k < s.ranges.size(); ++k) {
    if (!s.isValid(k) || no_return.contains(s.ranges[k])) continue;
    ++fit.valid;
    if (s.ranges[k] >= static_cast<float>(profile_range_max)) ++fit.beyond;
  }
}

SensorInputFilter::SensorInputFilter(const NoReturnPeak& no_return, double profile_range_max)
    : no_return_(no_return), profile_range_max_(profile_range_max) {}

void SensorInputFilter::apply(Scan& scan) {
  countRangeFit(scan, profile_range_max_, no_return_, fit_);
  if (!no_return_.found) return;
  const float limit = static_cast<float>(
      std::min(scan.range_max > 0 ? scan.range_max : profile_range_max_, profile_range_max_));
  for (size_t k = 0; k < scan.ranges.size(); ++k) {
    float& r = scan.ranges[k];
    if (!no_return_.contains(r)) continue;
    if (scan.isValid(k) && r < limit) ++no_return_readings_;
    r = std::numeric_limits<float>::infinity();
  }
}

}  // namespace fuzzy_slam
