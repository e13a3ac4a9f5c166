// fuzzy_registration_check: how well one scan registers against a map built
// at the reference poses, without the feedback of a SLAM run (where an error
// goes into the map and chaotically changes every later scan). Builds the
// global fuzzy map from every scan of a log placed at its reference pose,
// then registers every N-th scan from its reference pose moved by a random
// offset, and prints the error statistics (rms, and the mean error in the
// sensor frame: a bias).
//
// With --neighbours W the map holds only the W scans either side of the one
// registered, itself left out: how well the reference agrees with its own
// scans. --method icp registers with MRPT's ICP (point to point, mrpt::slam::
// CICP) on the same neighbours' hit points instead of our fuzzy registration:
// an independent method, so that a deviation both methods find in the same
// direction is the reference's, not one method's. --poses writes every
// registered pose (TUM, in the reference's frame: --reference-frame).
// With --other-passes N the map holds the scans more than N scans before or
// after the one registered and within 5 m of it: the other times the robot
// passed there. A reference that is consistent from pass to pass registers
// there as well as against its neighbours; one whose passes disagree (what
// loop closure corrects) moves.
//
//   fuzzy_registration_check --input LOG --reference FILE [--reference-frame laser|base]
//       [--every N] [--perturb XY,THETA_DEG] [--seed N] [--sensor PROFILE]
//       [--neighbours W | --other-passes N] [--method fuzzy|icp] [--poses FILE]
//       [--param name=value ...]
//
// FILE: TUM ("t x y z qx qy qz qw") or MRPT ground truth ("t x y theta") lines.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "fuzzy_slam/fuzzy_grid.h"
#include "fuzzy_slam/io/log_reader.h"
#include "fuzzy_slam/io/mapper_params.h"
#include "fuzzy_slam/io/tum_trajectory.h"
#include "fuzzy_slam/local_map_builder.h"
#include "fuzzy_slam/mapper.h"
#include "fuzzy_slam/scan_checks.h"
#include "fuzzy_slam/scan_registration.h"

#include <mrpt/maps/CSimplePointsMap.h>
#include <mrpt/poses/CPose2D.h>
#include <mrpt/poses/CPosePDF.h>
#include <mrpt/slam/CICP.h>

using namespace fuzzy_slam;

namespace {

[[noreturn]] void usage(const std::string& why) {
  std::cerr << "fuzzy_registration_check: " << why
            << "\nusage: fuzzy_registration_check --input LOG --reference FILE "
               "[--reference-frame laser|base] [--every N] [--perturb XY,THETA_DEG] [--seed N] "
               "[--sensor PROFILE] [--neighbours W | --other-passes N] [--method fuzzy|icp] "
               "[--poses FILE] "
               "[--param name=value ...]\n";
  std::exit(2);
}

struct StampedPose {
  double t;
  Pose2D p;
};

// TUM or MRPT ground-truth lines; '#' and '%' start comments.
std::vector<StampedPose> readReference(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::vector<StampedPose> out;
  std::string line;
  for (size_t n = 1; std::getline(in, line); ++n) {
    if (line.empty() || line[0] == '#' || line[0] == '%') continue;
    std::istringstream s(line);
    std::vector<double> v;
    for (double x; s >> x;) v.push_back(x);
    if (v.size() == 4)
      out.push_back({v[0], Pose2D(v[1], v[2], v[3])});
    else if (v.size() == 8)
      out.push_back({v[0], Pose2D(v[1], v[2], 2 * std::atan2(v[6], v[7]))});
    else
      throw std::runtime_error(path + ":" + std::to_string(n) + ": expected 4 or 8 numbers");
  }
  if (out.empty()) throw std::runtime_error(path + ": no poses");
  return out;
}

// The reference pose nearest in time, if within max_dt.
const StampedPose* nearest(const std::vector<StampedPose>& ref, double t, double max_dt) {
  auto it = std::lower_bound(ref.begin(), ref.end(), t,
                             [](const StampedPose& a, double b) { return a.t < b; });
  const StampedPose* best = nullptr;
  if (it != ref.end()) best = &*it;
  if (it != ref.begin() && (!best || t - (it - 1)->t < best->t - t)) best = &*(it - 1);
  return best && std::abs(best->t - t) <= max_dt ? best : nullptr;
}

// MRPT's ICP of `points` (sensor frame) against `map` from `start`; nullopt
// when it does not converge onto enough of the map.
std::optional<Pose2D> icpRegister(const std::vector<WeightedPoint>& points,
                                  const mrpt::maps::CSimplePointsMap& map, const Pose2D& start) {
  if (map.size() < 10) return std::nullopt;  // no other pass here
  mrpt::maps::CSimplePointsMap scan;
  for (const WeightedPoint& wp : points) scan.insertPoint(wp.p.x, wp.p.y, 0.f);
  mrpt::slam::CICP icp;
  icp.options.maxIterations = 200;
  // Pairing distance shrinking from 0.3 m to 0.02 m: wider than any offset
  // --perturb makes, and as fine as the sensors' noise.
  icp.options.thresholdDist = 0.3;
  icp.options.thresholdAng = 0.5 * M_PI / 180;
  icp.options.smallestThresholdDist = 0.02;
  mrpt::slam::CICP::TReturnInfo info;
  const auto pdf =
      icp.Align(&map, &scan, mrpt::poses::CPose2D(start.x, start.y, start.theta), info);
  // Goodness: the fraction of points paired at the end.
  if (info.goodness < 0.5) return std::nullopt;
  const mrpt::poses::CPose2D p = pdf->getMeanVal();
  return Pose2D(p.x(), p.y(), p.phi());
}

}  // namespace

int main(int argc, char** argv) {
  std::string input, reference, frame = "laser", sensor, method = "fuzzy", poses_path;
  int every = 5, neighbours = 0, other_passes = 0;
  double perturb_xy = 0.08, perturb_theta = 1.7 * M_PI / 180;
  uint64_t seed = 1;
  std::vector<std::pair<std::string, std::string>> params;
  for (int i = 1; i < argc; ++i) {
    const std::string o = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage(o + " needs a value");
      return argv[++i];
    };
    try {
      if (o == "--input")
        input = value();
      else if (o == "--reference")
        reference = value();
      else if (o == "--reference-frame")
        frame = value();
      else if (o == "--every")
        every = std::stoi(value());
      else if (o == "--seed")
        seed = std::stoull(value());
      else if (o == "--sensor")
        sensor = value();
      else if (o == "--neighbours")
        neighbours = std::stoi(value());
      else if (o == "--other-passes")
        other_passes = std::stoi(value());
      else if (o == "--method")
        method = value();
      else if (o == "--poses")
        poses_path = value();
      else if (o == "--param")
        params.push_back(io::splitAssignment(value()));
      else if (o == "--perturb") {
        const std::string v = value();
        const size_t comma = v.find(',');
        if (comma == std::string::npos) usage("--perturb wants XY,THETA_DEG");
        perturb_xy = std::stod(v.substr(0, comma));
        perturb_theta = std::stod(v.substr(comma + 1)) * M_PI / 180;
      } else
        usage("unknown option " + o);
    } catch (const std::logic_error& e) {
      usage(o + ": " + e.what());
    }
  }
  if (input.empty() || reference.empty()) usage("--input and --reference are required");
  if (frame != "laser" && frame != "base") usage("--reference-frame is laser or base");
  if (every < 1) usage("--every must be >= 1");
  if (neighbours < 0 || other_passes < 0) usage("--neighbours and --other-passes must be >= 0");
  if (neighbours > 0 && other_passes > 0) usage("--neighbours or --other-passes, not both");
  if (method != "fuzzy" && method != "icp") usage("--method is fuzzy or icp");
  try {
    const std::vector<StampedPose> ref = readReference(reference);
    auto reader = io::openLog(input, io::LogReaderOptions());
    std::vector<io::LogRecord> records;
    for (io::LogRecord r; reader->next(r);)
      if (r.rejected.empty()) records.push_back(r);
    if (records.empty()) throw std::runtime_error(input + ": no scans");
    std::vector<std::pair<std::string, std::string>> all = {
        {"sensor/profile", sensor.empty() || sensor == kAutoSensorProfile
                               ? identifySensor(records[0].scan).profile
                               : sensor}};
    all.insert(all.end(), params.begin(), params.end());
    MapperOptions options;
    io::applyParams(options, all);
    for (io::LogRecord& r : records) applyRatedRange(r.scan, options.sensor);  // as the mapper

    // Every scan at its reference laser pose.
    const LocalMapBuilder builder(ConfidenceModel(options.sensor), options.local_map);
    std::vector<std::pair<size_t, Pose2D>> placed;
    for (size_t k = 0; k < records.size(); ++k) {
      const StampedPose* r = nearest(ref, records[k].scan.stamp, 0.02);
      if (!r) continue;
      placed.emplace_back(k, frame == "base" ? r->p.compose(records[k].scan.sensor_pose) : r->p);
    }
    if (placed.empty()) throw std::runtime_error("no scan has a reference pose within 0.02 s");
    if (!poses_path.empty() && !std::ofstream(poses_path))  // before the work, not after
      throw std::runtime_error(poses_path + ": cannot write");
    std::vector<io::StampedPose2D> registered;

    // The map scan i registers against: every scan (built once), its
    // neighbours without itself, or the other passes.
    FuzzyGrid grid(options.local_map.resolution, options.unknown_level,
                   hitPositionsFor(options.registration));
    mrpt::maps::CSimplePointsMap cloud;
    LocalFuzzyMap local;
    constexpr double kOtherPassRadius = 5.0;  // m
    auto inMap = [&](size_t i, size_t j) {
      const size_t d = i > j ? i - j : j - i;
      if (neighbours > 0) return d > 0 && d <= static_cast<size_t>(neighbours);
      if (other_passes > 0)
        return d > static_cast<size_t>(other_passes) &&
               std::hypot(placed[i].second.x - placed[j].second.x,
                          placed[i].second.y - placed[j].second.y) <= kOtherPassRadius;
      return true;
    };
    auto buildMap = [&](size_t i) {
      grid.clear();
      cloud.clear();
      for (size_t j = 0; j < placed.size(); ++j) {
        if (!inMap(i, j)) continue;
        const auto& [k, pose] = placed[j];
        if (method == "icp") {
          for (const WeightedPoint& wp : builder.hitPoints(records[k].scan)) {
            const Point2D q = pose.transform(wp.p);
            cloud.insertPoint(q.x, q.y, 0.f);
          }
        } else {
          builder.build(records[k].scan, pose, local);
          grid.integrate(local);
        }
      }
    };
    const bool per_scan = neighbours > 0 || other_passes > 0;
    if (!per_scan) buildMap(0);

    const ScanRegistration registration(options.registration);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    double se = 0, st = 0, mx = 0, my = 0, mt = 0;
    size_t n = 0, failed = 0;
    for (size_t i = 0; i < placed.size(); i += every) {
      const auto& [k, truth] = placed[i];
      if (per_scan) buildMap(i);
      const Pose2D start(truth.x + perturb_xy * u(rng), truth.y + perturb_xy * u(rng),
                         truth.theta + perturb_theta * u(rng));
      const std::vector<WeightedPoint> points = builder.hitPoints(records[k].scan);
      std::optional<Pose2D> found;
      if (method == "icp") {
        found = icpRegister(points, cloud, start);
      } else {
        const RegistrationResult r = registration.registerScan(points, grid, start, seed + k);
        if (r.ok) found = r.pose;
      }
      if (!found) {
        ++failed;
        continue;
      }
      // In the reference's frame, to compare with it.
      registered.push_back(
          {records[k].scan.stamp,
           frame == "base" ? found->compose(records[k].scan.sensor_pose.inverse()) : *found});
      const Pose2D e = truth.between(*found);
      se += e.x * e.x + e.y * e.y, st += e.theta * e.theta;
      mx += e.x, my += e.y, mt += e.theta;
      ++n;
    }
    if (n == 0) throw std::runtime_error("every registration failed");
    if (!poses_path.empty()) io::writeTum(poses_path, registered);
    std::printf(
        "scans mapped %zu, registered %zu, failed %zu\n"
        "rms error %.4f m, %.4f deg\n"
        "mean error in the sensor frame (bias) x %.4f m, y %.4f m, theta %.4f deg\n",
        placed.size(), n, failed, std::sqrt(se / n), std::sqrt(st / n) * 180 / M_PI, mx / n, my / n,
        mt / n * 180 / M_PI);
  } catch (const std::exception& e) {
    std::cerr << "fuzzy_registration_check: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
