#include "fuzzy_slam/io/run_summary.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <stdexcept>

namespace fuzzy_slam {
namespace io {

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t rank = static_cast<size_t>(std::ceil(p / 100.0 * v.size()));
  return v[std::min(v.size() - 1, rank == 0 ? 0 : rank - 1)];
}

namespace {

std::string quoted(const std::string& s) {
  std::string o = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      o += '\\';
      o += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\u%04x", c);
      o += buf;
    } else {
      o += c;
    }
  }
  return o + "\"";
}

std::string number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.6g", v);
  return buf;
}

}  // namespace

void writeSummaryJson(const std::string& path, const RunSummary& s) {
  std::ofstream o(path);
  if (!o) throw std::runtime_error(path + ": cannot write");
  o << "{\n"
    << "  \"input\": " << quoted(s.input) << ",\n"
    << "  \"format\": " << quoted(s.format) << ",\n"
    << "  \"sensor_profile\": " << quoted(s.sensor_profile) << ",\n"
    << "  \"motion_model\": " << quoted(s.motion_model) << ",\n"
    << "  \"seed\": " << s.seed << ",\n"
    << "  \"scans_read\": " << s.scans_read << ",\n"
    << "  \"scans_used\": " << s.scans_used << ",\n"
    << "  \"scans_rejected\": " << s.scans_rejected << ",\n"
    << "  \"registration_failures\": " << s.registration_failures << ",\n"
    << "  \"scans_integrated\": " << s.scans_integrated << ",\n"
    << "  \"ms_per_scan_median\": " << number(s.ms_per_scan_median) << ",\n"
    << "  \"ms_per_scan_p95\": " << number(s.ms_per_scan_p95) << ",\n"
    << "  \"cpu_ms_per_scan\": " << number(s.cpu_ms_per_scan) << ",\n"
    << "  \"total_seconds\": " << number(s.total_seconds) << ",\n"
    << "  \"peak_memory_mb\": " << number(s.peak_memory_mb) << ",\n"
    << "  \"map_memory_mb\": " << number(s.map_memory_mb) << ",\n"
    << "  \"global_map_memory_mb\": " << number(s.global_map_memory_mb) << ",\n"
    << "  \"loop_closure\": " << (s.loop_closure ? "true" : "false") << ",\n"
    << "  \"submaps\": " << s.submaps << ",\n"
    << "  \"loop_candidates\": " << s.loop_candidates << ",\n"
    << "  \"loops_accepted\": " << s.loops_accepted << ",\n"
    << "  \"optimizations\": " << s.optimizations << ",\n"
    << "  \"map_rebuilds\": " << s.map_rebuilds << ",\n"
    << "  \"loop_search_ms_per_scan\": " << number(s.loop_search_ms_per_scan) << "\n"
    << "}\n";
  if (!o.flush()) throw std::runtime_error(path + ": write failed");
}

}  // namespace io
}  // namespace fuzzy_slam
