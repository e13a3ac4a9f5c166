// Checks on scans and on the sensor profile that reads them, shared by every
// input path (the sensor bridge, each log reader, the offline runner and the
// nodelet), so that a scan is judged the same way wherever it comes from.
#pragma once

#include <cmath>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "fuzzy_slam/scan.h"

namespace fuzzy_slam {

// --- Geometry: can the scan's beams be placed at all?

// Why the scan cannot be used, or "" when it can: no ranges, non-finite
// angles, a zero increment, a span of more than a full turn, range limits
// that are not an interval (range_max <= range_min, negative, non-finite).
// With `angle_max` (a sensor_msgs/LaserScan's): an increment whose sign
// disagrees with angle_max - angle_min, and a range count that disagrees
// with the angles by more than one beam (drivers differ on whether angle_max
// is included).
std::string scanGeometryError(const Scan& scan, std::optional<double> angle_max = std::nullopt);

struct CheckedScan {
  Scan scan;
  std::string error;  // empty: usable
  bool ok() const { return error.empty(); }
};
// scanGeometryError(), then the scan in counter-clockwise order (a clockwise
// scan, with a negative increment, is reversed).
CheckedScan checkScan(Scan scan, std::optional<double> angle_max = std::nullopt);

// --- The sensor behind the scans

struct SensorIdentification {
  std::string profile;  // a sensorProfile() name
  std::string reason;   // what in the scan said so
};
// By the angular step, the field of view and range_max: 1024 steps per turn
// is a Hokuyo URG-04LX; 0.25 deg steps with a range of at most 35 m or more
// than 180 deg a UTM-30LX; 0.25, 0.5 or 1 deg steps otherwise a SICK LMS;
// other geometries by range_max alone (<= 6 m URG-04LX, <= 35 m UTM-30LX,
// beyond SICK LMS).
SensorIdentification identifySensor(const Scan& scan);

// The value a sensor reports for "no return" when it reports one (a SICK LMS
// says 81.83, 81.91, 51.06 or 32.77 m, depending on its mode and firmware): a
// sharp peak at the top of the range histogram, far denser than the readings
// just below it. Readings in [low, high] are no-returns, not obstacles.
struct NoReturnPeak {
  bool found = false;
  double top = 0.0;  // the largest reading
  double low = 0.0, high = 0.0;
  size_t readings = 0;  // in the peak
  size_t below = 0;     // in the kNoReturnBackground metres below it
  double spread = 0.0;  // rad, between the peak's outermost beam directions
  std::string reason;   // why found or not, for the log and summary.json
  bool contains(float r) const { return found && r >= low && r <= high; }
};
// Width of the peak (m) and of the stretch below it it is compared with.
constexpr double kNoReturnPeakWidth = 0.2;
constexpr double kNoReturnBackground = 2.0;
// A peak needs this many readings, this many times the density of the
// readings below it (the walls leading to the farthest one fill the range
// below it, a no-return value has nothing below it), and beams this far
// apart: a sensor says "no return" wherever it looks into the open, while a
// far wall a standing robot sees through a door fills a few neighbouring
// beams. Decisions: sensor setup from the first scans, in bench/RESULTS.md.
constexpr size_t kNoReturnMinReadings = 5;
constexpr double kNoReturnMinSharpness = 40.0;
constexpr double kNoReturnMinSpread = 20.0 * M_PI / 180.0;
NoReturnPeak findNoReturnPeak(const std::vector<Scan>& scans);

// How much of a scan's data a profile keeps: readings valid by the scan's own
// limits (and not no-returns), and those of them at or beyond the profile's
// range_max, which the mapper then takes as no-returns.
struct RangeFit {
  size_t valid = 0;
  size_t beyond = 0;
  double share() const { return valid ? static_cast<double>(beyond) / valid : 0.0; }
  // A profile that drops more than this share of the valid readings does not
  // fit the sensor (Decisions: sensor setup from the first scans, in
  // bench/RESULTS.md).
  static constexpr double kPoorShare = 0.10;
  bool poor() const { return share() > kPoorShare; }
};
void countRangeFit(const Scan& scan, double profile_range_max, const NoReturnPeak& no_return,
                   RangeFit& fit);

// What every scan of a run goes through once the sensor is known: readings
// in the no-return peak become +inf (no-returns), and the readings the
// profile drops are counted.
class SensorInputFilter {
 public:
  SensorInputFilter() = default;
  SensorInputFilter(const NoReturnPeak& no_return, double profile_range_max);
  void apply(Scan& scan);
  // Readings of the peak that the mapper would have taken as obstacles.
  size_t noReturnReadings() const { return no_return_readings_; }
  const RangeFit& fit() const { return fit_; }

 private:
  NoReturnPeak no_return_;
  double profile_range_max_ = 0.0;
  size_t no_return_readings_ = 0;
  RangeFit fit_;
};

}  // namespace fuzzy_slam
