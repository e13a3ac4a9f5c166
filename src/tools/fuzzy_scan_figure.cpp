// fuzzy_scan_figure: the fuzzy maps of ONE scan of a log, as the paper's
// Figure 6 shows them: the combined map of eq. (7) (free space darkest,
// obstacles brightest, unseen at u = 0.3) and the two layers M_o, M_s.
//
//   fuzzy_scan_figure --input LOG --output DIR [--scan N] [--sensor PROFILE]
//                     [--resolution M]
//
// Without --scan it takes the scan with the most valid readings among the
// first 200. Writes DIR/scan_combined.png, scan_occupied.png, scan_space.png.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "fuzzy_slam/fuzzy_grid.h"
#include "fuzzy_slam/io/layer_images.h"
#include "fuzzy_slam/io/log_reader.h"
#include "fuzzy_slam/local_map_builder.h"
#include "fuzzy_slam/scan_checks.h"

using namespace fuzzy_slam;

int main(int argc, char** argv) {
  std::string input, output, sensor;
  long wanted = -1;
  double resolution = 0.02;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "fuzzy_scan_figure: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--input")
      input = value();
    else if (a == "--output")
      output = value();
    else if (a == "--scan")
      wanted = std::stol(value());
    else if (a == "--sensor")
      sensor = value();
    else if (a == "--resolution")
      resolution = std::stod(value());
    else {
      std::fprintf(
          stderr,
          "usage: fuzzy_scan_figure --input LOG --output DIR [--scan N] [--sensor PROFILE] "
          "[--resolution M]\n");
      return 2;
    }
  }
  if (input.empty() || output.empty()) {
    std::fprintf(stderr, "fuzzy_scan_figure: --input and --output are required\n");
    return 2;
  }
  try {
    std::filesystem::create_directories(output);
    auto reader = io::openLog(input);
    io::LogRecord rec;
    Scan best;
    long index = 0, best_index = -1;
    while (reader->next(rec)) {
      if (!rec.rejected.empty()) continue;  // a scan whose beams cannot be placed
      if (wanted >= 0 ? index == wanted : rec.scan.countValid() > best.countValid()) {
        best = rec.scan;
        best_index = index;
        if (wanted >= 0) break;
      }
      if (wanted < 0 && index >= 199) break;
      ++index;
    }
    if (best_index < 0) throw std::runtime_error(input + ": no scan " + std::to_string(wanted));
    const std::string profile =
        sensor.empty() || sensor == kAutoSensorProfile ? identifySensor(best).profile : sensor;
    const ConfidenceModel model(sensorProfile(profile));
    LocalMapOptions lo;
    lo.resolution = resolution;
    const LocalMapBuilder builder(model, lo);
    FuzzyGrid grid(resolution);
    grid.integrate(builder.build(best, best.sensor_pose));
    io::writeLayerPng(output + "/scan_combined.png", grid, Layer::Combined);
    io::writeLayerPng(output + "/scan_occupied.png", grid, Layer::Occupied);
    io::writeLayerPng(output + "/scan_space.png", grid, Layer::Space);
    std::printf("scan %ld of %s (%zu of %zu readings valid, profile %s) -> %s/scan_*.png\n",
                best_index, input.c_str(), best.countValid(), best.ranges.size(), profile.c_str(),
                output.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzzy_scan_figure: %s\n", e.what());
    return 1;
  }
  return 0;
}
