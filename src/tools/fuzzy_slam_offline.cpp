// fuzzy_slam_offline: runs the Mapper over a recorded log as fast as the
// machine allows and writes the trajectory, the maps and a summary.
//
//   fuzzy_slam_offline --input FILE --output DIR [--sensor PROFILE] [--seed N]
//                      [--param name=value ...] [--max-scans N] [--quiet]
//                      [--save-state FILE] [--load-state FILE [--initial-pose X,Y,THETA]]
//
// Exit codes: 0 done, 1 bad input log (message names file and line),
// 2 usage error or output not writable.
#include <malloc.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "fuzzy_slam/io/layer_images.h"
#include "fuzzy_slam/io/log_defaults.h"
#include "fuzzy_slam/io/log_reader.h"
#include "fuzzy_slam/io/loop_outputs.h"
#include "fuzzy_slam/io/map_server_files.h"
#include "fuzzy_slam/io/mapper_params.h"
#include "fuzzy_slam/io/occupancy_raster.h"
#include "fuzzy_slam/io/run_summary.h"
#include "fuzzy_slam/io/sensor_setup.h"
#include "fuzzy_slam/io/state_mapper.h"
#include "fuzzy_slam/io/tum_trajectory.h"
#include "fuzzy_slam/mapper.h"
#include "fuzzy_slam/scan_checks.h"

using namespace fuzzy_slam;

namespace {

constexpr int kExitInput = 1;
constexpr int kExitUsage = 2;

struct Args {
  std::string input, output, sensor;
  std::optional<uint64_t> seed;
  std::vector<std::pair<std::string, std::string>> params;
  size_t max_scans = 0;   // 0 = all
  size_t start_scan = 0;  // scans of the log skipped before mapping
  std::string save_state, load_state;
  std::optional<Pose2D> initial_pose;
  bool continue_log = false;
  size_t keep_every = 1;  // 1 = every scan
  bool quiet = false;
  bool no_odometry = false;
  io::LogReaderOptions reader;
};

const char* kUsage =
    "usage: fuzzy_slam_offline --input FILE --output DIR [options]\n"
    "  --input FILE         CARMEN log (.log, .gz), URG-04LX .dat(.gz), MRPT .rawlog or ROS .bag\n"
    "  --output DIR         created if needed; gets trajectory.tum, map.pgm, map.yaml,\n"
    "                       occupied.png, space.png, combined.png, summary.json and,\n"
    "                       when the log has odometry, odometry.tum (the laser by odometry);\n"
    "                       with loop_closure/enabled also loops.csv, loops.png and submaps.csv\n"
    "  --sensor PROFILE     auto, urg04lx, utm30lx, sick_lms, custom (default auto: from the\n"
    "                       first scans' angular step, field of view and range_max)\n"
    "  --seed N             seed of the registration (default 1)\n"
    "  --param NAME=VALUE   any mapper parameter (repeatable; --list-params shows them)\n"
    "  --no-odometry        ignore the log's odometry (default motion model then\n"
    "                       constant_velocity)\n"
    "  --max-scans N        stop after N scans\n"
    "  --start-scan N       skip the log's first N scans (read, not mapped)\n"
    "  --save-state FILE    write the whole mapping state at the end (to continue later)\n"
    "  --load-state FILE    continue mapping from a saved state: its options win over the\n"
    "                       command line's where they differ (they shaped the saved map);\n"
    "                       the log's first scans are placed in the saved map by the\n"
    "                       global search (with mapper/mode=localization: localize in it)\n"
    "  --initial-pose X,Y,THETA  ... or from this base pose (m, m, rad; map frame)\n"
    "  --continue-log       ... or the log continues the saved run's own (its odometry and\n"
    "                       time go on: the second part of the same log)\n"
    "  --keep-every N       map only every N-th scan of the log (harder, thinner logs)\n"
    "  --format F           auto, carmen, urg_dat, rawlog, rosbag (default auto)\n"
    "  --scan-topic T, --odom-topic T, --odom-frame F, --base-frame F   rosbag inputs\n"
    "  --quiet              no progress line\n"
    "  --list-params        print the parameter table (markdown) and exit\n";

[[noreturn]] void usageError(const std::string& msg) {
  std::cerr << "fuzzy_slam_offline: " << msg << "\n" << kUsage;
  std::exit(kExitUsage);
}

Args parseArgs(int argc, char** argv) {
  Args a;
  auto value = [&](int& i) -> std::string {
    if (i + 1 >= argc) usageError(std::string(argv[i]) + " needs a value");
    return argv[++i];
  };
  auto count = [&](const std::string& name, const std::string& v) -> uint64_t {
    char* end = nullptr;
    errno = 0;
    const unsigned long long n = std::strtoull(v.c_str(), &end, 10);
    if (v.empty() || v[0] == '-' || errno || *end)
      usageError(name + " needs a non-negative integer, got '" + v + "'");
    return n;
  };
  for (int i = 1; i < argc; ++i) {
    const std::string o = argv[i];
    if (o == "--input")
      a.input = value(i);
    else if (o == "--output")
      a.output = value(i);
    else if (o == "--sensor")
      a.sensor = value(i);
    else if (o == "--seed")
      a.seed = count(o, value(i));
    else if (o == "--max-scans")
      a.max_scans = count(o, value(i));
    else if (o == "--start-scan")
      a.start_scan = count(o, value(i));
    else if (o == "--save-state")
      a.save_state = value(i);
    else if (o == "--load-state")
      a.load_state = value(i);
    else if (o == "--continue-log")
      a.continue_log = true;
    else if (o == "--initial-pose") {
      const std::string v = value(i);
      double x, y, t;
      char end;
      if (std::sscanf(v.c_str(), "%lf,%lf,%lf%c", &x, &y, &t, &end) != 3 || !std::isfinite(x) ||
          !std::isfinite(y) || !std::isfinite(t))
        usageError("--initial-pose needs X,Y,THETA (three numbers), got '" + v + "'");
      a.initial_pose = Pose2D(x, y, t);
    } else if (o == "--keep-every") {
      a.keep_every = count(o, value(i));
      if (a.keep_every < 1) usageError("--keep-every needs N >= 1");
    } else if (o == "--param") {
      try {
        a.params.push_back(io::splitAssignment(value(i)));
      } catch (const std::invalid_argument& e) {
        usageError(std::string("--param ") + e.what());
      }
    } else if (o == "--quiet")
      a.quiet = true;
    else if (o == "--no-odometry")
      a.no_odometry = true;
    else if (o == "--format")
      a.reader.format = value(i);
    else if (o == "--scan-topic")
      a.reader.scan_topic = value(i);
    else if (o == "--odom-topic")
      a.reader.odom_topic = value(i);
    else if (o == "--odom-frame")
      a.reader.odom_frame = value(i);
    else if (o == "--base-frame")
      a.reader.base_frame = value(i);
    else if (o == "--list-params") {
      std::cout << io::mapperParamsMarkdown();
      std::exit(0);
    } else if (o == "--help" || o == "-h") {
      std::cout << kUsage;
      std::exit(0);
    } else
      usageError("unknown option '" + o + "'");
  }
  if (a.input.empty()) usageError("--input is required");
  if (a.output.empty()) usageError("--output is required");
  if ((a.initial_pose || a.continue_log) && a.load_state.empty())
    usageError("--initial-pose and --continue-log need --load-state");
  if (a.initial_pose && a.continue_log)
    usageError("--initial-pose and --continue-log exclude each other");
  return a;
}

// mkdir -p, then a probe file: fail before the run, not after it.
void prepareOutputDir(const std::string& dir) {
  std::string partial;
  for (size_t pos = 0; pos != std::string::npos;) {
    pos = dir.find('/', pos + 1);
    partial = dir.substr(0, pos);
    if (partial.empty()) continue;
    if (mkdir(partial.c_str(), 0777) != 0 && errno != EEXIST) {
      std::cerr << "fuzzy_slam_offline: cannot create output directory " << partial << ": "
                << std::strerror(errno) << "\n";
      std::exit(kExitUsage);
    }
  }
  struct stat st;
  if (stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) {
    std::cerr << "fuzzy_slam_offline: output " << dir << " is not a directory\n";
    std::exit(kExitUsage);
  }
  const std::string probe = dir + "/.fuzzy_slam_write_test";
  FILE* f = std::fopen(probe.c_str(), "w");
  if (!f) {
    std::cerr << "fuzzy_slam_offline: output directory " << dir
              << " is not writable: " << std::strerror(errno) << "\n";
    std::exit(kExitUsage);
  }
  std::fclose(f);
  std::remove(probe.c_str());
}

double cpuSeconds() {
  rusage u;
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

double peakMemoryMb() {
  rusage u;
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0;  // KiB on Linux
}

// Gives the pages of freed heap memory back to the system: the allocator keeps
// them, still resident, for small allocations, while a full-size image is a
// new mapping of its own.
void releaseFreedMemory() {
#ifdef __GLIBC__
  malloc_trim(0);
#endif
}

}  // namespace

int main(int argc, char** argv) {
  const Args args = parseArgs(argc, argv);
  prepareOutputDir(args.output);

  // The first scans decide the sensor profile and the no-return value
  // (sensor_setup.h, as in the nodelet); they are mapped like the rest after.
  std::unique_ptr<io::LogReader> reader;
  io::SensorProbe read_ahead;
  try {
    reader = io::openLog(args.input, args.reader);
    read_ahead = io::readSensorProbe(*reader, args.max_scans);
  } catch (const std::exception& e) {
    std::cerr << "fuzzy_slam_offline: " << e.what() << "\n";
    return kExitInput;
  }
  std::vector<io::LogRecord>& head = read_ahead.head;
  const std::vector<Scan>& probe = read_ahead.scans;
  if (head.empty()) {
    std::cerr << "fuzzy_slam_offline: " << args.input << ": no scans in the log\n";
    return kExitInput;
  }
  const bool use_odometry = reader->hasOdometry() && !args.no_odometry;

  // Defaults by log, then --sensor / --seed, then --param (last word wins).
  std::vector<std::pair<std::string, std::string>> params = {
      {"mapper/motion_model", io::defaultMotionModel(use_odometry)}};
  if (!args.sensor.empty()) params.push_back({"sensor/profile", args.sensor});
  if (args.seed) params.push_back({"mapper/seed", std::to_string(*args.seed)});
  params.insert(params.end(), args.params.begin(), args.params.end());
  io::SensorSetup setup;
  try {
    setup = io::setUpSensor(probe, params);
  } catch (const std::invalid_argument& e) {
    usageError(e.what());
  }
  std::unique_ptr<Mapper> loaded;
  if (!args.load_state.empty()) {
    try {
      loaded = io::loadMapperState(args.load_state, &setup.options);
    } catch (const io::StateFileError& e) {
      std::cerr << "fuzzy_slam_offline: " << e.what() << "\n";
      return kExitInput;
    }
    // The saved submaps and map were shaped by the state's options: they win,
    // but for those the run chooses (io::runChooses).
    for (const std::string& d : io::optionDifferences(loaded->options(), setup.options))
      std::cerr << "fuzzy_slam_offline: " << args.load_state
                << ": the state's option is used: " << d << "\n";
    const MapperMode mode = setup.options.mode;  // the run's choice, not the state's
    setup.options = loaded->options();
    if (mode == MapperMode::Localization || !args.continue_log)
      io::startFromState(*loaded, mode, args.initial_pose);
  }
  const MapperOptions& options = setup.options;
  std::unique_ptr<Mapper> owned = loaded ? std::move(loaded) : std::make_unique<Mapper>(options);
  Mapper& mapper = *owned;
  io::RunSummary summary;
  summary.input = args.input;
  summary.format = reader->format();
  summary.sensor_profile = options.sensor.name;
  summary.motion_model = toString(options.motion_model);
  summary.seed = options.seed;
  if (!probe.empty()) {
    const Scan& first = probe.front();
    summary.laser = {first.ranges.size(), first.angle_min, first.angle_increment,
                     first.range_min,     first.range_max, reader->geometrySource()};
  }
  summary.sensor.reason = setup.profile_reason;
  summary.sensor.range_min = options.sensor.range_min;
  summary.sensor.range_max = options.sensor.range_max;
  summary.sensor.no_return_found = setup.no_return.found;
  summary.sensor.no_return_low = setup.no_return.low;
  summary.sensor.no_return_high = setup.no_return.high;
  summary.sensor.no_return_reason = setup.no_return.reason;
  if (!args.quiet) {
    std::cerr << "fuzzy_slam_offline: " << setup.profileText() << "\n"
              << "fuzzy_slam_offline: " << setup.noReturnText() << "\n";
    if (!summary.laser.source.empty())
      std::cerr << "fuzzy_slam_offline: laser geometry " << summary.laser.source << "\n";
  }
  // Warnings go to stderr once, quiet or not, and into summary.json.
  auto warn = [&](const std::string& w) {
    std::cerr << "fuzzy_slam_offline: warning: " << w << "\n";
    summary.warnings.push_back(w);
  };
  size_t reader_warnings = 0;
  auto readerWarnings = [&]() {
    for (; reader_warnings < reader->warnings().size(); ++reader_warnings)
      warn(reader->warnings()[reader_warnings]);
  };
  readerWarnings();
  const std::string probe_fit = setup.fitWarning(setup.probe_fit);
  if (!probe_fit.empty()) warn(args.input + ": first scans: " + probe_fit);
  SensorInputFilter filter = setup.filter();

  std::vector<double> ms;
  // The log's own odometry as a laser trajectory: the no-SLAM baseline.
  std::vector<io::StampedPose2D> odometry;
  size_t rejected_shown = 0;
  QualityVerdict shown_verdict = QualityVerdict::Good;
  size_t quality_shown = 0;
  auto reject = [&](size_t line, const std::string& why) {
    ++summary.scans_rejected;
    ++summary.rejected_reasons[why];
    // Say why for the first few, count the rest (a log of bad scans must
    // not flood the terminal).
    if (++rejected_shown <= 10)
      std::cerr << "fuzzy_slam_offline: " << args.input << ":" << line << ": scan rejected: " << why
                << "\n";
  };
  size_t fed = 0;  // scans given to the mapper (all but those --keep-every skips)
  const bool progress = !args.quiet && isatty(STDERR_FILENO);
  const auto wall0 = std::chrono::steady_clock::now();
  const double cpu0 = cpuSeconds();
  auto last_progress = wall0;

  size_t from_head = 0;
  io::LogRecord record;
  auto nextRecord = [&]() {
    if (from_head < head.size()) {
      record = std::move(head[from_head++]);
      return true;
    }
    return (args.max_scans == 0 || summary.scans_read < args.max_scans) && reader->next(record);
  };
  try {
    while (nextRecord()) {
      ++summary.scans_read;
      readerWarnings();
      if (summary.scans_read <= args.start_scan) continue;
      if (args.keep_every > 1 && (summary.scans_read - 1) % args.keep_every != 0) continue;
      ++fed;
      if (record.odom)
        odometry.push_back({record.scan.stamp, record.odom->compose(record.scan.sensor_pose)});
      if (!record.rejected.empty()) {
        reject(record.line, record.rejected);
        continue;
      }
      filter.apply(record.scan);
      if (!use_odometry) record.odom.reset();
      const MapperResult r = mapper.addScan(record.scan, record.odom);
      ms.push_back(r.processing_ms);
      // Say when the self-check's verdict on the recent registrations worsens.
      const QualityReport recent = mapper.quality().recent();
      if (recent.verdict > shown_verdict && ++quality_shown <= 10)
        std::cerr << "fuzzy_slam_offline: " << args.input << ":" << record.line
                  << ": warning: tracking quality " << toString(recent.verdict) << ": "
                  << recent.reason << (mapper.deadReckoning() ? "; placing scans by odometry" : "")
                  << "\n";
      shown_verdict = recent.verdict;
      if (r.status == MapperResult::Status::Rejected) reject(record.line, r.message);
      if (progress) {
        const auto now = std::chrono::steady_clock::now();
        if (now - last_progress > std::chrono::milliseconds(250)) {
          last_progress = now;
          std::fprintf(stderr, "\r%zu scans, %zu failures, %.1f s   ", summary.scans_read,
                       mapper.registrationFailures(),
                       std::chrono::duration<double>(now - wall0).count());
        }
      }
    }
  } catch (const std::exception& e) {
    if (progress) std::fprintf(stderr, "\n");
    std::cerr << "fuzzy_slam_offline: " << e.what() << "\n";
    return kExitInput;
  }
  if (progress) std::fprintf(stderr, "\n");
  mapper.finish();  // the last submap's loops (loop closure)
  if (!args.save_state.empty()) {
    // Before the maps are written: they are then the map the state restores.
    try {
      io::saveMapperState(args.save_state, mapper);
    } catch (const io::StateFileError& e) {
      std::cerr << "fuzzy_slam_offline: " << e.what() << "\n";
      return kExitUsage;
    }
  }
  if (rejected_shown > 10)
    std::cerr << "fuzzy_slam_offline: " << summary.scans_rejected << " scans rejected in all\n";
  summary.sensor.no_return_readings = filter.noReturnReadings();
  summary.sensor.readings_valid = filter.fit().valid;
  summary.sensor.readings_beyond_range = filter.fit().beyond;
  // The whole run's fit, when the first scans did not already say so.
  const std::string run_fit = setup.fitWarning(filter.fit());
  if (probe_fit.empty() && !run_fit.empty()) warn(args.input + ": " + run_fit);

  summary.total_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  summary.cpu_ms_per_scan = 1e3 * (cpuSeconds() - cpu0) / std::max<size_t>(fed, 1);
  summary.scans_used = mapper.trajectory().size();
  summary.registration_failures = mapper.registrationFailures();
  summary.scans_integrated = mapper.scansIntegrated();
  summary.ms_per_scan_median = io::percentile(ms, 50);
  summary.ms_per_scan_p95 = io::percentile(ms, 95);
  if (!ms.empty()) {
    const auto slowest = std::max_element(ms.begin(), ms.end());
    summary.ms_per_scan_max = *slowest;
    summary.slowest_scan = static_cast<size_t>(slowest - ms.begin());
  }
  const SubmapGraph& graph = mapper.submapGraph();
  summary.global_map_memory_mb = mapper.map().memoryBytes() / (1024.0 * 1024.0);
  summary.map_memory_mb =
      summary.global_map_memory_mb +
      (options.loop_closure.enabled ? graph.memoryBytes() : mapper.keptScansBytes()) /
          (1024.0 * 1024.0);
  summary.loop_closure = options.loop_closure.enabled;
  summary.submaps = graph.submaps().size();
  summary.loop_candidates = graph.loopCandidates().size();
  summary.loops_accepted = graph.poseGraph().loopEdgeCount();
  summary.optimizations = graph.optimizations();
  summary.map_rebuilds = graph.renders();
  summary.map_rebuild_scans = graph.scansRendered();
  summary.quality_limits = options.quality;
  summary.quality = mapper.quality().worst();
  summary.quality_total = mapper.quality().total();
  summary.scans_dead_reckoned = mapper.scansDeadReckoned();
  // Said even with --quiet: a run that went wrong must not pass unnoticed.
  if (summary.quality.verdict != QualityVerdict::Good)
    warn("tracking quality " + toString(summary.quality.verdict) + ": " + summary.quality.reason +
         (summary.scans_dead_reckoned > 0 ? "; " + std::to_string(summary.scans_dead_reckoned) +
                                                " scans placed by odometry alone"
                                          : std::string()) +
         " (summary.json: quality)");
  summary.loop_search_ms_per_scan = 1e3 * graph.loopSearchSeconds() / std::max<size_t>(fed, 1);

  try {
    std::vector<io::StampedPose2D> laser;
    laser.reserve(mapper.trajectory().size());
    for (const auto& t : mapper.localizing() ? mapper.localizedPath() : mapper.trajectory())
      laser.push_back({t.stamp, t.laser_pose});
    io::writeTum(args.output + "/trajectory.tum", laser);
    if (!odometry.empty()) io::writeTum(args.output + "/odometry.tum", odometry);
    const bool loops = options.loop_closure.enabled;
    if (loops) {
      io::writeLoopsCsv(args.output + "/loops.csv", mapper);
      io::writeSubmapsCsv(args.output + "/submaps.csv", mapper);
    }
    // The images need only the map and the graph's poses: the mapper (its
    // kept scans, matching layers and working buffers) goes first, so that
    // the full-size images do not come on top of it.
    const FuzzyGrid map = mapper.map().copy();  // shares the tiles
    const OccupancyRule rule = mapper.options().occupancy;
    const io::LoopDrawing drawing = loops ? io::loopDrawing(mapper) : io::LoopDrawing();
    owned.reset();
    releaseFreedMemory();
    io::writeMapServer(args.output + "/map.yaml", io::occupancyFrom(map, rule));
    io::writeLayerPng(args.output + "/occupied.png", map, Layer::Occupied);
    io::writeLayerPng(args.output + "/space.png", map, Layer::Space);
    io::writeLayerPng(args.output + "/combined.png", map, Layer::Combined);
    if (loops) io::writeLoopsPng(args.output + "/loops.png", map, drawing);
    summary.peak_memory_mb = peakMemoryMb();
    io::writeSummaryJson(args.output + "/summary.json", summary);
  } catch (const std::exception& e) {
    std::cerr << "fuzzy_slam_offline: " << e.what() << "\n";
    return kExitUsage;
  }
  if (!args.quiet) {
    std::fprintf(stderr,
                 "%zu scans read, %zu used, %zu rejected, %zu registration failures; "
                 "%.2f ms/scan median, %.2f p95, %.2f CPU ms/scan; %.1f s; peak %.0f MB\n",
                 summary.scans_read, summary.scans_used, summary.scans_rejected,
                 summary.registration_failures, summary.ms_per_scan_median, summary.ms_per_scan_p95,
                 summary.cpu_ms_per_scan, summary.total_seconds, summary.peak_memory_mb);
    if (summary.loop_closure)
      std::fprintf(stderr,
                   "loop closure: %zu submaps, %zu candidates, %zu accepted, %zu optimizations, "
                   "%zu map rebuilds (%zu scans drawn)\n",
                   summary.submaps, summary.loop_candidates, summary.loops_accepted,
                   summary.optimizations, summary.map_rebuilds, summary.map_rebuild_scans);
  }
  return 0;
}
