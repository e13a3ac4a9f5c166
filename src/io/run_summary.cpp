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
    << "  \"cpu_ms_per_scan\": " << number(s.cpu_ms_per_scan) << ",\n"
    << "  \"total_seconds\": " << number(s.total_seconds) << ",\n"
    << "  \"peak_memory_mb\": " << number(s.peak_memory_mb) << ",\n"
    << "  \"map_memory_mb\": " << number(s.map_memory_mb) << ",\n"
    << "  \"loop_closure\": " << (s.loop_closure ? "true" : "false") << ",\n"
    << "  \"submaps\": " << s.submaps << ",\n"
    << "  \"loop_candidates\": " << s.loop_candidates << ",\n"
    << "  \"loops_accepted\": " << s.loops_accepted << ",\n"
    << "  \"optimizations\": " << s.optimizations << ",\n"
    << "  \"map_rebuilds\": " << s.map_rebuilds << ",\n"
    << qualityJson(s) << "\n"
    << "}\n";
  if (!o.flush()) throw std::runtime_error(path + ": write failed");
}

}  // namespace io
}  // namespace fuzzy_slam
