#include "fuzzy_slam/io/run_summary.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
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

std::string figuresJson(const QualityFigures& f) {
  std::ostringstream o;
  o << "{\"registrations\": " << f.registrations << ", \"failed\": " << f.failed
    << ", \"weak\": " << f.weak << ", \"implausible\": " << f.implausible
    << ", \"refused\": " << f.refused << ", \"reacquired\": " << f.reacquired
    << ", \"reanchored\": " << f.reanchored << "}";
  return o.str();
}

// "quality": the verdict, what it rests on, the figures and the limits.
std::string qualityJson(const RunSummary& s) {
  const QualityOptions& l = s.quality_limits;
  std::ostringstream o;
  o << "  \"quality\": {\n"
    << "    \"verdict\": " << quoted(toString(s.quality.verdict)) << ",\n"
    << "    \"reason\": " << quoted(s.quality.reason) << ",\n"
    << "    \"worst_window\": " << figuresJson(s.quality.figures) << ",\n"
    << "    \"run\": " << figuresJson(s.quality_total) << ",\n"
    << "    \"scans_dead_reckoned\": " << s.scans_dead_reckoned << ",\n"
    << "    \"limits\": {\"window\": " << l.window << ", \"min_registrations\": " << l.min_attempts
    << ", \"weak_score\": " << number(l.weak_score)
    << ", \"warn_failed\": " << number(l.warn_failed)
    << ", \"fail_failed\": " << number(l.fail_failed) << ", \"warn_weak\": " << number(l.warn_weak)
    << ", \"fail_weak\": " << number(l.fail_weak)
    << ", \"warn_implausible\": " << number(l.warn_implausible) << "}\n"
    << "  }";
  return o.str();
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
    << "  \"ms_per_scan_max\": " << number(s.ms_per_scan_max) << ",\n"
    << "  \"slowest_scan\": " << s.slowest_scan << ",\n"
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
    << "  \"map_rebuild_scans\": " << s.map_rebuild_scans << ",\n"
    << "  \"loop_search_ms_per_scan\": " << number(s.loop_search_ms_per_scan) << ",\n";
  o << "  \"rejected_reasons\": {";
  const char* sep = "";
  for (const auto& [why, count] : s.rejected_reasons) {
    o << sep << "\n    " << quoted(why) << ": " << count;
    sep = ",";
  }
  o << (s.rejected_reasons.empty() ? "" : "\n  ") << "},\n";
  const RunSummary::Laser& l = s.laser;
  o << "  \"laser\": {\n"
    << "    \"beams\": " << l.beams << ",\n"
    << "    \"angle_min\": " << number(l.angle_min) << ",\n"
    << "    \"angle_increment\": " << number(l.angle_increment) << ",\n"
    << "    \"range_min\": " << number(l.range_min) << ",\n"
    << "    \"range_max\": " << number(l.range_max) << ",\n"
    << "    \"source\": " << quoted(l.source) << "\n"
    << "  },\n";
  const RunSummary::Sensor& e = s.sensor;
  const double share = e.readings_valid ? double(e.readings_beyond_range) / e.readings_valid : 0.0;
  o << "  \"sensor\": {\n"
    << "    \"profile\": " << quoted(s.sensor_profile) << ",\n"
    << "    \"reason\": " << quoted(e.reason) << ",\n"
    << "    \"range_min\": " << number(e.range_min) << ",\n"
    << "    \"range_max\": " << number(e.range_max) << ",\n"
    << "    \"no_return\": {\"found\": " << (e.no_return_found ? "true" : "false")
    << ", \"low\": " << number(e.no_return_low) << ", \"high\": " << number(e.no_return_high)
    << ", \"readings\": " << e.no_return_readings << ", \"reason\": " << quoted(e.no_return_reason)
    << "},\n"
    << "    \"readings_valid\": " << e.readings_valid << ",\n"
    << "    \"readings_beyond_range\": " << e.readings_beyond_range << ",\n"
    << "    \"share_beyond_range\": " << number(share) << "\n"
    << "  },\n";
  o << qualityJson(s) << ",\n";
  o << "  \"warnings\": [";
  sep = "";
  for (const auto& w : s.warnings) {
    o << sep << "\n    " << quoted(w);
    sep = ",";
  }
  o << (s.warnings.empty() ? "" : "\n  ") << "]\n"
    << "}\n";
  if (!o.flush()) throw std::runtime_error(path + ": write failed");
}

}  // namespace io
}  // namespace fuzzy_slam
