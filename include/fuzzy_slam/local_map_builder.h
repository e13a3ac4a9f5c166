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
#include "fuzzy_slam/tile_mask.h"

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
  // With `clip`, the cells of the tiles it marks (tiles of out's lattice of
  // 2^clip->tileBits() cells) are the same as without; the rest may be left
  // out: a map drawn again writes only some tiles, and the readings and the
  // stretches of lines that reach none of them are not drawn.
  void build(const Scan& scan, const Pose2D& sensor_pose, LocalFuzzyMap& out,
             const TileMask* clip = nullptr) const;
  LocalFuzzyMap build(const Scan& scan, const Pose2D& sensor_pose,
                      const TileMask* clip = nullptr) const {
    LocalFuzzyMap m;
    build(scan, sensor_pose, m, clip);
    return m;
  }

  // Hit points of the valid readings in the sensor frame, weighted by K(rho).
  std::vector<WeightedPoint> hitPoints(const Scan& scan) const;

 private:
  void addObstacle(double rho, double phi, double dt, const Pose2D& pose, LocalFuzzyMap& out,
                   const TileMask* clip) const;
  // The cells a beam at phi (sensor frame) reaches out to r (m), its lines
  // within `spread` (rad) of its centre line.
  CellBox beamBox(const Pose2D& pose, double phi, double r, double spread) const;
  // A reading counted along its centre line: its end (m; a no-return's
  // clearing distance), how far it counts passes, and whether it ends in a hit.
  struct BeamCount {
    double end, pass_len;
    bool hit;
  };
  // The traversals stay out of line: inlined into build(), their loops
  // compile to more instructions (Clipped redraws, in bench/RESULTS.md).
  template <bool kClip>
  [[gnu::noinline]] void traverse(const Pose2D& pose, double a, double len, float value,
                                  LocalFuzzyMap& out, const TileMask* clip) const;
  // len < 0: count only, draw nothing.
  template <bool kClip>
  [[gnu::noinline]] void traverseCounting(const Pose2D& pose, double a, double len, float value,
                                          const BeamCount& count, LocalFuzzyMap& out,
                                          const TileMask* clip) const;

  ConfidenceModel model_;
  LocalMapOptions options_;
};

}  // namespace fuzzy_slam
