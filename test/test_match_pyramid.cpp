// MatchPyramid against its definition: each coarse cell holds the largest
// registration-layer value of its block of grid cells and a one-cell rim,
// rounded up to 1/255; so a coarse read bounds the grid's bilinear read at the
// same point, and a pose's score on a coarse level bounds its score on every
// finer one.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "fuzzy_slam/local_map_builder.h"
#include "fuzzy_slam/match_pyramid.h"
#include "fuzzy_slam/scan_registration.h"
#include "synthetic_world.h"

using namespace fuzzy_slam;
using namespace fuzzy_slam::testing;

namespace {

struct Mapped {
  FuzzyGrid grid{0.05};
  std::vector<WeightedPoint> points;  // a scan from elsewhere in the room
};

Mapped officeMap() {
  Mapped m;
  const World w = officeWorld();
  const LocalMapBuilder builder(ConfidenceModel(sensorProfile("urg04lx")), LocalMapOptions());
  for (const Pose2D& p : {Pose2D(0, 0, 0), Pose2D(0.5, 0.2, 0.5), Pose2D(-0.4, 0.3, -0.4)})
    m.grid.integrate(builder.build(makeScan(w, p, LaserSpec(), 0.01, 3), p));
  m.points = builder.hitPoints(makeScan(w, Pose2D(0.2, -0.1, 0.3), LaserSpec(), 0.01, 5));
  for (WeightedPoint& wp : m.points) wp.w = 1.f;
  return m;
}

// The definition, read cell by cell from the grid: the largest value over
// the grid cells [I 2^k - 1, (I + 1) 2^k] x [J 2^k - 1, (J + 1) 2^k].
double definition(const FuzzyGrid& grid, int level, int I, int J) {
  const int s = 1 << level;
  float best = 0.f;
  for (int iy = J * s - 1; iy <= (J + 1) * s; ++iy)
    for (int ix = I * s - 1; ix <= (I + 1) * s; ++ix)
      best = std::max(best, grid.value(Layer::OccupiedMean, ix, iy));
  return std::ceil(255.0 * best) / 255.0;
}

}  // namespace

TEST(MatchPyramid, EveryCoarseCellIsTheMaximumOfItsBlockAndRim) {
  const Mapped m = officeMap();
  int x0, y0, x1, y1;
  ASSERT_TRUE(m.grid.bounds(x0, y0, x1, y1));
  const MatchPyramid pyr(m.grid, x0, y0, x1, y1, 3);
  ASSERT_EQ(pyr.levels(), 3);
  size_t nonzero = 0;
  for (int k = 1; k <= 3; ++k) {
    const int s = 1 << k;
    // Every cell of the box and one beyond it on each side.
    for (int J = (y0 >> k) - 2; J <= (y1 >> k) + 2; ++J)
      for (int I = (x0 >> k) - 2; I <= (x1 >> k) + 2; ++I) {
        const double want = definition(m.grid, k, I, J);
        ASSERT_NEAR(pyr.value(k, I, J), want, 1e-9) << "level " << k << " cell " << I << ", " << J;
        nonzero += want > 0;
      }
    EXPECT_DOUBLE_EQ(pyr.cellSize(k), 0.05 * s);
  }
  EXPECT_GT(nonzero, 100u) << "the room's walls must show on the coarse levels";
}

TEST(MatchPyramid, ACoarseScoreBoundsTheFinerOnesAtThePose) {
  const Mapped m = officeMap();
  int x0, y0, x1, y1;
  ASSERT_TRUE(m.grid.bounds(x0, y0, x1, y1));
  const MatchPyramid pyr(m.grid, x0, y0, x1, y1, 4);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  // Points anywhere (the bilinear read against the nearest coarse read) ...
  for (int i = 0; i < 20000; ++i) {
    const double x = 2.5 * u(rng) + 1.0, y = 2.5 * u(rng);
    const double fine = pyr.fine().bilinear(x, y);
    double finer = fine;
    for (int k = 1; k <= 4; ++k) {
      const double coarse = pyr.read(k, x, y);
      ASSERT_GE(coarse, finer - 1e-12) << "level " << k << " at " << x << ", " << y;
      finer = coarse;
    }
  }
  // ... and whole scans at poses around the true one.
  const Pose2D truth(0.2, -0.1, 0.3);
  double best_fine = 0.0;
  for (int i = 0; i < 300; ++i) {
    const Pose2D p = truth.compose(Pose2D(0.6 * u(rng), 0.6 * u(rng), 0.3 * u(rng)));
    double finer = pyr.score(0, m.points, p);
    best_fine = std::max(best_fine, finer);
    for (int k = 1; k <= 4; ++k) {
      const double coarse = pyr.score(k, m.points, p);
      ASSERT_GE(coarse, finer - 1e-6) << "level " << k;
      finer = coarse;
    }
  }
  // Level 0 is the registration's own score.
  EXPECT_NEAR(pyr.score(0, m.points, truth),
              ScanRegistration::overlapScore(m.points, pyr.fine(), truth), 1e-12);
  EXPECT_GT(pyr.score(0, m.points, truth), 0.5);
  EXPECT_GT(best_fine, 0.0);
}

TEST(MatchPyramid, ARegionBoundCoversEveryTranslationOfItsCell) {
  const Mapped m = officeMap();
  int x0, y0, x1, y1;
  ASSERT_TRUE(m.grid.bounds(x0, y0, x1, y1));
  const MatchPyramid pyr(m.grid, x0, y0, x1, y1, 3);
  const MatchPyramid::Points pts = MatchPyramid::prepare(m.points);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const Pose2D truth(0.2, -0.1, 0.3);
  size_t informative = 0;
  for (int i = 0; i < 200; ++i) {
    const int k = 1 + i % 3;
    const double c = pyr.cellSize(k);
    const Pose2D corner(truth.x + 0.8 * (u(rng) - 0.5), truth.y + 0.8 * (u(rng) - 0.5),
                        truth.theta + 0.2 * (u(rng) - 0.5));
    const double bound = pyr.regionScore(k, pts, corner);
    for (int j = 0; j < 20; ++j) {
      const Pose2D p(corner.x + c * u(rng), corner.y + c * u(rng), corner.theta);
      const double coarse = pyr.score(k, pts, p), fine = pyr.score(0, pts, p);
      ASSERT_GE(bound, coarse - 1e-6) << "level " << k;
      ASSERT_GE(coarse, fine - 1e-6) << "level " << k;
      informative += fine > 0.3;
    }
  }
  EXPECT_GT(informative, 100u) << "some of the poses must score well on the grid";
}
