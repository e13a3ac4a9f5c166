// Which sensor profile and no-return value a run uses: decided once, from
// its first scans, the same way by the offline runner and the nodelet (both
// call setUpSensor with the scans and the parameters they were given).
//
// - sensor/profile auto (the default): the profile is identified from the
//   scans (identifySensor: angular step, field of view, range_max);
// - unless sensor/range_max is given, a no-return value is looked for at the
//   top of the range histogram (findNoReturnPeak), and those readings are
//   no-returns from then on (SensorInputFilter);
// - a profile that drops a large share of the valid readings (a URG-04LX
//   profile's 4.095 m on a SICK log) is reported as a poor fit.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "fuzzy_slam/io/log_reader.h"
#include "fuzzy_slam/mapper.h"
#include "fuzzy_slam/scan_checks.h"

namespace fuzzy_slam {
namespace io {

// How many usable scans the decision waits for (about 2 s of a 10 Hz laser).
constexpr size_t kSensorProbeScans = 20;
// Live input (the nodelet) waits for no more than this span of scan time:
// a slow or throttled scan topic is mapped after a few seconds, on fewer
// probe scans. A log is read ahead for the whole count (it costs no waiting).
constexpr double kSensorProbeSeconds = 5.0;

struct SensorSetup {
  MapperOptions options;  // the parameters applied, with the profile chosen
  bool profile_given = false;
  std::string profile_reason;  // "given" or what identified it
  bool range_max_given = false;
  NoReturnPeak no_return;  // not looked for when range_max_given
  RangeFit probe_fit;      // the profile on the probe scans
  // One line each for the log and summary.json.
  std::string profileText() const;
  std::string noReturnText() const;
  // Non-empty when the profile drops too many readings (RangeFit::poor).
  std::string fitWarning(const RangeFit& fit) const;
  // The filter every scan of the run goes through.
  SensorInputFilter filter() const;
};

// `params`: name/value pairs in the order given (the driver's defaults
// first, the user's after them), as io::applyParams takes them; `probe`:
// the first usable scans. Throws std::invalid_argument for a bad parameter.
SensorSetup setUpSensor(const std::vector<Scan>& probe,
                        const std::vector<std::pair<std::string, std::string>>& params);

// The first records of a log, read ahead for setUpSensor and kept to be
// mapped after: up to kSensorProbeScans usable scans, reading at most
// `max_records` records (0: no cap of the caller's) and never more than ten
// probes' worth (a log of rejected scans is not read ahead further).
struct SensorProbe {
  std::vector<LogRecord> head;  // every record read, rejected ones too
  std::vector<Scan> scans;      // the usable ones among them
};
SensorProbe readSensorProbe(LogReader& reader, size_t max_records = 0);

}  // namespace io
}  // namespace fuzzy_slam
