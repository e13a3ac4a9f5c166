// The ternary occupancy rule (occupancy_rule.h): the counts each reading
// leaves in the map (hits in its end cell, passes before it), counted by hand
// on beams along the grid's axes, and the states the rule gives them; the
// counts survive the 8-bit storage (halving) and FuzzyGrid::fuse.
#include <gtest/gtest.h>

#include <cmath>

#include "fuzzy_slam/fuzzy_grid.h"
#include "fuzzy_slam/io/occupancy_raster.h"
#include "fuzzy_slam/local_map_builder.h"

using namespace fuzzy_slam;

namespace {

// Three beams from the centre of cell (0, 0): along -y, +x and +y, with the
// given ranges (0: no return).
Scan axisScan(float right, float ahead, float left) {
  Scan s;
  s.angle_min = -M_PI / 2;
  s.angle_increment = M_PI / 2;
  s.range_min = 0.02;
  s.range_max = 4.0;
  s.ranges = {right, ahead, left};
  return s;
}

const Pose2D kSensor(0.025, 0.025, 0.0);

void integrate(FuzzyGrid& g, const Scan& s, LocalMapOptions lo = LocalMapOptions()) {
  const LocalMapBuilder b(ConfidenceModel(sensorProfile("urg04lx")), lo);
  g.integrate(b.build(s, kSensor));
}

}  // namespace

TEST(OccupancyRule, StatesFromHitRateAndEvidence) {
  const OccupancyRule r;  // occupied p > 0.5 (>= 1 hit), free p < 0.196 (>= 2 readings)
  EXPECT_EQ(classify(r, {0, 0}), kUnknownCell);   // never seen
  EXPECT_EQ(classify(r, {1, 0}), kOccupiedCell);  // seen once, as an obstacle
  EXPECT_EQ(classify(r, {2, 1}), kOccupiedCell);
  EXPECT_EQ(classify(r, {1, 1}), kUnknownCell);  // p = 0.5: undecided
  EXPECT_EQ(classify(r, {0, 1}), kUnknownCell);  // one pass is not enough to call it free
  EXPECT_EQ(classify(r, {0, 2}), kFreeCell);
  EXPECT_EQ(classify(r, {1, 4}), kUnknownCell);  // p = 0.2
  EXPECT_EQ(classify(r, {1, 5}), kFreeCell);     // p = 0.167: a stray reading, seen through since

  OccupancyRule strict;
  strict.occupied_thresh = 0.65;
  strict.free_thresh = 0.1;
  strict.min_hits = 3;
  strict.min_readings = 5;
  EXPECT_EQ(classify(strict, {2, 0}), kUnknownCell);  // too few hits
  EXPECT_EQ(classify(strict, {3, 1}), kOccupiedCell);
  EXPECT_EQ(classify(strict, {13, 7}), kUnknownCell);  // p = 0.65, not above
  EXPECT_EQ(classify(strict, {0, 4}), kUnknownCell);   // too few readings
  EXPECT_EQ(classify(strict, {0, 5}), kFreeCell);
  EXPECT_EQ(classify(strict, {1, 9}), kUnknownCell);  // p = 0.1, not below

  OccupancyRule bad;
  bad.free_thresh = 0.6;
  EXPECT_THROW(validate(bad), std::invalid_argument);
  bad = OccupancyRule();
  bad.min_readings = 0;
  EXPECT_THROW(validate(bad), std::invalid_argument);
}

TEST(OccupancyRule, CountsAgainstHandCountedReadings) {
  FuzzyGrid g(0.05, 0.3);
  // Scan 1: walls 1 m to the right, ahead and to the left. The sensor sits at
  // the centre of cell (0, 0): the beam ahead ends in cell (20, 0) and
  // crosses cells (0..19, 0) before it; the others likewise along y.
  integrate(g, axisScan(1.0f, 1.0f, 1.0f));
  EXPECT_EQ(g.readings(20, 0).hits, 1u);
  EXPECT_EQ(g.readings(20, 0).passes, 0u);
  EXPECT_EQ(g.readings(0, 20).hits, 1u);
  EXPECT_EQ(g.readings(0, -20).hits, 1u);  // y = 0.025 - 1 = -0.975: cell -20
  EXPECT_EQ(g.readings(10, 0).passes, 1u);
  EXPECT_EQ(g.readings(0, 0).passes, 3u);  // all three beams start here
  EXPECT_EQ(g.readings(21, 0).hits + g.readings(21, 0).passes, 0u);
  EXPECT_EQ(g.readings(5, 1).hits + g.readings(5, 1).passes, 0u);  // beside the beam

  // Scan 2: the wall ahead has gone (the beam reaches 2 m), the others stay.
  integrate(g, axisScan(1.0f, 2.0f, 1.0f));
  // Scan 3: the wall ahead is back.
  integrate(g, axisScan(1.0f, 1.0f, 0.0f));  // ... and the left beam returns nothing
  const OccupancyRule rule;
  auto state = [&](int ix, int iy) { return classify(rule, g.readings(ix, iy)); };
  EXPECT_EQ(g.readings(20, 0).hits, 2u);
  EXPECT_EQ(g.readings(20, 0).passes, 1u);
  EXPECT_EQ(state(20, 0), kOccupiedCell);  // 2 hits against 1 pass
  EXPECT_EQ(g.readings(40, 0).hits, 1u);
  EXPECT_EQ(state(40, 0), kOccupiedCell);  // seen once, never through
  EXPECT_EQ(g.readings(30, 0).passes, 1u);
  EXPECT_EQ(state(30, 0), kUnknownCell);  // crossed once only
  EXPECT_EQ(g.readings(10, 0).passes, 3u);
  EXPECT_EQ(state(10, 0), kFreeCell);
  // The left wall: two hits; its ray's cells two passes (the no-return adds
  // none: max_range_clear_distance is 0).
  EXPECT_EQ(g.readings(0, 20).hits, 2u);
  EXPECT_EQ(g.readings(0, 10).passes, 2u);
  EXPECT_EQ(state(0, 10), kFreeCell);
  EXPECT_EQ(state(0, -20), kOccupiedCell);
  EXPECT_EQ(g.readings(0, 0).passes, 8u);

  // The raster of the grid is the rule cell by cell, over every cell with readings.
  const io::OccupancyRaster r = io::occupancyFrom(g, rule);
  EXPECT_NEAR(r.origin_x, 0.0, 1e-9);
  EXPECT_NEAR(r.origin_y, -20 * 0.05, 1e-9);
  EXPECT_EQ(r.width, 41);
  EXPECT_EQ(r.height, 41);
  EXPECT_EQ(r.at(40, 20), kOccupiedCell);  // cell (40, 0)
  EXPECT_EQ(r.at(10, 20), kFreeCell);
  EXPECT_EQ(r.at(30, 20), kUnknownCell);
  EXPECT_EQ(r.at(5, 21), kUnknownCell);  // never seen
}

TEST(OccupancyRule, NoReturnsClearUpToTheClearingDistance) {
  LocalMapOptions lo;
  lo.max_range_clear_distance = 1.0;
  FuzzyGrid g(0.05, 0.3);
  for (int i = 0; i < 2; ++i) integrate(g, axisScan(5.0f, 5.0f, 5.0f), lo);  // >= range_max
  // No return ahead: passes up to 1 m (cell 20 included), no hits.
  EXPECT_EQ(g.readings(20, 0).hits, 0u);
  EXPECT_EQ(g.readings(20, 0).passes, 2u);
  EXPECT_EQ(g.readings(21, 0).passes, 0u);
  EXPECT_EQ(classify(OccupancyRule(), g.readings(15, 0)), kFreeCell);
}

TEST(OccupancyRule, ReadingsFarAwayMakeObstaclesWhereTheFuzzyMapHasNone) {
  // Eq. (4) gives K = 0 beyond ~3.65 m: no obstacle in the fuzzy layers, but
  // the reading still ended there.
  FuzzyGrid g(0.05, 0.3);
  integrate(g, axisScan(0.0f, 3.9f, 0.0f));
  const int end = static_cast<int>(std::floor((0.025 + 3.9f) / 0.05));
  EXPECT_FLOAT_EQ(g.occupied(end, 0), 0.f);
  EXPECT_EQ(g.readings(end, 0).hits, 1u);
  EXPECT_EQ(classify(OccupancyRule(), g.readings(end, 0)), kOccupiedCell);
  int x0, y0, x1, y1;
  ASSERT_TRUE(g.readingBounds(x0, y0, x1, y1));
  EXPECT_EQ(x1, end);
}

TEST(OccupancyRule, EightBitCountsKeepTheirRatio) {
  // 400 scans see a cell 3 times as often through as ending in it: the
  // counts halve together at 8 bits and keep the ratio.
  FuzzyGrid g(0.05, 0.3);
  for (int i = 0; i < 400; ++i) integrate(g, axisScan(1.0f, i % 4 == 0 ? 1.0f : 2.0f, 1.0f));
  const ReadingCounts c = g.readings(20, 0);
  EXPECT_LE(c.hits, 255u);
  EXPECT_LE(c.passes, 255u);
  EXPECT_GT(c.passes, 127u);  // halved no further than needed
  EXPECT_NEAR(static_cast<double>(c.hits) / (c.hits + c.passes), 0.25, 0.02);
  // Cell (0, 0): 1200 passes, no hit.
  EXPECT_EQ(g.readings(0, 0).hits, 0u);
  EXPECT_GT(g.readings(0, 0).passes, 127u);
}
