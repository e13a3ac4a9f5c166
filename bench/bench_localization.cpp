// Localization benchmark of issue 21: map log A, freeze the map
// (Mapper::startLocalization), then localize log B from an unknown pose,
// once per start scan: scans until relocalized, CPU per scan, the localized
// laser poses (TUM) for scoring against a reference (bench/run_localization.py).
// Until the state file is merged, A is mapped in the same process; with it,
// this becomes --load-state + mapper/mode localization.
//
//   bench_localization --map A --localize B --output DIR [--starts 0,3000,...]
//                      [--scans N] [--param name=value]...
#include <sys/resource.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "fuzzy_slam/io/log_defaults.h"
#include "fuzzy_slam/io/log_reader.h"
#include "fuzzy_slam/io/sensor_setup.h"
#include "fuzzy_slam/io/tum_trajectory.h"
#include "fuzzy_slam/mapper.h"

using namespace fuzzy_slam;

namespace {
double cpuSeconds() {
  rusage u;
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

[[noreturn]] void usage(const std::string& why) {
  std::cerr << "bench_localization: " << why
            << "\nusage: bench_localization --map A --localize B --output DIR "
               "[--starts S1,S2,...] [--scans N] [--param name=value]... [--verbose]\n";
  std::exit(2);
}

// Feeds the scans of `path` (from record `skip` on, at most `count`, 0: all)
// to `feed(record)`; the sensor setup of `options` applies to them.
template <class Feed>
size_t feedLog(const std::string& path, const io::SensorSetup& setup, size_t skip, size_t count,
               Feed&& feed) {
  auto reader = io::openLog(path);
  SensorInputFilter filter = setup.filter();
  io::LogRecord rec;
  size_t read = 0, fed = 0;
  while ((count == 0 || fed < count) && reader->next(rec)) {
    if (read++ < skip) continue;
    if (!rec.rejected.empty()) continue;
    filter.apply(rec.scan);
    feed(rec);
    ++fed;
  }
  return fed;
}
}  // namespace

int main(int argc, char** argv) {
  std::string map_log, loc_log, out;
  std::vector<size_t> starts{0};
  size_t scans = 0;
  bool verbose = false;  // every scan's state and message on stderr
  std::vector<std::pair<std::string, std::string>> params;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage(a + " needs a value");
      return argv[++i];
    };
    if (a == "--map") {
      map_log = value();
    } else if (a == "--localize") {
      loc_log = value();
    } else if (a == "--output") {
      out = value();
    } else if (a == "--verbose") {
      verbose = true;
    } else if (a == "--scans") {
      scans = std::stoul(value());
    } else if (a == "--starts") {
      starts.clear();
      std::stringstream ss(value());
      for (std::string s; std::getline(ss, s, ',');) starts.push_back(std::stoul(s));
    } else if (a == "--param") {
      const std::string kv = value();
      const auto eq = kv.find('=');
      if (eq == std::string::npos) usage("--param needs name=value");
      params.push_back({kv.substr(0, eq), kv.substr(eq + 1)});
    } else {
      usage("unknown option " + a);
    }
  }
  if (map_log.empty() || loc_log.empty() || out.empty()) usage("--map, --localize, --output");
  std::filesystem::create_directories(out);  // before the minutes of mapping, not after

  // The sensor setup of log A, as the offline runner makes it.
  auto probe_reader = io::openLog(map_log);
  const io::SensorProbe probe = io::readSensorProbe(*probe_reader);
  std::vector<std::pair<std::string, std::string>> all = {
      {"mapper/motion_model", io::defaultMotionModel(probe_reader->hasOdometry())}};
  all.insert(all.end(), params.begin(), params.end());
  const io::SensorSetup setup = io::setUpSensor(probe.scans, all);

  // 1. Map A.
  Mapper mapper(setup.options);
  double cpu0 = cpuSeconds();
  const size_t mapped = feedLog(map_log, setup, 0, 0,
                                [&](const io::LogRecord& r) { mapper.addScan(r.scan, r.odom); });
  mapper.finish();
  const double map_cpu_ms = 1e3 * (cpuSeconds() - cpu0) / std::max<size_t>(mapped, 1);
  {
    std::vector<io::StampedPose2D> laser;
    for (const auto& t : mapper.trajectory()) laser.push_back({t.stamp, t.laser_pose});
    io::writeTum(out + "/mapping.tum", laser);
  }
  std::printf("mapping: %zu scans, %.2f CPU ms/scan, map %.1f MB\n", mapped, map_cpu_ms,
              mapper.map().memoryBytes() / 1048576.0);
  std::fflush(stdout);

  // 2. Localize B from each start, from an unknown pose.
  std::ofstream csv(out + "/localization.csv");
  csv << "start,scans,scans_to_relocalize,relocalize_cpu_ms,cpu_ms_per_scan,localized,"
         "relocalizing,lost,relocalizations,tracking_cpu_ms_per_scan,relocalize_max_cpu_ms\n";
  for (const size_t start : starts) {
    mapper.startLocalization();
    std::vector<io::StampedPose2D> laser;
    long first = -1;
    size_t n = 0, localized = 0, relocalizing = 0, lost = 0, relocalizations = 0;
    double reloc_cpu = 0.0, tracking_cpu = 0.0, reloc_max = 0.0;
    cpu0 = cpuSeconds();
    feedLog(loc_log, setup, start, scans, [&](const io::LogRecord& r) {
      const double c0 = cpuSeconds();
      const MapperResult res = mapper.addScan(r.scan, r.odom);
      const double used = cpuSeconds() - c0;
      (first < 0 ? reloc_cpu : tracking_cpu) += used;
      if (first < 0) reloc_max = std::max(reloc_max, used);
      relocalizations += res.relocalized;
      if (verbose)
        std::fprintf(stderr, "%zu %s %.0f ms, %d bounds, %.2f MB held: %s\n", start + n,
                     toString(res.localization).c_str(), 1e3 * (cpuSeconds() - c0),
                     res.relocalized || res.localization != LocalizationState::Localized
                         ? res.registration.evaluations
                         : 0,
                     mapper.relocalizationBytes() / 1048576.0, res.message.c_str());
      switch (res.localization) {
        case LocalizationState::Localized:
          ++localized;
          if (first < 0) first = static_cast<long>(n);
          laser.push_back({r.scan.stamp, res.laser_pose});
          break;
        case LocalizationState::Relocalizing:
          ++relocalizing;
          break;
        default:
          ++lost;
      }
      ++n;
    });
    const double cpu_ms = 1e3 * (cpuSeconds() - cpu0) / std::max<size_t>(n, 1);
    io::writeTum(out + "/localized_" + std::to_string(start) + ".tum", laser);
    csv << start << "," << n << "," << (first < 0 ? -1 : first + 1) << "," << 1e3 * reloc_cpu << ","
        << cpu_ms << "," << localized << "," << relocalizing << "," << lost << ","
        << relocalizations << ","
        << 1e3 * tracking_cpu / std::max<size_t>(n - (first < 0 ? n : first), 1) << ","
        << 1e3 * reloc_max << "\n";
    std::printf(
        "start %zu: %zu scans; relocalized after %ld scans (%.0f CPU ms); %.2f CPU ms/scan; "
        "%zu localized, %zu relocalizing, %zu lost; %zu relocalizations; %s\n",
        start, n, first < 0 ? -1 : first + 1, 1e3 * reloc_cpu, cpu_ms, localized, relocalizing,
        lost, relocalizations, mapper.localizationReason().c_str());
    std::fflush(stdout);
  }
  return 0;
}
