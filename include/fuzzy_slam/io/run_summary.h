// summary.json of an offline run: counts, timing and memory.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace fuzzy_slam {
namespace io {

struct RunSummary {
  std::string input, format, sensor_profile, motion_model;
  uint64_t seed = 0;
  size_t scans_read = 0;
  // In the trajectory: the first scan, registered ones and those kept at
  // the prediction after a failed registration.
  size_t scans_used = 0;
  size_t scans_rejected = 0;  // bad scans the mapper refused (not in the trajectory)
  size_t registration_failures = 0;
  size_t scans_integrated = 0;
  double ms_per_scan_median = 0.0;
  double ms_per_scan_p95 = 0.0;
  // Process CPU from the first scan to after Mapper::finish() (the last loops, the final
  // optimization and map rebuild; not the output files) / scans given to the mapper.
  double cpu_ms_per_scan = 0.0;
  double total_seconds = 0.0;
  double peak_memory_mb = 0.0;        // getrusage max RSS
  double map_memory_mb = 0.0;         // the global map and every submap's grid
  double global_map_memory_mb = 0.0;  // the global map alone
  // Loop closure (zeros when off).
  bool loop_closure = false;
  size_t submaps = 0;
  size_t loop_candidates = 0;
  size_t loops_accepted = 0;
  size_t optimizations = 0;
  size_t map_rebuilds = 0;
  // CPU ms per scan given to the mapper spent choosing and matching loop
  // candidates (Mapper::loopSearchSeconds; part of cpu_ms_per_scan).
  double loop_search_ms_per_scan = 0.0;
};

// Median and 95th percentile of `values` (0 for none); nearest-rank.
double percentile(std::vector<double> values, double p);
// Throws std::runtime_error naming the file when it cannot be written.
void writeSummaryJson(const std::string& path, const RunSummary& s);

}  // namespace io
}  // namespace fuzzy_slam
