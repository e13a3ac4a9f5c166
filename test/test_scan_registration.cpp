// ScanRegistration against a map built from a scan at a known pose: it finds
// the true pose from a wrong prediction, crops as eqs. 8-9 say, and reports
// failure instead of returning a wrong pose silently.
#include <gtest/gtest.h>

#include <cmath>

#include "fuzzy_slam/fuzzy_grid.h"
#include "fuzzy_slam/local_map_builder.h"
#include "fuzzy_slam/scan_registration.h"
#include "synthetic_world.h"

using namespace fuzzy_slam;
using namespace fuzzy_slam::testing;

namespace {
struct Fixture {
  ConfidenceModel model{sensorProfile("urg04lx")};
  LocalMapBuilder builder{model, LocalMapOptions()};
  FuzzyGrid grid{0.05, 0.3, HitPositions::Kept};  // the hit refinement reads them
  World world = officeWorld();
  Fixture() {
    for (const Pose2D& p : {Pose2D(0, 0, 0), Pose2D(0.5, 0.2, 0.5)})
      grid.integrate(builder.build(makeScan(world, p, LaserSpec(), 0.01, 3), p));
  }
  // Scan `seed` of the rooms: its true pose, a prediction 10 cm and 2.5 deg
  // off, its points.
  struct Case {
    Pose2D truth, predicted;
    std::vector<WeightedPoint> points;
  };
  Case scanCase(uint64_t seed) const {
    const Pose2D truth(0.6 + 0.03 * seed, -0.3, 0.2 + 0.02 * seed);
    const Pose2D predicted(truth.x + 0.08, truth.y - 0.06, truth.theta + 2.5 * M_PI / 180);
    return {truth, predicted, builder.hitPoints(makeScan(world, truth, LaserSpec(), 0.01, seed))};
  }
};
}  // namespace

TEST(ScanRegistration, RecoversTheTruePoseFromAWrongPrediction) {
  Fixture f;
  const ScanRegistration reg;
  int ok = 0;
  for (uint64_t seed = 1; seed <= 10; ++seed) {
    const auto [truth, predicted, pts] = f.scanCase(seed);
    const RegistrationResult r = reg.registerScan(pts, f.grid, predicted, seed);
    ASSERT_TRUE(r.ok) << r.failure;
    EXPECT_GT(r.score, 0.3);
    const double e = std::hypot(r.pose.x - truth.x, r.pose.y - truth.y);
    const double et = std::abs(normalizeAngle(r.pose.theta - truth.theta));
    // 0.75 deg: every point counts the same by default
    // (RegistrationOptions::confidence_weights), and here the far points carry
    // the URG profile's wide bands (1 % of the range); weighted by K the
    // errors were 0.1-0.5 deg, uniform 0.05-0.65 deg.
    ok += e < 0.03 && et < 0.75 * M_PI / 180;
    std::printf("seed %d: error %.3f m %.2f deg score %.3f\n", static_cast<int>(seed), e,
                et * 180 / M_PI, r.score);
    // Covariance: symmetric, positive diagonal.
    EXPECT_GT(r.cov[0], 0);
    EXPECT_GT(r.cov[4], 0);
    EXPECT_GT(r.cov[8], 0);
    EXPECT_DOUBLE_EQ(r.cov[1], r.cov[3]);
  }
  EXPECT_GE(ok, 9) << "within 3 cm (0.6 cell) and 0.75 deg in at least 9 of 10 seeds";
}

// The max-union layer places a wall only to the cell; the refinement on the
// map's mean hits brings the pose within the cell (the 2 cm / 0.4 cell bias
// of walls lying on cell borders, left by the search alone).
TEST(ScanRegistration, HitRefinementRemovesTheCellQuantization) {
  Fixture f;
  RegistrationOptions on_options, off_options;
  on_options.hit_refine_iterations = 10;
  off_options.hit_refine_iterations = 0;
  const ScanRegistration on(on_options), off(off_options);
  double err_on = 0, err_off = 0;
  for (uint64_t seed = 1; seed <= 10; ++seed) {
    const auto [truth, predicted, pts] = f.scanCase(seed);
    const RegistrationResult a = on.registerScan(pts, f.grid, predicted, seed);
    const RegistrationResult b = off.registerScan(pts, f.grid, predicted, seed);
    ASSERT_TRUE(a.ok && b.ok);
    err_on += std::hypot(a.pose.x - truth.x, a.pose.y - truth.y) / 10;
    err_off += std::hypot(b.pose.x - truth.x, b.pose.y - truth.y) / 10;
  }
  std::printf("mean position error: %.4f m with the hit refinement, %.4f m without\n", err_on,
              err_off);
  EXPECT_LT(err_on, 0.7 * err_off);
  EXPECT_LT(err_on, 0.3 * 0.05) << "within 0.3 cell on average";
}

TEST(ScanRegistration, CropKeepsOnlyThePredictedOverlap) {
  Fixture f;
  const ScanRegistration reg;
  const Scan s = makeScan(f.world, Pose2D(0.2, 0, 0));
  const auto pts = f.builder.hitPoints(s);
  const RegistrationReference ref = reg.cropReference(pts, f.grid, Pose2D(0.2, 0, 0));
  // Eq. 8: at the right place nearly all points land on known cells ...
  const Pose2D here(0.2, 0, 0), far(30, 0, 0);
  EXPECT_GT(reg.cropPoints(pts, reg.referenceWindow(pts, f.grid, here), here).size(),
            0.9 * pts.size());
  // ... predicted 30 m away, none does.
  EXPECT_TRUE(reg.cropPoints(pts, reg.referenceWindow(pts, f.grid, far), far).empty());
  // Eq. 9: the reference window covers the footprint, not the whole map.
  EXPECT_LT(ref.sharp.width * ref.sharp.resolution, 2 * (4.095 + 0.15 + 0.5) + 4.2);
}

TEST(ScanRegistration, ReportsFailureInsteadOfAWrongPose) {
  Fixture f;
  const ScanRegistration reg;
  const Scan s = makeScan(f.world, Pose2D(0.2, 0, 0));
  const auto pts = f.builder.hitPoints(s);
  // Nothing known there.
  RegistrationResult r = reg.registerScan(pts, f.grid, Pose2D(40, 40, 0), 1);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.failure.find("overlap"), std::string::npos) << r.failure;
  // An empty reference and an empty scan.
  r = reg.registerScan(pts, FuzzyGrid(), Pose2D(), 1);
  EXPECT_FALSE(r.ok);
  r = reg.registerScan({}, f.grid, Pose2D(), 1);
  EXPECT_FALSE(r.ok);
  // A scan of a different world on top of known cells: score too low.
  World other;
  other.addBox(-0.7, -0.7, 0.7, 0.7);
  RegistrationOptions o;
  o.min_overlap = 0.0;
  const RegistrationResult bad = ScanRegistration(o).registerScan(
      f.builder.hitPoints(makeScan(other, Pose2D())), f.grid, Pose2D(), 1);
  EXPECT_FALSE(bad.ok);
  EXPECT_NE(bad.failure.find("score"), std::string::npos) << bad.failure;
}

TEST(ScanRegistration, SameSeedSameResult) {
  Fixture f;
  const ScanRegistration reg;
  const Scan s = makeScan(f.world, Pose2D(0.7, -0.2, 0.3), LaserSpec(), 0.01, 5);
  const auto a = reg.registerScan(f.builder.hitPoints(s), f.grid, Pose2D(0.75, -0.25, 0.32), 7);
  const auto b = reg.registerScan(f.builder.hitPoints(s), f.grid, Pose2D(0.75, -0.25, 0.32), 7);
  EXPECT_EQ(a.pose.x, b.pose.x);
  EXPECT_EQ(a.pose.y, b.pose.y);
  EXPECT_EQ(a.pose.theta, b.pose.theta);
}

// Eq. (8) with a tolerance: the room's top wall (y = 2.5) was seen only from
// inside, so the cells just behind it are unknown. A point a little behind
// the wall must stay, as a point a little in front of it (on seen free space)
// does; else the crop keeps only the points that pull the scan one way.
TEST(ScanRegistration, CropKeepsPointsJustBehindASeenWall) {
  Fixture f;
  const double behind = 2.58, far_behind = 2.8;
  ASSERT_TRUE(f.grid.known(f.grid.cellIndex(0.2), f.grid.cellIndex(2.5)));
  ASSERT_FALSE(f.grid.known(f.grid.cellIndex(0.2), f.grid.cellIndex(behind)));
  ASSERT_FALSE(f.grid.known(f.grid.cellIndex(0.2), f.grid.cellIndex(far_behind)));
  const std::vector<WeightedPoint> pts = {
      {{0.2, 2.3}, 1.f}, {{0.2, 2.5}, 1.f}, {{0.2, behind}, 1.f}, {{0.2, far_behind}, 1.f}};
  RegistrationOptions strict_options;
  strict_options.crop_tolerance = 0.0;
  const ScanRegistration strict(strict_options), tolerant;  // default: one 0.05 m cell
  const Pose2D at;
  auto kept = [&](const ScanRegistration& r) {
    std::vector<double> ys;
    for (const auto& wp : r.cropPoints(pts, r.referenceWindow(pts, f.grid, at), at))
      ys.push_back(wp.p.y);
    return ys;
  };
  EXPECT_EQ(kept(strict), (std::vector<double>{2.3, 2.5}));
  EXPECT_EQ(kept(tolerant), (std::vector<double>{2.3, 2.5, behind}));
}

namespace {
// The fuzzy overlap as its definition sums it, point by point in the
// window's cell units (what ScanRegistration::overlapScore must give exactly).
double overlapPointByPoint(const std::vector<WeightedPoint>& points, const GridWindow& window,
                           const Pose2D& pose) {
  const double inv = 1.0 / window.resolution();
  const double c = std::cos(pose.theta) * inv, s = std::sin(pose.theta) * inv;
  const double tx = pose.x * inv - window.originU(), ty = pose.y * inv - window.originV();
  double num = 0.0, den = 0.0;
  for (const WeightedPoint& wp : points) {
    num += wp.w * window.bilinearLocal(tx + c * wp.p.x - s * wp.p.y, ty + s * wp.p.x + c * wp.p.y);
    den += wp.w;
  }
  return den > 0 ? num / den : 0.0;
}
}  // namespace

TEST(ScanRegistration, OverlapScoreIsThePointByPointSumBitForBit) {
  Fixture f;
  const Pose2D at(0.3, -0.1, 0.25);
  std::vector<WeightedPoint> pts = f.builder.hitPoints(makeScan(f.world, at, LaserSpec(), 0.01, 7));
  // The registration's window (a dense copy of the layer) and a large one
  // read from the tiles.
  const GridWindow dense = ScanRegistration().referenceWindow(pts, f.grid, at);
  const GridWindow tiled(f.grid, -80, -80, 700, 700);
  // Points beyond the windows' edges, and a count that is no multiple of four.
  pts.push_back({{-9.0, 0.2}, 1.f});
  pts.push_back({{0.1, 40.0}, 1.f});
  pts.push_back({{30.0, -30.0}, 1.f});
  while (pts.size() % 4 != 3) pts.pop_back();
  std::vector<WeightedPoint> weighted = pts;
  for (size_t k = 0; k < weighted.size(); ++k) weighted[k].w = 0.3f + 0.01f * (k % 50);
  ASSERT_TRUE(dense.dense());
  ASSERT_FALSE(tiled.dense());
  for (const GridWindow* w : {&dense, &tiled})
    for (const auto* p : {&pts, &weighted})
      for (const Pose2D& pose : {at, Pose2D(0.33, -0.12, 0.27), Pose2D(-2.0, 1.5, 2.0)}) {
        const double score = ScanRegistration::overlapScore(*p, *w, pose);
        EXPECT_EQ(score, overlapPointByPoint(*p, *w, pose));
        EXPECT_EQ(score, ScanRegistration::overlapScore(OverlapPoints(*p), *w, pose));
      }
  // At the scan's pose most points land on the walls they came from.
  EXPECT_GT(ScanRegistration::overlapScore(pts, dense, at), 0.5);
  EXPECT_EQ(ScanRegistration::overlapScore(pts, dense, at),
            ScanRegistration::overlapScore(pts, tiled, at));
  EXPECT_EQ(ScanRegistration::overlapScore(std::vector<WeightedPoint>(), dense, at), 0.0);
}

namespace {
// The registration read point by point: no surface reads, no flatness test.
RegistrationOptions pointByPoint() {
  RegistrationOptions o;
  o.surface_reach = 0.0, o.degenerate_curvature_ratio = 0.0;
  return o;
}

// A road between walls 14 m to the left and 16 m to the right, parallel to
// the motion, optionally a short face 30 m ahead; a SICK LMS (0.5 deg beams);
// the map of one scan from the standing pose.
struct Road {
  ConfidenceModel model{sensorProfile("sick_lms")};
  LocalMapBuilder builder{model, LocalMapOptions()};
  World world;
  LaserSpec sick;
  FuzzyGrid grid{0.05, 0.3};
  const Pose2D standing{0, 0, 0}, truth{0.12, 0, 0};
  explicit Road(bool face_ahead) {
    world.segments = {{-60, 14, 60, 14}, {-60, -16, 60, -16}};
    if (face_ahead) world.segments.push_back({30, -4, 30, 4});
    sick.beams = 361, sick.angle_min = -M_PI / 2, sick.increment = 0.5 * M_PI / 180;
    sick.range_min = 0.1, sick.range_max = 80.0;
    grid.integrate(builder.build(makeScan(world, standing, sick, 0.0005, 1), standing));
  }
  std::vector<WeightedPoint> pointsAtTruth(uint32_t seed) const {
    return builder.hitPoints(makeScan(world, truth, sick, 0.0005, 1 + seed));
  }
};
}  // namespace

// Read point by point, the walls' hit blobs, drawn one beam apart, hold a
// scan from 0.12 m further on at the standing pose; with surface reads the
// walls do not tell along the road and the face ahead places the scan.
TEST(ScanRegistration, SurfaceReadsLetTheFaceAheadPlaceAScanAlongParallelWalls) {
  const Road road(true);
  const RegistrationOptions plain = pointByPoint();
  RegistrationOptions surface = plain;
  surface.surface_reach = 1.0, surface.surface_reads_in_search = true;
  // Down to 2 cells: at 0.2 m the nearer wall points, 0.1-0.2 m apart and
  // still between blobs, leave a ripple along the road as large as the face.
  surface.surface_min_gap = 0.1;
  int held_back = 0, placed = 0;
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    const auto pts = road.pointsAtTruth(seed);
    const RegistrationResult a =
        ScanRegistration(plain).registerScan(pts, road.grid, road.truth, seed);
    const RegistrationResult b =
        ScanRegistration(surface).registerScan(pts, road.grid, road.truth, seed);
    ASSERT_TRUE(a.ok && b.ok) << a.failure << b.failure;
    std::printf("seed %d: x %.3f point by point, %.3f with surface reads (truth %.2f)\n",
                static_cast<int>(seed), a.pose.x, b.pose.x, road.truth.x);
    held_back += std::abs(a.pose.x - road.standing.x) < 0.04;
    placed += std::abs(b.pose.x - road.truth.x) < 0.03 && std::abs(b.pose.y - road.truth.y) < 0.03;
  }
  EXPECT_GE(held_back, 4) << "the defect surface reads address: the scan held at the standing pose";
  EXPECT_EQ(placed, 5) << "with surface reads, within 3 cm of the truth";
}

// The same road without the face ahead: nothing tells the motion along it.
// Dropping the correction along the direction the score does not curve
// keeps the prediction there and still corrects across the road (surface
// reads in the search as well).
TEST(ScanRegistration, DegenerateDirectionKeepsThePredictionAlongTheRoad) {
  const Road road(false);
  RegistrationOptions o;
  o.surface_reach = 1.0, o.surface_min_gap = 0.1, o.degenerate_curvature_ratio = 0.05;
  o.surface_reads_in_search = true, o.flatness_min_surface_share = 0.0;
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    const Pose2D predicted(0.10, 0.06, 0.0);  // 2 cm short, 6 cm off to the side
    const RegistrationResult r =
        ScanRegistration(o).registerScan(road.pointsAtTruth(seed), road.grid, predicted, seed);
    ASSERT_TRUE(r.ok) << r.failure;
    EXPECT_NEAR(r.pose.x, predicted.x, 0.01) << "seed " << seed;
    EXPECT_NEAR(r.pose.y, road.truth.y, 0.03) << "seed " << seed;  // as RecoversTheTruePose...
  }
}

namespace {
// The flatness test on surface reads at the point-by-point optimum
// (RegistrationOptions::surface_reads_in_search false).
RegistrationOptions flatnessOnSurfaceReads() {
  RegistrationOptions o;
  o.surface_reach = 1.0, o.surface_min_gap = 0.1, o.degenerate_curvature_ratio = 0.05;
  o.surface_reads_in_search = false;
  o.flatness_min_surface_share = 0.5;
  return o;
}
}  // namespace

// The road without the face, searched point by point: the blobs hold the scan
// at the standing pose, and the point-by-point score curves along the road
// there, so a flatness test on it does not trip. Read along the surfaces at
// that optimum the score is flat along the road: the prediction holds there.
TEST(ScanRegistration, FlatnessOnSurfaceReadsKeepsThePredictionAlongTheRoad) {
  const Road road(false);
  const RegistrationOptions plain = pointByPoint();
  RegistrationOptions point_flatness = plain;
  point_flatness.degenerate_curvature_ratio = 0.05, point_flatness.flatness_min_surface_share = 0;
  const RegistrationOptions rule = flatnessOnSurfaceReads();
  int held_back = 0, point_held_back = 0;
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    const Pose2D predicted(0.10, 0.06, 0.0);  // 2 cm short, 6 cm off to the side
    const auto pts = road.pointsAtTruth(seed);
    const RegistrationResult a =
        ScanRegistration(plain).registerScan(pts, road.grid, predicted, seed);
    const RegistrationResult p =
        ScanRegistration(point_flatness).registerScan(pts, road.grid, predicted, seed);
    const RegistrationResult r =
        ScanRegistration(rule).registerScan(pts, road.grid, predicted, seed);
    ASSERT_TRUE(a.ok && p.ok && r.ok) << a.failure << p.failure << r.failure;
    std::printf("seed %d: x %.3f point by point, %.3f with its flatness test, %.3f with the rule\n",
                static_cast<int>(seed), a.pose.x, p.pose.x, r.pose.x);
    held_back += std::abs(a.pose.x - road.standing.x) < 0.04;
    point_held_back += std::abs(p.pose.x - road.standing.x) < 0.04;
    EXPECT_NEAR(r.pose.x, predicted.x, 0.01) << "seed " << seed;
    EXPECT_NEAR(r.pose.y, road.truth.y, 0.03) << "seed " << seed;
  }
  EXPECT_GE(held_back, 4) << "the stall: point by point the scan is held at the standing pose";
  EXPECT_GE(point_held_back, 4) << "point by point the road does not look flat";
}

// Among the office world's rooms the score curves along every direction: the
// flatness test does not trip, whatever the share of points read along
// surfaces, and the registration is the point-by-point one, bit for bit.
TEST(ScanRegistration, FlatnessOnSurfaceReadsDoesNotTripInAClutteredScene) {
  Fixture f;
  const ScanRegistration plain(pointByPoint());
  for (const double share : {0.0, 0.5}) {
    RegistrationOptions o = flatnessOnSurfaceReads();
    o.flatness_min_surface_share = share;
    const ScanRegistration rule(o);
    for (uint64_t seed = 1; seed <= 10; ++seed) {
      const auto [truth, predicted, pts] = f.scanCase(seed);
      const RegistrationResult a = plain.registerScan(pts, f.grid, predicted, seed);
      const RegistrationResult r = rule.registerScan(pts, f.grid, predicted, seed);
      ASSERT_TRUE(a.ok && r.ok) << a.failure << r.failure;
      EXPECT_EQ(r.pose.x, a.pose.x) << "share " << share << " seed " << seed;
      EXPECT_EQ(r.pose.y, a.pose.y) << "share " << share << " seed " << seed;
      EXPECT_EQ(r.pose.theta, a.pose.theta) << "share " << share << " seed " << seed;
      EXPECT_EQ(r.score, a.score) << "share " << share << " seed " << seed;
    }
  }
}

// The road's points nearly all read along its walls, but not every one (the
// first and last beams have one neighbour): asking for all of them leaves the
// registration the point-by-point one, held at the standing pose.
TEST(ScanRegistration, FlatnessNeedsTheShareOfPointsReadAlongSurfaces) {
  const Road road(false);
  RegistrationOptions every = flatnessOnSurfaceReads();
  every.flatness_min_surface_share = 1.0;
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    const Pose2D predicted(0.10, 0.06, 0.0);
    const auto pts = road.pointsAtTruth(seed);
    const RegistrationResult a =
        ScanRegistration(pointByPoint()).registerScan(pts, road.grid, predicted, seed);
    const RegistrationResult r =
        ScanRegistration(every).registerScan(pts, road.grid, predicted, seed);
    const RegistrationResult half =
        ScanRegistration(flatnessOnSurfaceReads()).registerScan(pts, road.grid, predicted, seed);
    ASSERT_TRUE(a.ok && r.ok && half.ok);
    EXPECT_EQ(r.pose.x, a.pose.x) << "seed " << seed;
    EXPECT_EQ(r.pose.y, a.pose.y) << "seed " << seed;
    EXPECT_NEAR(half.pose.x, predicted.x, 0.01) << "seed " << seed;
  }
}
