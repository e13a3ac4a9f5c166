// FuzzyGrid: union = max, eq. (7), growth in every direction, crop and
// interpolation, and the combination of local maps over time.
#include <gtest/gtest.h>

#include <climits>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "fuzzy_slam/fuzzy_grid.h"
#include "fuzzy_slam/local_map_builder.h"
#include "synthetic_world.h"

using namespace fuzzy_slam;

namespace {
// A one-cell local map with the given layers at cell (ix, iy).
LocalFuzzyMap oneCell(int ix, int iy, float occ, float spc, double res = 0.05) {
  LocalFuzzyMap m;
  m.reset(res);
  m.unite(ix, iy, occ, spc);
  return m;
}
}  // namespace

TEST(LocalFuzzyMap, UnionIsCellwiseMax) {
  LocalFuzzyMap m;
  m.reset(0.05);
  m.unite(0, 0, 0.3f, 0.7f);
  m.unite(0, 0, 0.6f, 0.2f);
  m.unite(0, 0, 0.1f, 0.1f);
  EXPECT_FLOAT_EQ(m.occupiedAt(0, 0), 0.6f);
  EXPECT_FLOAT_EQ(m.spaceAt(0, 0), 0.7f);
  EXPECT_FLOAT_EQ(m.occupiedAt(500, -500), 0.f);  // never written
  m.unite(-100, 70, 1.f, 0.f);                    // tiles appear where written, in any direction
  EXPECT_EQ(m.tileCount(), 2u);
  m.reset(0.05);
  EXPECT_EQ(m.tileCount(), 0u);
  EXPECT_FLOAT_EQ(m.occupiedAt(0, 0), 0.f);
}

TEST(LocalFuzzyMap, KeepsWritesAnywhereInIntRange) {
  // Cells far from the origin and at the ends of int range, first written
  // into a map with no tile yet (the fast path's "last tile" is none) and
  // outside the box given to reset(), each land in a tile of their own.
  const std::pair<int, int> cells[] = {{1 << 30, 1 << 30},      {(1 << 30) + 31, 1 << 30},
                                       {INT_MIN, INT_MIN},      {INT_MAX, INT_MIN},
                                       {INT_MIN + 40, INT_MAX}, {-1, -1}};
  for (const bool boxed : {false, true}) {
    LocalFuzzyMap m;
    if (boxed)
      m.reset(0.05, -64, -64, 64, 64);
    else
      m.reset(0.05);
    float v = 0.f;
    for (const auto& [ix, iy] : cells) m.at(ix, iy).space = v += 0.1f;
    v = 0.f;
    for (const auto& [ix, iy] : cells)
      EXPECT_FLOAT_EQ(m.spaceAt(ix, iy), v += 0.1f) << ix << " " << iy;
    EXPECT_EQ(m.tileCount(), 5u);  // the first two cells share a tile
    EXPECT_FLOAT_EQ(m.spaceAt((1 << 30) + 32, 1 << 30), 0.f);
  }
}

TEST(FuzzyGrid, Eq7CombinedMap) {
  FuzzyGrid g(0.05, 0.3);
  g.integrate(oneCell(0, 0, 0.9f, 0.f));      // obstacle only
  g.integrate(oneCell(1, 0, 0.f, 0.8f));      // space only
  g.integrate(oneCell(2, 0, 0.2f, 0.f));      // weak obstacle
  EXPECT_FLOAT_EQ(g.combined(0, 0), 0.9f);    // min(max(.3,.9), 1-0)
  EXPECT_NEAR(g.combined(1, 0), 0.2f, 1e-6);  // min(max(.3,0), 1-.8)
  EXPECT_FLOAT_EQ(g.combined(2, 0), 0.3f);    // max(.3,.2)
  EXPECT_FLOAT_EQ(g.combined(50, 50), 0.3f);  // unseen = u
  EXPECT_FALSE(g.known(50, 50));
  g.setUnknownLevel(0.4);
  EXPECT_FLOAT_EQ(g.combined(50, 50), 0.4f);
}

TEST(FuzzyGrid, RepeatedUnionOfTheSameEvidenceIsIdempotent) {
  FuzzyGrid g;
  for (int i = 0; i < 10; ++i) g.integrate(oneCell(3, 4, 0.7f, 0.f));
  EXPECT_FLOAT_EQ(g.occupied(3, 4), 0.7f);
  for (int i = 0; i < 10; ++i) g.integrate(oneCell(5, 4, 0.f, 0.6f));
  EXPECT_FLOAT_EQ(g.space(5, 4), 0.6f);
}

TEST(SpaceCodes, PeakAndEvidenceCodesHoldTheirValuesToAStep) {
  // Every code reads back as itself; values come back to half a step.
  for (int q = 0; q <= 65535; ++q) {
    ASSERT_EQ(spacePeakCode(spacePeak(static_cast<uint16_t>(q))), q);
    ASSERT_EQ(spaceEvidenceCode(spaceEvidence(static_cast<uint16_t>(q))), q);
  }
  for (float v = 0.f; v <= 1.f; v += 0.0137f) {
    EXPECT_NEAR(spacePeak(spacePeakCode(v)), v, 0.5f / 65535.f + 1e-7f);
    EXPECT_LE(spacePeakCode(v), spacePeakCode(v + 0.0137f));  // the max-union keeps its order
  }
  for (float v = std::ldexp(1.f, -15); v < 1e5f; v *= 1.37f)
    EXPECT_NEAR(spaceEvidence(spaceEvidenceCode(v)), v, v * std::ldexp(1.f, -12)) << v;
  EXPECT_EQ(spaceEvidenceCode(0.f), 0);
  EXPECT_EQ(spaceEvidence(spaceEvidenceCode(1e-9f)), std::ldexp(1.f, -15));  // seen stays seen
  EXPECT_EQ(spaceEvidenceCode(1e9f), 65535);
}

TEST(FuzzyGrid, SpaceEvidenceOfManyEqualViewsKeepsItsSum) {
  // 20000 views of M_s = 1 and of 0.3 from different poses: a sum rounded to
  // the nearest code stalls once a view is below half a step (here at 8192
  // and 2048); rounded without bias it stays within a few percent of the sum.
  FuzzyGrid g;
  LocalFuzzyMap a = oneCell(3, 4, 0.f, 1.f), b = oneCell(9, 4, 0.f, 0.3f);
  for (int i = 0; i < 20000; ++i) {
    a.sensor_pose.x = b.sensor_pose.x = 0.01 * i;
    g.integrate(a), g.integrate(b);
  }
  EXPECT_NEAR(g.cell(3, 4)->space_evidence, 20000.f, 600.f);
  EXPECT_NEAR(g.cell(9, 4)->space_evidence, 6000.f, 180.f);
  EXPECT_FLOAT_EQ(g.space(3, 4), 1.f);
  // With obstacle evidence the ratio E_o / (E_o + E_s) still reads right.
  for (int i = 0; i < 20000; ++i) g.integrate(oneCell(3, 4, 0.8f, 0.f));
  EXPECT_NEAR(g.occupied(3, 4), 0.8f * 0.5f, 0.005f);
  EXPECT_NEAR(g.space(3, 4), 0.5f, 0.005f);
}

TEST(FuzzyGrid, WallSeenOftenSurvivesGrazingRays) {
  FuzzyGrid g;
  for (int i = 0; i < 50; ++i) g.integrate(oneCell(0, 0, 0.9f, 0.f));
  for (int i = 0; i < 5; ++i) g.integrate(oneCell(0, 0, 0.f, 1.f));
  EXPECT_GT(g.combined(0, 0), 0.75f);
  EXPECT_GT(g.occupied(0, 0), 0.75f);
}

TEST(FuzzyGrid, ObjectSeenThroughOftenIsCleared) {
  FuzzyGrid g;
  for (int i = 0; i < 5; ++i) g.integrate(oneCell(0, 0, 0.9f, 0.f));
  for (int i = 0; i < 50; ++i) g.integrate(oneCell(0, 0, 0.f, 1.f));
  EXPECT_LT(g.combined(0, 0), 0.15f);
  EXPECT_LT(g.occupied(0, 0), 0.15f);
}

TEST(FuzzyGrid, WallAndChairWithRealScans) {
  // A wall in the middle of the cells at x = 2.0-2.05 seen 50 times, then 5
  // scans whose beams graze it (enter its cells at a shallow angle); a chair
  // seen 5 times, then removed and seen through 45 times.
  using namespace fuzzy_slam::testing;
  const ConfidenceModel model(sensorProfile("urg04lx"));
  LocalMapOptions lo;
  const LocalMapBuilder b(model, lo);
  FuzzyGrid g(lo.resolution);
  World wall;
  wall.segments.push_back({2.025, -3, 2.025, 3});
  World wall_and_chair = wall;
  wall_and_chair.addBox(1.0, 0.4, 1.1, 0.5);
  LocalFuzzyMap m;
  for (int i = 0; i < 5; ++i) {
    b.build(makeScan(wall_and_chair, Pose2D(0, 0, 0)), Pose2D(0, 0, 0), m);
    g.integrate(m);
  }
  const float chair_before = g.combined(g.cellIndex(1.01), g.cellIndex(0.45));
  for (int i = 0; i < 45; ++i) {
    b.build(makeScan(wall, Pose2D(0, 0, 0)), Pose2D(0, 0, 0), m);
    g.integrate(m);
  }
  const int wx = g.cellIndex(2.025);
  std::vector<float> before;
  for (double y = -0.5; y <= 1.0; y += 0.05) before.push_back(g.combined(wx, g.cellIndex(y)));
  // Grazing: from just left of the wall, looking along it (+y).
  World grazing = wall;
  grazing.segments.push_back({-3, 2.5, 3, 2.5});
  size_t grazed = 0;
  for (int i = 0; i < 5; ++i) {
    const Pose2D p(1.99, -1.0, M_PI / 2);
    b.build(makeScan(grazing, p), p, m);
    for (double y = -0.5; y <= 1.0; y += 0.05) grazed += m.spaceAt(wx, g.cellIndex(y)) > 0.5f;
    g.integrate(m);
  }
  ASSERT_GT(grazed, 20u) << "the grazing scans must really cross the wall cells";
  int i = 0, kept = 0;
  for (double y = -0.5; y <= 1.0; y += 0.05, ++i) {
    const float now = g.combined(wx, g.cellIndex(y));
    EXPECT_GT(before[i], 0.38f) << "wall at y " << y << " before grazing";
    kept += now >= 0.85f * before[i] && now > 0.33f;
  }
  EXPECT_GE(kept, i - 1) << "the wall lost cells to grazing rays";
  // The chair (5 sightings) is gone after 45 scans seeing through it.
  EXPECT_GT(chair_before, 0.5f);
  EXPECT_LT(g.combined(g.cellIndex(1.01), g.cellIndex(0.45)), 0.2f);
}

TEST(FuzzyGrid, GrowsInAllFourDirectionsWithMemoryFollowingArea) {
  FuzzyGrid g(0.05);
  const int far = 2000;  // 100 m away
  g.integrate(oneCell(far, 0, 0.8f, 0.f));
  g.integrate(oneCell(-far, 0, 0.8f, 0.f));
  g.integrate(oneCell(0, far, 0.8f, 0.f));
  g.integrate(oneCell(0, -far, 0.8f, 0.f));
  EXPECT_FLOAT_EQ(g.occupied(far, 0), 0.8f);
  EXPECT_FLOAT_EQ(g.occupied(-far, 0), 0.8f);
  EXPECT_FLOAT_EQ(g.occupied(0, far), 0.8f);
  EXPECT_FLOAT_EQ(g.occupied(0, -far), 0.8f);
  int x0, y0, x1, y1;
  ASSERT_TRUE(g.bounds(x0, y0, x1, y1));
  EXPECT_EQ(x0, -far);
  EXPECT_EQ(x1, far);
  EXPECT_EQ(y0, -far);
  EXPECT_EQ(y1, far);
  // Four cells seen: four tiles, not a 200 m x 200 m array.
  EXPECT_EQ(g.tileCount(), 4u);
  EXPECT_LT(g.memoryBytes(), 4u * 1024 * 1024);
}

TEST(FuzzyGrid, KeepsTheWeightedMeanHitOfEachCell) {
  LocalFuzzyMap m;
  m.reset(0.05);
  m.hits = {{{0.01, 0.02}, 1.f}, {{0.04, 0.03}, 3.f}, {{0.2, 0.2}, 1.f}, {{-0.03, -0.07}, 0.5f}};
  FuzzyGrid g(0.05, 0.3, HitPositions::Kept);
  g.integrate(m);
  const GridWindow w(g, -5, -5, 10, 10);
  Point2D mean;
  ASSERT_TRUE(w.hitMean(0, 0, mean));
  EXPECT_NEAR(mean.x, (0.01 + 3 * 0.04) / 4, 1e-6);
  EXPECT_NEAR(mean.y, (0.02 + 3 * 0.03) / 4, 1e-6);
  ASSERT_TRUE(w.hitMean(4, 4, mean));
  EXPECT_NEAR(mean.x, 0.2, 1e-6);
  ASSERT_TRUE(w.hitMean(-1, -2, mean));  // below zero: floor, not truncation
  EXPECT_NEAR(mean.x, -0.03, 1e-6);
  EXPECT_NEAR(mean.y, -0.07, 1e-6);
  EXPECT_FALSE(w.hitMean(1, 1, mean));
  // Integrated again, the same hits leave the means where they are.
  g.integrate(m);
  const GridWindow w2(g, -5, -5, 10, 10);
  ASSERT_TRUE(w2.hitMean(0, 0, mean));
  EXPECT_NEAR(mean.x, (0.01 + 3 * 0.04) / 4, 1e-6);
}

TEST(FuzzyGrid, CropAndInterpolationUseCellCentres) {
  FuzzyGrid g(0.1);
  g.integrate(oneCell(2, 3, 0.8f, 0.f, 0.1));
  g.integrate(oneCell(3, 3, 0.4f, 0.f, 0.1));
  // At a cell centre both interpolations give the cell's value.
  EXPECT_NEAR(g.sample(Layer::Occupied, 0.25, 0.35, Interpolation::Bilinear), 0.8, 1e-6);
  EXPECT_NEAR(g.sample(Layer::Occupied, 0.25, 0.35, Interpolation::Nearest), 0.8, 1e-6);
  // Half-way between two centres, bilinear gives the mean; nearest the cell.
  EXPECT_NEAR(g.sample(Layer::Occupied, 0.30, 0.35, Interpolation::Bilinear), 0.6, 1e-6);
  EXPECT_NEAR(g.sample(Layer::Occupied, 0.299, 0.35, Interpolation::Nearest), 0.8, 1e-6);
  // Read through a transform: the point (0.1, 0) in a frame at (0.15, 0.35).
  EXPECT_NEAR(
      g.sample(Layer::Occupied, Pose2D(0.15, 0.35, 0.0), {0.1, 0.0}, Interpolation::Bilinear), 0.8,
      1e-6);
  EXPECT_NEAR(
      g.sample(Layer::Occupied, Pose2D(0.25, 0.25, M_PI / 2), {0.1, 0.0}, Interpolation::Nearest),
      0.8, 1e-6);
  const DenseLayer d = g.crop(Layer::Occupied, 1, 2, 4, 3);
  EXPECT_EQ(d.width, 4);
  EXPECT_FLOAT_EQ(d.at(1, 1), 0.8f);
  EXPECT_FLOAT_EQ(d.at(2, 1), 0.4f);
  EXPECT_FLOAT_EQ(d.at(0, 0), 0.f);
  EXPECT_NEAR(d.sampleBilinear(0.30, 0.35), 0.6, 1e-6);
  const DenseLayer c = g.crop(Layer::Combined, 1, 2, 4, 3);
  EXPECT_FLOAT_EQ(c.at(0, 0), 0.3f);  // unseen
  const DenseLayer k = g.crop(Layer::Known, 1, 2, 4, 3);
  EXPECT_FLOAT_EQ(k.at(1, 1), 1.f);
  EXPECT_FLOAT_EQ(k.at(0, 0), 0.f);
  g.clear();
  EXPECT_TRUE(g.empty());
  EXPECT_FLOAT_EQ(g.occupied(2, 3), 0.f);
}

TEST(FuzzyGrid, FastWindowReadsMatchTheGenericOnesAcrossTileBorders) {
  FuzzyGrid g(0.05);
  for (int scan = 0; scan < 2; ++scan) {
    LocalFuzzyMap m;
    m.reset(0.05);
    for (int iy = -70; iy < 70; ++iy)
      for (int ix = -70; ix < 70; ++ix)
        m.unite(ix, iy, 0.5f + 0.4f * std::sin(0.3 * ix + 0.7 * iy), 0.f,
                0.5f + 0.4f * std::cos(0.2 * ix - 0.5 * iy + scan));
    g.integrate(m);
  }
  for (Layer layer : {Layer::OccupiedMean, Layer::OccupiedUnion}) {
    // 161 x 161 cells: read from the window's dense copy; 781 x 781: from the
    // tiles themselves. Both read the same values.
    const GridWindow w(g, -80, -80, 80, 80, layer);
    const GridWindow large(g, -80, -80, 700, 700, layer);
    for (double y = -3.3; y < 3.3; y += 0.0173)
      for (double x = -3.3; x < 3.3; x += 0.0191) {
        ASSERT_NEAR(w.bilinear(x, y), g.sample(layer, x, y, Interpolation::Bilinear), 1e-6)
            << x << "," << y;
        ASSERT_EQ(w.bilinear(x, y), large.bilinear(x, y)) << x << "," << y;
      }
    // One tile, its cells 0 to S - 1: the same inside, and nothing beyond its
    // last cell centre (the window's edge), where the large window reads on.
    const GridWindow one(g, 0, 0, 10, 10, layer);
    const double last = (FuzzyGrid::kTileSize - 0.5) * 0.05;  // the last centre
    for (double t = 0.03; t < last - 0.03; t += 0.0137)
      ASSERT_NEAR(one.bilinear(t, last - t), large.bilinear(t, last - t), 1e-9) << t;
    EXPECT_EQ(one.bilinear(last + 0.1, 0.3), 0.0);
    EXPECT_GT(large.bilinear(last + 0.1, 0.3), 0.0);
    // Outside the window: nothing.
    EXPECT_EQ(w.bilinear(10.0, 0.0), 0.0);
    EXPECT_FALSE(w.known(10.0, 0.0));
    EXPECT_TRUE(w.known(0.0, 0.0));
  }
  EXPECT_THROW(GridWindow(g, 0, 0, 1, 1, Layer::Combined), std::invalid_argument);
}

TEST(FuzzyGrid, RegistrationLayerIsTheMeanShapeOfTheViews) {
  // Three scans give a cell obstacle evidence with shape factors 0.2, 0.5 and
  // 0.8 (and K of 0.9, 0.6, 0.3): the registration layer is their mean, 0.5,
  // whatever K; the max-union is the largest K * shape, 0.3.
  FuzzyGrid g(0.05);
  const float shape[3] = {0.2f, 0.5f, 0.8f}, k[3] = {0.9f, 0.6f, 0.3f};
  for (int i = 0; i < 3; ++i) {
    LocalFuzzyMap m;
    m.reset(0.05);
    m.unite(4, 7, k[i] * shape[i], 0.f, shape[i]);
    g.integrate(m);
  }
  EXPECT_NEAR(g.value(Layer::OccupiedMean, 4, 7), 0.5, 1e-6);
  EXPECT_NEAR(g.value(Layer::OccupiedUnion, 4, 7), 0.3, 1e-6);
  // A scan that only crosses the cell as free space leaves the mean alone.
  LocalFuzzyMap free_pass;
  free_pass.reset(0.05);
  free_pass.unite(4, 7, 0.f, 0.9f);
  g.integrate(free_pass);
  EXPECT_NEAR(g.value(Layer::OccupiedMean, 4, 7), 0.5, 1e-6);
  EXPECT_EQ(g.value(Layer::OccupiedMean, 5, 7), 0.f);
}

namespace {
// Every cell of `a` and `b` in the box, field by field, bit for bit.
void expectSameCells(const FuzzyGrid& a, const FuzzyGrid& b, int x0, int y0, int x1, int y1,
                     const char* what) {
  size_t known = 0;
  for (int iy = y0; iy <= y1; ++iy)
    for (int ix = x0; ix <= x1; ++ix) {
      const std::optional<FuzzyGrid::Cell> p = a.cell(ix, iy), q = b.cell(ix, iy);
      ASSERT_EQ(p.has_value(), q.has_value()) << what << " at " << ix << " " << iy;
      if (!p) continue;
      ++known;
      EXPECT_EQ(std::memcmp(&*p, &*q, sizeof(FuzzyGrid::Cell)), 0)
          << what << " at " << ix << " " << iy;
    }
  EXPECT_GT(known, 100u) << what;
}
}  // namespace

TEST(FuzzyGrid, CopyKeepsItsCellsWhileTheOriginalIsWrittenAndTheOtherWayRound) {
  // copy() shares the tiles until one grid writes: each grid must then see
  // its own writes and only those, also for a tile read (cached) just before.
  using namespace fuzzy_slam::testing;
  const ConfidenceModel model(sensorProfile("urg04lx"));
  LocalMapOptions lo;
  const LocalMapBuilder b(model, lo);
  World room;
  room.addBox(-2.0, -1.5, 2.5, 1.8);
  room.addBox(0.6, 0.3, 0.9, 0.6);
  auto build = [&](const Pose2D& p) { return b.build(makeScan(room, p), p); };
  const LocalFuzzyMap first = build(Pose2D(0, 0, 0)), second = build(Pose2D(0.3, 0.2, 0.5)),
                      third = build(Pose2D(-0.4, 0.1, -1.0));
  const int x0 = -50, y0 = -40, x1 = 55, y1 = 40;  // cells: the room and a margin

  FuzzyGrid original(lo.resolution, 0.3, HitPositions::Kept);
  original.integrate(first);
  FuzzyGrid only_first(lo.resolution, 0.3, HitPositions::Kept);
  only_first.integrate(first);
  (void)original.occupied(0, 0);  // a read caches a tile before the copy
  FuzzyGrid snapshot = original.copy();

  original.integrate(second);  // the original goes on: the copy stays as it was
  original.setCell(3, 3, FuzzyGrid::Cell{0.9f, 0.f, 1.f, 0.f, 1.f, 1.f, 0.f, 0.f, 0.f, 1, 0});
  expectSameCells(snapshot, only_first, x0, y0, x1, y1, "the copy after the original's writes");
  FuzzyGrid first_second(lo.resolution, 0.3, HitPositions::Kept);
  first_second.integrate(first);
  first_second.integrate(second);
  first_second.setCell(3, 3, FuzzyGrid::Cell{0.9f, 0.f, 1.f, 0.f, 1.f, 1.f, 0.f, 0.f, 0.f, 1, 0});
  expectSameCells(original, first_second, x0, y0, x1, y1, "the original after its writes");

  snapshot.integrate(third);  // a copy written does not change the original
  FuzzyGrid first_third(lo.resolution, 0.3, HitPositions::Kept);
  first_third.integrate(first);
  first_third.integrate(third);
  expectSameCells(snapshot, first_third, x0, y0, x1, y1, "the copy after its own writes");
  expectSameCells(original, first_second, x0, y0, x1, y1, "the original after the copy's writes");
}

namespace {
// The free cone of a scan: space evidence and passes only, varying from cell
// to cell, over the cells [-40, 40) x [-24, 24) (tiles on both sides of 0).
LocalFuzzyMap freeCone(int scan) {
  LocalFuzzyMap m;
  m.reset(0.05);
  for (int iy = -24; iy < 24; ++iy)
    for (int ix = -40; ix < 40; ++ix) {
      if ((ix * 7 + iy * 3 + scan) % 11 == 0) continue;  // a few cells unseen
      m.unite(ix, iy, 0.f, 0.3f + 0.3f * static_cast<float>(std::sin(0.4 * ix + 0.9 * iy + scan)));
      m.at(ix, iy).passes = static_cast<uint16_t>(1 + (ix & 3));
    }
  return m;
}

uint32_t bits(float v) {
  uint32_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

// Cells a and b field by field, bit for bit.
void expectSameCell(const FuzzyGrid::Cell& a, const FuzzyGrid::Cell& b, int ix, int iy) {
  const float fa[] = {a.occ_peak, a.space_peak, a.occ_evidence, a.space_evidence, a.occ_count,
                      a.occ_mean, a.hit_w,      a.hit_x,        a.hit_y};
  const float fb[] = {b.occ_peak, b.space_peak, b.occ_evidence, b.space_evidence, b.occ_count,
                      b.occ_mean, b.hit_w,      b.hit_x,        b.hit_y};
  for (int f = 0; f < 9; ++f)
    EXPECT_EQ(bits(fa[f]), bits(fb[f])) << "field " << f << " at " << ix << " " << iy;
  EXPECT_EQ(a.hits, b.hits) << ix << " " << iy;
  EXPECT_EQ(a.passes, b.passes) << ix << " " << iy;
}
}  // namespace

TEST(FuzzyGrid, TilesOnlyFreeSpaceCrossedHoldNoObstacleFieldsAndReadAsFullOnes) {
  // `free_only` takes three free cones; `full` the same and, first, one
  // obstacle cell in each of those tiles (its first cell), so that all its
  // tiles hold obstacle fields. Every other cell reads the same in both, bit
  // for bit, in every layer; the free-only tiles cost less than the cells'
  // fields at full size.
  constexpr int S = FuzzyGrid::kTileSize;
  FuzzyGrid free_only(0.05), full(0.05);
  LocalFuzzyMap marks;
  marks.reset(0.05);
  for (int ty = -24 / S - 1; ty <= 24 / S; ++ty)
    for (int tx = -40 / S - 1; tx <= 40 / S; ++tx) marks.unite(tx * S, ty * S, 0.7f, 0.f);
  full.integrate(marks);
  for (int scan = 0; scan < 3; ++scan) {
    free_only.integrate(freeCone(scan));
    full.integrate(freeCone(scan));
  }
  ASSERT_EQ(free_only.tileCount(), full.tileCount());
  const size_t full_size_cells = free_only.tileCount() * S * S * (6 * sizeof(float) + 2);
  EXPECT_LT(free_only.memoryBytes(), full_size_cells);
  EXPECT_LT(free_only.memoryBytes(), full.memoryBytes());

  auto marked = [&](int ix, int iy) { return (ix & (S - 1)) == 0 && (iy & (S - 1)) == 0; };
  const int x0 = -48, y0 = -32, x1 = 47, y1 = 31;  // the tiles and a margin
  size_t known = 0;
  for (int iy = y0; iy <= y1; ++iy)
    for (int ix = x0; ix <= x1; ++ix) {
      if (marked(ix, iy)) continue;
      const std::optional<FuzzyGrid::Cell> p = free_only.cell(ix, iy), q = full.cell(ix, iy);
      ASSERT_EQ(p.has_value(), q.has_value()) << ix << " " << iy;
      if (p) expectSameCell(*p, *q, ix, iy);
      for (Layer layer : {Layer::Occupied, Layer::Space, Layer::Combined, Layer::Known,
                          Layer::OccupiedUnion, Layer::OccupiedMean})
        ASSERT_EQ(bits(free_only.value(layer, ix, iy)), bits(full.value(layer, ix, iy)))
            << static_cast<int>(layer) << " at " << ix << " " << iy;
      const ReadingCounts a = free_only.readings(ix, iy), b = full.readings(ix, iy);
      ASSERT_EQ(a.hits, b.hits);
      ASSERT_EQ(a.passes, b.passes);
      known += free_only.known(ix, iy);
    }
  EXPECT_GT(known, 3000u);
  int bx0, by0, bx1, by1;
  ASSERT_TRUE(free_only.readingBounds(bx0, by0, bx1, by1));
  EXPECT_EQ(bx0, -40);
  EXPECT_EQ(by0, -24);
  EXPECT_EQ(bx1, 39);
  EXPECT_EQ(by1, 23);

  // Registration's windows (a dense copy and one reading the tiles) read
  // zeros from every free-only tile and visit the same tiles as of `full`.
  for (Layer layer : {Layer::OccupiedMean, Layer::OccupiedUnion})
    for (const int far : {60, 5000}) {
      const GridWindow w(free_only, x0, y0, far, y1, layer), v(full, x0, y0, far, y1, layer);
      ASSERT_EQ(w.dense(), far == 60);
      for (double y = -1.7; y < 1.7; y += 0.0173)
        for (double x = -2.3; x < 2.3; x += 0.0191) {
          ASSERT_EQ(w.bilinear(x, y), 0.0) << x << "," << y;
          if (!marked(static_cast<int>(std::floor(x / 0.05)),
                      static_cast<int>(std::floor(y / 0.05)))) {
            ASSERT_EQ(w.known(x, y), v.known(x, y)) << x << "," << y;
          }
        }
      size_t tiles_w = 0, tiles_v = 0;
      w.forEachTile([&](int, int, const float* values) {
        ++tiles_w;
        for (int k = 0; k < S * S; ++k) ASSERT_EQ(bits(values[k]), 0u);
      });
      v.forEachTile([&](int, int, const float*) { ++tiles_v; });
      EXPECT_EQ(tiles_w, tiles_v);
      EXPECT_EQ(tiles_w, free_only.tileCount());
    }
}

TEST(FuzzyGrid, FirstObstacleWriteIntoAFreeOnlyTileKeepsItsFreeValues) {
  FuzzyGrid g(0.05);
  g.integrate(freeCone(0));
  g.integrate(freeCone(1));
  const int x0 = -40, y0 = -24, x1 = 39, y1 = 23;
  std::vector<FuzzyGrid::Cell> before;
  for (int iy = y0; iy <= y1; ++iy)
    for (int ix = x0; ix <= x1; ++ix) before.push_back(g.cell(ix, iy).value());
  const size_t free_bytes = g.memoryBytes();

  // Writing the zeros a free-only tile reads back makes no obstacle fields.
  g.setCell(5, 3, *g.cell(5, 3));
  EXPECT_EQ(g.memoryBytes(), free_bytes);

  LocalFuzzyMap wall = oneCell(5, 3, 0.8f, 0.f);
  wall.at(5, 3).hits = 2;
  g.integrate(wall);
  EXPECT_GT(g.memoryBytes(), free_bytes);
  size_t i = 0;
  for (int iy = y0; iy <= y1; ++iy)
    for (int ix = x0; ix <= x1; ++ix, ++i) {
      const FuzzyGrid::Cell now = *g.cell(ix, iy);
      if (ix != 5 || iy != 3) {
        expectSameCell(now, before[i], ix, iy);
        continue;
      }
      EXPECT_EQ(bits(now.space_peak), bits(before[i].space_peak));
      EXPECT_EQ(bits(now.space_evidence), bits(before[i].space_evidence));
      EXPECT_EQ(now.passes, before[i].passes);
      EXPECT_GT(before[i].space_evidence, 0.f);
      EXPECT_EQ(now.occ_peak, 0.8f);
      EXPECT_EQ(now.occ_evidence, 1.f);
      EXPECT_EQ(now.occ_count, 1.f);
      EXPECT_EQ(now.occ_mean, 1.f);
      EXPECT_EQ(now.hits, 2);
    }

  // A reading that ends in a free-only tile without obstacle evidence (too
  // far for K > 0) keeps its hit; a -0 written is read back as -0.
  LocalFuzzyMap far_end;
  far_end.reset(0.05);
  far_end.at(-30, -20).hits = 1;
  g.integrate(far_end);
  EXPECT_EQ(g.readings(-30, -20).hits, 1u);
  EXPECT_EQ(g.value(Layer::OccupiedMean, -30, -20), 0.f);
  FuzzyGrid::Cell c = *g.cell(30, 20);
  c.occ_evidence = -0.f;
  g.setCell(30, 20, c);
  EXPECT_TRUE(std::signbit(g.cell(30, 20)->occ_evidence));
}
