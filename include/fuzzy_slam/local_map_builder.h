// LocalMapBuilder: one scan -> the local fuzzy maps M_o and M_s (eqs. 5-6).
//
// Discretization: a cell's membership is the supremum of B (eq. 2) or P
// (eq. 3) over the cell, which agrees with the fuzzy union of eqs. 5-6. It is
// computed for the obstacle support by supersampling it in polar coordinates
// (spacing <= delta/4 and <= resolution/3, the reading's exact peak (rho, phi)
// always among the samples), so the cell holding the hit point gets K(rho)
// exactly; and for the free cone by exact grid traversals of lines across it.
// test_local_map_builder measures the gap to a brute-force supremum.
#pragma once

#include <vector>

#include "fuzzy_slam/confidence_model.h"
#include "fuzzy_slam/local_fuzzy_map.h"
#include "fuzzy_slam/pose2d.h"
#include "fuzzy_slam/scan.h"

namespace fuzzy_slam {

struct LocalMapOptions {
  double resolution = 0.05;  // m per cell
  // A reading at or beyond the maximum range makes no obstacle; it clears
  // free space up to this distance along its beam (m). 0 = it clears nothing.
  double max_range_clear_distance = 0.0;
  // Free space is drawn up to this range (m); 0 = no limit, the default.
  // Bounds the cost of long-range sensors, but also decides which cells count
  // as seen, and so which points registration keeps (eq. 8), and the map shows
  // nothing free beyond it (Decisions: free-space range limit, in
  // bench/RESULTS.md).
  double space_max_range = 0.0;
};
// Throws std::invalid_argument naming the bad local_map/* parameter.
void validate(const LocalMapOptions& o);

// A point of the scan's occupied layer in the sensor frame with its peak
// confidence: what registration moves around.
struct WeightedPoint {
  Point2D p;
  float w;
};

class LocalMapBuilder {
 public:
  LocalMapBuilder(const ConfidenceModel& model, LocalMapOptions options);

  const LocalMapOptions& options() const { return options_; }
  const ConfidenceModel& model() const { return model_; }

  // Rasterize `scan` with the sensor at `sensor_pose` (grid frame) into `out`.
  void build(const Scan& scan, const Pose2D& sensor_pose, LocalFuzzyMap& out) const;
  LocalFuzzyMap build(const Scan& scan, const Pose2D& sensor_pose) const {
    LocalFuzzyMap m;
    build(scan, sensor_pose, m);
    return m;
  }

  // Hit points of the valid readings in the sensor frame, weighted by K(rho).
  std::vector<WeightedPoint> hitPoints(const Scan& scan) const;

 private:
  void addObstacle(double rho, double phi, double dt, const Pose2D& pose, LocalFuzzyMap& out) const;
  // A reading counted along its centre line: its end (m; a no-return's
  // clearing distance), how far it counts passes, and whether it ends in a hit.
  struct BeamCount {
    double end, pass_len;
    bool hit;
  };
  void traverse(const Pose2D& pose, double a, double len, float value, LocalFuzzyMap& out) const;
  // len < 0: count only, draw nothing.
  void traverseCounting(const Pose2D& pose, double a, double len, float value,
                        const BeamCount& count, LocalFuzzyMap& out) const;

  ConfidenceModel model_;
  LocalMapOptions options_;
};

}  // namespace fuzzy_slam
