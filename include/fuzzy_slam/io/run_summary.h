// summary.json of an offline run: counts, timing and memory.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "fuzzy_slam/tracking_quality.h"

namespace fuzzy_slam {
namespace io {

struct RunSummary {
  std::string input, format, sensor_profile, motion_model;
  uint64_t seed = 0;
  size_t scans_read = 0;
  // In the trajectory: the first scan, registered ones and those kept at
  // the prediction after a failed registration.
  size_t scans_used = 0;
  // Bad scans (not in the trajectory): refused by the reader's geometry
  // check or by the mapper; each reason with its count.
  size_t scans_rejected = 0;
  std::map<std::string, size_t> rejected_reasons;
  size_t registration_failures = 0;
  size_t scans_integrated = 0;
  double ms_per_scan_median = 0.0;
  double ms_per_scan_p95 = 0.0;
  double ms_per_scan_max = 0.0;  // the slowest scan's mapping (a loop search, a redraw)
  size_t slowest_scan = 0;       // its index among the scans given to the mapper
  // Process CPU from the first scan to after Mapper::finish() (the last loops, the final
  // optimization and map rebuild; not the output files) / scans given to the mapper.
  double cpu_ms_per_scan = 0.0;
  double total_seconds = 0.0;
  double peak_memory_mb = 0.0;  // getrusage max RSS
  // The global map and what draws it again: the submaps (loop closure) or the kept scans.
  double map_memory_mb = 0.0;
  double global_map_memory_mb = 0.0;  // the global map alone
  // Loop closure (zeros when off).
  bool loop_closure = false;
  size_t submaps = 0;
  size_t loop_candidates = 0;
  size_t loops_accepted = 0;
  size_t optimizations = 0;
  size_t map_rebuilds = 0;
  size_t map_rebuild_scans = 0;  // scans drawn again by them
  // The mapper's self-check: the run's verdict is its worst window's.
  QualityOptions quality_limits;
  QualityReport quality;         // the worst window of the run
  QualityFigures quality_total;  // the whole run
  size_t scans_dead_reckoned = 0;
  // CPU ms per scan given to the mapper spent choosing and matching loop
  // candidates (Mapper::loopSearchSeconds; part of cpu_ms_per_scan).
  double loop_search_ms_per_scan = 0.0;
  // The beams as the first usable scan has them, and how the reader got them.
  struct Laser {
    size_t beams = 0;
    double angle_min = 0.0, angle_increment = 0.0;  // rad
    double range_min = 0.0, range_max = 0.0;        // m, the scan's own
    std::string source;
  } laser;
  // Why this sensor profile, the no-return value found (sensor_setup.h) and
  // what the two did to the run's readings.
  struct Sensor {
    std::string reason;
    double range_min = 0.0, range_max = 0.0;  // the profile's
    bool no_return_found = false;
    double no_return_low = 0.0, no_return_high = 0.0;
    std::string no_return_reason;
    size_t no_return_readings = 0;     // taken as no-returns instead of obstacles
    size_t readings_valid = 0;         // valid by the scans' own limits
    size_t readings_beyond_range = 0;  // of those, at or beyond the profile's range_max
  } sensor;
  std::vector<std::string> warnings;  // said on stderr too
};

// Median and 95th percentile of `values` (0 for none); nearest-rank.
double percentile(std::vector<double> values, double p);
// Throws std::runtime_error naming the file when it cannot be written.
void writeSummaryJson(const std::string& path, const RunSummary& s);

}  // namespace io
}  // namespace fuzzy_slam
