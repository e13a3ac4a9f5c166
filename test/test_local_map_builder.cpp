// LocalMapBuilder: the discretization keeps each reading's peak, the free
// cone reaches the sensor, the cell values are close to the true supremum of
// eqs. (2)-(3) over the cell, invalid readings are ignored, and an L-shaped
// scan gives walls where they must be; a clipped build keeps the cells of its
// tiles.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "fuzzy_slam/fuzzy_grid.h"
#include "fuzzy_slam/local_map_builder.h"
#include "fuzzy_slam/tile_mask.h"
#include "synthetic_world.h"

using namespace fuzzy_slam;
using namespace fuzzy_slam::testing;

namespace {

Scan randomScan(uint32_t seed, int beams = 682, double rmin = 0.05, double rmax = 4.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> r(rmin, rmax);
  LaserSpec spec;
  Scan s;
  s.angle_min = spec.angle_min;
  s.angle_increment = spec.increment;
  s.range_min = spec.range_min;
  s.range_max = spec.range_max;
  for (int k = 0; k < beams; ++k) s.ranges.push_back(static_cast<float>(r(rng)));
  return s;
}

int cellOf(double v, double res) {
  return static_cast<int>(std::floor(v / res));
}

}  // namespace

class PeakAndCone : public ::testing::TestWithParam<double> {};

TEST_P(PeakAndCone, EveryReadingPutsItsPeakIntoItsHitCell) {
  const double res = GetParam();
  const ConfidenceModel model(sensorProfile("urg04lx"));
  LocalMapOptions o;
  o.resolution = res;
  const LocalMapBuilder b(model, o);
  for (uint32_t seed = 1; seed <= 3; ++seed) {
    const Scan s = randomScan(seed);
    const Pose2D pose(0.37 * seed, -1.13, 0.4 * seed);
    const LocalFuzzyMap m = b.build(s, pose);
    for (size_t k = 0; k < s.ranges.size(); ++k) {
      const double rho = s.ranges[k], a = pose.theta + s.angle(k);
      const double hx = pose.x + rho * std::cos(a), hy = pose.y + rho * std::sin(a);
      const float v = m.occupiedAt(cellOf(hx, res), cellOf(hy, res));
      // The peak, or more where a neighbouring reading's support is higher.
      EXPECT_GE(v + 1e-6, model.kOfRange(rho)) << "beam " << k << " rho " << rho;
    }
  }
}

TEST_P(PeakAndCone, FreeConeReachesTheSensor) {
  const double res = GetParam();
  const ConfidenceModel model(sensorProfile("urg04lx"));
  LocalMapOptions o;
  o.resolution = res;
  const LocalMapBuilder b(model, o);
  const Scan s = randomScan(7, 682, 0.5, 4.0);
  const Pose2D pose(1.234, 5.678, -2.0);
  const LocalFuzzyMap m = b.build(s, pose);
  EXPECT_FLOAT_EQ(m.spaceAt(cellOf(pose.x, res), cellOf(pose.y, res)), 1.f);
  // Every beam's centre line is free (P = 1) from the sensor to rho - dr.
  for (size_t k = 0; k < s.ranges.size(); k += 17) {
    const double rho = s.ranges[k], a = pose.theta + s.angle(k);
    const double end = rho - model.deltaR(rho);
    for (double r = 0; r <= end; r += res / 4) {
      const int ix = cellOf(pose.x + r * std::cos(a), res),
                iy = cellOf(pose.y + r * std::sin(a), res);
      ASSERT_FLOAT_EQ(m.spaceAt(ix, iy), 1.f) << "beam " << k << " r " << r;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Resolutions, PeakAndCone, ::testing::Values(0.05, 0.02));

// Brute force: the supremum of M_o = U_k B_k and M_s = U_k P_k (eqs. 5-6)
// over a cell, by dense sampling of the cell, for cells around the hits and
// in the free area of a realistic URG-04LX scan.
TEST(LocalMapBuilder, CellValuesAreCloseToTheSupremumOverTheCell) {
  const double res = 0.05;
  const ConfidenceModel model(sensorProfile("urg04lx"));
  LocalMapOptions o;
  o.resolution = res;
  const LocalMapBuilder b(model, o);
  const Pose2D pose(0.011, -0.023, 0.1);
  const Scan s = makeScan(officeWorld(), pose);
  const LocalFuzzyMap m = b.build(s, pose);
  auto supremum = [&](int ix, int iy, double& sup_b, double& sup_p) {
    const int n = 60;
    sup_b = sup_p = 0;
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const double x = (ix + (i + 0.5) / n) * res - pose.x,
                     y = (iy + (j + 0.5) / n) * res - pose.y;
        const double r = std::hypot(x, y), t = normalizeAngle(std::atan2(y, x) - pose.theta);
        const int k0 = static_cast<int>(std::floor((t - s.angle_min) / s.angle_increment));
        for (int k = k0 - 2; k <= k0 + 2; ++k) {
          if (k < 0 || k >= static_cast<int>(s.ranges.size()) || !s.isValid(k)) continue;
          sup_b = std::max(sup_b, model.obstacle(s.ranges[k], s.angle(k), r, t));
          sup_p = std::max(sup_p, model.space(s.ranges[k], s.angle(k), r, t));
        }
      }
  };
  double worst_b = 0, worst_p = 0, over = 0;
  int cells = 0;
  for (size_t k = 0; k < s.ranges.size(); k += 23) {
    if (!s.isValid(k)) continue;
    for (double f : {0.3, 0.7, 1.0}) {  // free area and the hit
      const double a = pose.theta + s.angle(k), r = f * s.ranges[k];
      const int cx = cellOf(pose.x + r * std::cos(a), res),
                cy = cellOf(pose.y + r * std::sin(a), res);
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          double sb, sp;
          supremum(cx + dx, cy + dy, sb, sp);
          const double vb = m.occupiedAt(cx + dx, cy + dy), vp = m.spaceAt(cx + dx, cy + dy);
          worst_b = std::max(worst_b, sb - vb);
          if (sp - vp > worst_p && getenv("FS_DEBUG"))
            std::printf("k %zu f %.1f cell %d,%d sup %.3f got %.3f rho %.3f\n", k, f, cx + dx,
                        cy + dy, sp, vp, s.ranges[k]);
          worst_p = std::max(worst_p, sp - vp);
          over = std::max({over, vb - sb, vp - sp});
          ++cells;
        }
    }
  }
  std::printf("%d cells: worst shortfall to the supremum: M_o %.3f, M_s %.3f; worst excess %.3f\n",
              cells, worst_b, worst_p, over);
  // Samples are points of the cell, so the values never exceed the supremum
  // (beyond the brute force's own sampling gap).
  EXPECT_LT(over, 0.03);
  EXPECT_LT(worst_b, 0.15) << "obstacle layer under-samples the supremum";
  EXPECT_LT(worst_p, 0.45) << "space layer under-samples the supremum";
}

TEST(LocalMapBuilder, InvalidReadingsMakeNoObstacle) {
  const ConfidenceModel model(sensorProfile("urg04lx"));
  LocalMapOptions o;
  const LocalMapBuilder b(model, o);
  Scan s;
  s.angle_min = -1.0;
  s.angle_increment = 0.1;
  s.range_min = 0.02;
  s.range_max = 4.095;
  s.ranges = {0.f,
              std::numeric_limits<float>::quiet_NaN(),
              std::numeric_limits<float>::infinity(),
              -1.f,
              0.01f,
              4.5f,
              4.095f};
  const LocalFuzzyMap m = b.build(s, Pose2D());
  m.forEachCell([](int, int, const LocalCell& c) {
    EXPECT_EQ(c.occupied, 0.f);
    EXPECT_EQ(c.space, 0.f);  // max-range clears nothing by default
  });
  EXPECT_TRUE(b.hitPoints(s).empty());

  // With clearing on, max-range readings (inf, 4.5, 4.095) clear their beam
  // up to the distance, others still nothing.
  o.max_range_clear_distance = 2.0;
  const LocalMapBuilder bc(model, o);
  const LocalFuzzyMap mc = bc.build(s, Pose2D());
  mc.forEachCell([](int, int, const LocalCell& c) { EXPECT_EQ(c.occupied, 0.f); });
  for (int k : {2, 5, 6}) {
    const double a = s.angle(k);
    EXPECT_FLOAT_EQ(mc.spaceAt(cellOf(1.9 * std::cos(a), 0.05), cellOf(1.9 * std::sin(a), 0.05)),
                    1.f)
        << k;
    EXPECT_FLOAT_EQ(mc.spaceAt(cellOf(2.2 * std::cos(a), 0.05), cellOf(2.2 * std::sin(a), 0.05)),
                    0.f)
        << k;
  }
  // The NaN beam (k = 1) clears nothing even with clearing on.
  const double a1 = s.angle(1);
  EXPECT_FLOAT_EQ(mc.spaceAt(cellOf(1.0 * std::cos(a1), 0.05), cellOf(1.0 * std::sin(a1), 0.05)),
                  0.f);
}

TEST(LocalMapBuilder, LShapedScanGivesWallsWhereTheyMustBe) {
  // Walls along x = 2 (y in [-3, 1.5]) and y = 1.5 (x in [-3, 2]): an L
  // around the sensor at the origin.
  World w;
  w.segments.push_back({2.0, -3.0, 2.0, 1.5});
  w.segments.push_back({-3.0, 1.5, 2.0, 1.5});
  const Scan s = makeScan(w, Pose2D());
  const ConfidenceModel model(sensorProfile("urg04lx"));
  LocalMapOptions o;
  const LocalMapBuilder b(model, o);
  FuzzyGrid g(o.resolution);
  g.integrate(b.build(s, Pose2D()));
  const double res = o.resolution;
  // Wall cells are bright (occupied), free cells dark, behind walls unknown.
  for (double y = -1.0; y <= 1.0; y += 0.1) {
    EXPECT_GT(g.occupied(cellOf(2.0, res), cellOf(y, res)), 0.3f) << "x-wall at y " << y;
    EXPECT_GT(g.combined(cellOf(2.0, res), cellOf(y, res)), 0.3f);
    EXPECT_LT(g.combined(cellOf(1.0, res), cellOf(y, res)), 0.05f) << "free at y " << y;
    EXPECT_FLOAT_EQ(g.combined(cellOf(2.5, res), cellOf(y, res)), 0.3f) << "behind at y " << y;
  }
  for (double x = -0.5; x <= 1.5; x += 0.1) {  // inside the 240 deg field of view
    EXPECT_GT(g.occupied(cellOf(x, res), cellOf(1.5, res)), 0.3f) << "y-wall at x " << x;
    EXPECT_FLOAT_EQ(g.combined(cellOf(x, res), cellOf(2.0, res)), 0.3f);
  }
  // Nothing occupied in the open quadrant.
  EXPECT_EQ(g.occupied(cellOf(0.5, res), cellOf(0.5, res)), 0.f);
}

// A map drawn again writes only some tiles: the clipped build gives every
// cell of the marked tiles as the whole build does, for long readings, no
// returns, a free-space limit and scattered or single tiles, and draws less.
TEST(LocalMapBuilder, ClippedBuildKeepsEveryCellOfTheMarkedTiles) {
  const ConfidenceModel model(sensorProfile("sick_lms"));
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  constexpr int kBits = 4;  // FuzzyGrid's tiles
  for (int trial = 0; trial < 24; ++trial) {
    LocalMapOptions o;
    o.max_range_clear_distance = trial % 2 ? 30.0 : 0.0;
    o.space_max_range = trial % 3 == 0 ? 40.0 : 0.0;
    const LocalMapBuilder b(model, o);
    Scan s = randomScan(100 + trial, 361, 0.5, 79.0);
    s.angle_min = -M_PI / 2, s.angle_increment = M_PI / 360, s.range_max = 80.0;
    for (float& r : s.ranges)
      if (u(rng) < 0.1) r = std::numeric_limits<float>::infinity();
    const Pose2D pose{20 * u(rng) - 10, 20 * u(rng) - 10, 2 * M_PI * u(rng) - M_PI};
    const LocalFuzzyMap whole = b.build(s, pose);
    // Tiles of the scan's reach; trial 0 marks one.
    const int tiles = static_cast<int>(std::ceil(90.0 / (o.resolution * (1 << kBits))));
    std::vector<std::pair<int, int>> marked, unmarked;
    // Trials 1-11: scattered tiles; 12-23: a block of them (what a part
    // drawn again is) with a few holes, ahead of the sensor.
    const double ahead = 10 + 40 * u(rng), tile = o.resolution * (1 << kBits);
    const int bx = static_cast<int>(std::floor((pose.x + ahead * std::cos(pose.theta)) / tile)),
              by = static_cast<int>(std::floor((pose.y + ahead * std::sin(pose.theta)) / tile));
    for (int ty = -tiles; ty <= tiles; ++ty)
      for (int tx = -tiles; tx <= tiles; ++tx) {
        const bool in_block = std::abs(tx - bx) < tiles / 3 && std::abs(ty - by) < tiles / 4;
        if (trial == 0   ? tx == 3 && ty == -2
            : trial < 12 ? u(rng) < 0.02
                         : in_block && u(rng) < 0.95)
          marked.emplace_back(tx, ty);
        else
          unmarked.emplace_back(tx, ty);
      }
    const TileMask mask(kBits, -tiles, -tiles, tiles, tiles, unmarked);
    const LocalFuzzyMap clipped = b.build(s, pose, &mask);
    size_t cells = 0;
    for (const auto& [tx, ty] : marked)
      for (int iy = ty << kBits; iy < (ty + 1) << kBits; ++iy)
        for (int ix = tx << kBits; ix < (tx + 1) << kBits; ++ix) {
          const LocalCell none;
          const LocalCell* a = whole.find(ix, iy);
          const LocalCell* c = clipped.find(ix, iy);
          const LocalCell& w = a ? *a : none;
          const LocalCell& k = c ? *c : none;
          ASSERT_EQ(w.occupied, k.occupied) << trial << " " << ix << " " << iy;
          ASSERT_EQ(w.space, k.space) << trial << " " << ix << " " << iy;
          ASSERT_EQ(w.occupied_shape, k.occupied_shape) << trial << " " << ix << " " << iy;
          ASSERT_EQ(w.hits, k.hits) << trial << " " << ix << " " << iy;
          ASSERT_EQ(w.passes, k.passes) << trial << " " << ix << " " << iy;
          cells += w.space > 0.f || w.occupied > 0.f || w.passes > 0;
        }
    EXPECT_GT(cells, 0u) << trial;  // the marked tiles hold some of the scan
    ASSERT_EQ(whole.hits.size(), clipped.hits.size());
    EXPECT_LT(clipped.tileCount(), whole.tileCount()) << trial;
  }
}
