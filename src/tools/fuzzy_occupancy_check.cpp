// fuzzy_occupancy_check: how well a run's ternary map (map.pgm) shows what
// its own laser saw. A counting grid is built, independently of the mapper's
// code, from the log's scans placed at the run's poses (DIR/trajectory.tum,
// laser poses), so the figures judge the map's rendering, not the trajectory:
// every valid reading adds a hit to the cell holding its end point and a
// pass-through to each cell its beam crosses before it (a grid traversal from
// the laser to the end point); no-return readings add nothing. The scans are
// the readers' ones as the mapper saw them: the sensor profile's rated range
// (applyRatedRange), and, where the mapper deskews, the turn during the sweep
// folded in at the run's own turn rate.
//
// A cell is an obstacle where hits / (hits + pass-throughs) >= 0.5 with >= 3
// hits, and counted free where that ratio is below 0.5 with >= 3 readings.
// Printed: the share of the obstacle cells that map.pgm marks occupied within
// one cell (the cell or one of its 8 neighbours), else free or unknown by the
// cell itself; and the share of map.pgm's occupied cells on counted free
// space with no obstacle cell within one cell (phantom obstacles); and the
// share of the counted free cells that map.pgm marks free.
//
//   fuzzy_occupancy_check --input LOG --run DIR [--sensor PROFILE] [--param name=value ...]
//                         [--image FILE.png]
//
// --image draws the obstacle cells as map.pgm classed them (green occupied,
// orange unknown, red free) and the phantom obstacles (blue) over the map.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <unordered_map>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "fuzzy_slam/io/log_reader.h"
#include "fuzzy_slam/io/map_server_files.h"
#include "fuzzy_slam/io/mapper_params.h"
#include "fuzzy_slam/io/sensor_setup.h"
#include "fuzzy_slam/io/tum_trajectory.h"
#include "fuzzy_slam/mapper.h"
#include "fuzzy_slam/scan_deskew.h"

using namespace fuzzy_slam;

namespace {

[[noreturn]] void usage(const std::string& why) {
  std::cerr << "fuzzy_occupancy_check: " << why
            << "\nusage: fuzzy_occupancy_check --input LOG --run DIR [--sensor PROFILE] "
               "[--param name=value ...] [--image FILE.png]\n";
  std::exit(2);
}

struct Counts {
  uint32_t hits = 0, passes = 0;
};

// The counting grid: cell (i, j) covers [i*res, (i+1)*res) x [j*res, (j+1)*res),
// the mapper's lattice.
class CountingGrid {
 public:
  explicit CountingGrid(double res) : res_(res) {}
  int index(double v) const { return static_cast<int>(std::floor(v / res_)); }
  Counts& at(int i, int j) { return cells_[key(i, j)]; }
  Counts get(int i, int j) const {
    auto it = cells_.find(key(i, j));
    return it == cells_.end() ? Counts() : it->second;
  }
  // Pass-throughs along the segment from (x0, y0) to (x1, y1), a hit at its end.
  void addReading(double x0, double y0, double x1, double y1) {
    int i = index(x0), j = index(y0);
    const int ie = index(x1), je = index(y1);
    const double dx = x1 - x0, dy = y1 - y0;
    const int si = dx > 0 ? 1 : -1, sj = dy > 0 ? 1 : -1;
    const double inf = std::numeric_limits<double>::infinity();
    const double tdx = dx != 0 ? res_ / std::abs(dx) : inf,
                 tdy = dy != 0 ? res_ / std::abs(dy) : inf;
    double tx = dx != 0 ? (si > 0 ? (i + 1) * res_ - x0 : x0 - i * res_) / std::abs(dx) : inf;
    double ty = dy != 0 ? (sj > 0 ? (j + 1) * res_ - y0 : y0 - j * res_) / std::abs(dy) : inf;
    // At most the cells the segment can cross (guards against rounding at the end).
    for (int n = std::abs(ie - i) + std::abs(je - j); n > 0 && (i != ie || j != je); --n) {
      ++at(i, j).passes;
      if (tx < ty)
        tx += tdx, i += si;
      else
        ty += tdy, j += sj;
    }
    ++at(ie, je).hits;
  }
  template <typename Fn>
  void forEach(Fn&& fn) const {
    for (const auto& [k, c] : cells_)
      fn(static_cast<int>(k >> 32), static_cast<int32_t>(k & 0xffffffff), c);
  }

 private:
  static int64_t key(int i, int j) {
    return (static_cast<int64_t>(i) << 32) ^ static_cast<uint32_t>(j);
  }
  double res_;
  std::unordered_map<int64_t, Counts> cells_;
};

bool obstacle(const Counts& c) {
  return c.hits >= 3 && 2 * c.hits >= c.hits + c.passes;
}
bool countedFree(const Counts& c) {
  return c.hits + c.passes >= 3 && 2 * c.hits < c.hits + c.passes;
}

}  // namespace

int main(int argc, char** argv) {
  std::string input, run, sensor, image;
  std::vector<std::pair<std::string, std::string>> params;
  for (int i = 1; i < argc; ++i) {
    const std::string o = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage(o + " needs a value");
      return argv[++i];
    };
    if (o == "--input")
      input = value();
    else if (o == "--run")
      run = value();
    else if (o == "--sensor")
      sensor = value();
    else if (o == "--image")
      image = value();
    else if (o == "--param") {
      try {
        params.push_back(io::splitAssignment(value()));
      } catch (const std::invalid_argument& e) {
        usage(e.what());
      }
    } else
      usage("unknown option '" + o + "'");
  }
  if (input.empty() || run.empty()) usage("--input and --run are required");

  try {
    auto reader = io::openLog(input);
    // The sensor setup the offline runner would make (sensor_setup.h): the
    // first usable scans decide the profile and the no-return value.
    const io::SensorProbe read_ahead = io::readSensorProbe(*reader);
    const std::vector<io::LogRecord>& head = read_ahead.head;
    const std::vector<Scan>& probe = read_ahead.scans;
    if (probe.empty()) usage(input + ": no scans");
    std::vector<std::pair<std::string, std::string>> all;
    if (!sensor.empty()) all.push_back({"sensor/profile", sensor});
    all.insert(all.end(), params.begin(), params.end());
    const io::SensorSetup setup = io::setUpSensor(probe, all);
    const MapperOptions& options = setup.options;
    SensorInputFilter filter = setup.filter();

    const std::vector<io::StampedPose2D> poses = io::readTum(run + "/trajectory.tum");
    const io::OccupancyRaster map = io::readMapServer(run + "/map.yaml");
    const double res = map.resolution;
    CountingGrid grid(res);

    // Scans and poses in log order; a scan the run did not use has no pose.
    size_t p = 0, matched = 0, next_head = 0;
    io::LogRecord record;
    auto nextScan = [&]() {
      if (next_head < head.size()) {
        record = head[next_head++];
        return true;
      }
      return reader->next(record);
    };
    while (nextScan()) {
      if (!record.rejected.empty()) continue;
      Scan scan = record.scan;
      filter.apply(scan);
      while (p < poses.size() && poses[p].stamp < scan.stamp - 5e-4) ++p;
      if (p >= poses.size()) break;
      if (std::abs(poses[p].stamp - scan.stamp) > 5e-4) continue;
      const Pose2D& laser = poses[p].pose;
      applyRatedRange(scan, options.sensor);
      if (options.deskew && p > 0) {
        const double dt = poses[p].stamp - poses[p - 1].stamp;
        const double turn = normalizeAngleDiff(laser.theta - poses[p - 1].pose.theta);
        if (dt > 1e-4 && dt < 1.0) deskewScan(scan, turn / dt);
      }
      for (size_t k = 0; k < scan.ranges.size(); ++k) {
        if (!scan.isValid(k)) continue;
        const double a = laser.theta + scan.angle(k), r = scan.ranges[k];
        grid.addReading(laser.x, laser.y, laser.x + r * std::cos(a), laser.y + r * std::sin(a));
      }
      ++matched;
      ++p;
    }
    if (matched == 0) usage("no scan of " + input + " matches a pose of " + run);

    const int ix0 = static_cast<int>(std::lround(map.origin_x / res)),
              iy0 = static_cast<int>(std::lround(map.origin_y / res));
    auto mapAt = [&](int i, int j) -> int {
      const int cx = i - ix0, cy = j - iy0;
      if (cx < 0 || cy < 0 || cx >= map.width || cy >= map.height) return -1;
      return map.at(cx, cy);
    };
    cv::Mat img;
    if (!image.empty()) {
      img.create(map.height, map.width, CV_8UC3);
      for (int cy = 0; cy < map.height; ++cy)
        for (int cx = 0; cx < map.width; ++cx) {
          const int v = map.at(cx, cy);
          const uint8_t g = v == 100 ? 0 : v == 0 ? 255 : 205;
          img.at<cv::Vec3b>(map.height - 1 - cy, cx) = {g, g, g};
        }
    }
    auto paint = [&](int i, int j, cv::Vec3b bgr) {
      const int cx = i - ix0, cy = j - iy0;
      if (img.empty() || cx < 0 || cy < 0 || cx >= map.width || cy >= map.height) return;
      img.at<cv::Vec3b>(map.height - 1 - cy, cx) = bgr;
    };

    size_t obstacles = 0, occ = 0, unk = 0, fre = 0;
    grid.forEach([&](int i, int j, const Counts& c) {
      if (!obstacle(c)) return;
      ++obstacles;
      bool near = false;
      for (int dj = -1; dj <= 1 && !near; ++dj)
        for (int di = -1; di <= 1 && !near; ++di) near = mapAt(i + di, j + dj) == 100;
      if (near) {
        ++occ;
        paint(i, j, {0, 160, 0});
      } else if (mapAt(i, j) == 0) {
        ++fre;
        paint(i, j, {0, 0, 255});
      } else {
        ++unk;
        paint(i, j, {0, 140, 255});
      }
    });
    size_t counted_free = 0, shown_free = 0;
    grid.forEach([&](int i, int j, const Counts& c) {
      if (!countedFree(c)) return;
      ++counted_free;
      shown_free += mapAt(i, j) == 0;
    });
    size_t map_occupied = 0, phantom = 0;
    for (int cy = 0; cy < map.height; ++cy)
      for (int cx = 0; cx < map.width; ++cx) {
        if (map.at(cx, cy) != 100) continue;
        ++map_occupied;
        const int i = ix0 + cx, j = iy0 + cy;
        if (!countedFree(grid.get(i, j))) continue;
        bool near = false;
        for (int dj = -1; dj <= 1 && !near; ++dj)
          for (int di = -1; di <= 1 && !near; ++di) near = obstacle(grid.get(i + di, j + dj));
        if (near) continue;
        ++phantom;
        paint(i, j, {255, 0, 0});
      }
    if (!img.empty() && !cv::imwrite(image, img)) usage(image + ": cannot write");
    auto pct = [](size_t a, size_t b) { return b ? 100.0 * a / b : 0.0; };
    std::printf(
        "{\"scans\": %zu, \"obstacle_cells\": %zu, \"occupied_pct\": %.1f, \"unknown_pct\": %.1f, "
        "\"free_pct\": %.1f, \"map_occupied_cells\": %zu, \"on_free_pct\": %.1f, "
        "\"free_cells\": %zu, \"free_shown_free_pct\": %.1f}\n",
        matched, obstacles, pct(occ, obstacles), pct(unk, obstacles), pct(fre, obstacles),
        map_occupied, pct(phantom, map_occupied), counted_free, pct(shown_free, counted_free));
  } catch (const std::exception& e) {
    std::cerr << "fuzzy_occupancy_check: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
