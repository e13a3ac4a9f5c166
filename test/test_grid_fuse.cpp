// FuzzyGrid::fuse: the global map rebuilt from submaps. A fused grid must
// read like the grid it came from, moved by the pose.
#include <gtest/gtest.h>

#include <cmath>

#include "fuzzy_slam/fuzzy_grid.h"
#include "fuzzy_slam/local_map_builder.h"
#include "synthetic_world.h"

using namespace fuzzy_slam;
using namespace fuzzy_slam::testing;

namespace {
// The office scanned from `sensor`, integrated with the sensor placed at `placed`.
FuzzyGrid officeGrid(const Pose2D& sensor, const Pose2D& placed) {
  const LocalMapBuilder b(ConfidenceModel(sensorProfile("urg04lx")), LocalMapOptions());
  FuzzyGrid g(0.05, 0.3);
  g.integrate(b.build(makeScan(officeWorld(), sensor), placed));
  return g;
}
}  // namespace

TEST(GridFuse, IdentityAndWholeCellShiftsCopyExactly) {
  const FuzzyGrid src = officeGrid(Pose2D(0.3, 0.1, 0.2), Pose2D(0.3, 0.1, 0.2));
  int x0, y0, x1, y1;
  ASSERT_TRUE(src.bounds(x0, y0, x1, y1));
  for (const Pose2D& shift : {Pose2D(0, 0, 0), Pose2D(0.35, -1.2, 0)}) {
    FuzzyGrid dst(0.05, 0.3);
    dst.fuse(src, shift);
    const int dx = static_cast<int>(std::lround(shift.x / 0.05)),
              dy = static_cast<int>(std::lround(shift.y / 0.05));
    for (int iy = y0; iy <= y1; iy += 3)
      for (int ix = x0; ix <= x1; ix += 3) {
        ASSERT_NEAR(dst.occupied(ix + dx, iy + dy), src.occupied(ix, iy), 1e-5);
        ASSERT_NEAR(dst.space(ix + dx, iy + dy), src.space(ix, iy), 1e-5);
        // The registration layer (a mean over views) survives the copy too.
        ASSERT_NEAR(dst.value(Layer::OccupiedMean, ix + dx, iy + dy),
                    src.value(Layer::OccupiedMean, ix, iy), 1e-5);
        ASSERT_EQ(dst.known(ix + dx, iy + dy), src.known(ix, iy));
      }
  }
}

TEST(GridFuse, RotatedCopyMatchesTheScanIntegratedThere) {
  // The same scan integrated at pose P, and fused from its grid at identity
  // moved by P: walls in the same places (occupied union within a cell).
  const Pose2D sensor(0.2, -0.3, 0.4);
  const Pose2D move(1.0, 0.5, 0.6);
  const FuzzyGrid src = officeGrid(sensor, sensor);
  const FuzzyGrid direct = officeGrid(sensor, move.compose(sensor));
  FuzzyGrid fused(0.05, 0.3);
  fused.fuse(src, move);
  // Compare the occupied layers blurred by a cell: a rotated resample may
  // move a peak by up to a cell's diagonal.
  int x0, y0, x1, y1;
  ASSERT_TRUE(direct.bounds(x0, y0, x1, y1));
  double hits = 0, matched = 0;
  for (int iy = y0; iy <= y1; ++iy)
    for (int ix = x0; ix <= x1; ++ix) {
      const double want = direct.value(Layer::OccupiedUnion, ix, iy);
      if (want < 0.3) continue;
      ++hits;
      double best = 0;
      for (int a = -1; a <= 1; ++a)
        for (int b = -1; b <= 1; ++b)
          best = std::max<double>(best, fused.value(Layer::OccupiedUnion, ix + a, iy + b));
      matched += best > 0.5 * want;
    }
  ASSERT_GT(hits, 100);
  EXPECT_GT(matched / hits, 0.97);
  // Free space lands where it was, too.
  EXPECT_GT(fused.space(fused.cellIndex(move.compose(sensor).x + 0.5),
                        fused.cellIndex(move.compose(sensor).y)),
            0.5);
}

TEST(GridFuse, MeanHitsMoveWithThePose) {
  LocalFuzzyMap m;
  m.reset(0.05);
  const std::vector<Point2D> pts = {{0.012, 0.031}, {1.27, -0.44}, {-2.03, 0.88}};
  for (const Point2D& p : pts) m.hits.push_back({p, 0.7f});
  FuzzyGrid src(0.05, 0.3, HitPositions::Kept);
  src.integrate(m);
  const Pose2D move(1.0, 0.5, 0.6);
  FuzzyGrid dst(0.05, 0.3, HitPositions::Kept);
  dst.fuse(src, move);
  for (const Point2D& p : pts) {
    const Point2D q = move.transform(p);
    const int i = dst.cellIndex(q.x), j = dst.cellIndex(q.y);
    const GridWindow w(dst, i - 1, j - 1, i + 1, j + 1);
    Point2D mean;
    ASSERT_TRUE(w.hitMean(i, j, mean));
    EXPECT_NEAR(mean.x, q.x, 1e-5);
    EXPECT_NEAR(mean.y, q.y, 1e-5);
  }
}
