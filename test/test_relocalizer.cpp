// Relocalizer and the mapper's localization mode: a robot in a mapped
// synthetic world placed from an unknown pose, a kidnapped one found again (also in a
// place that looks like the one it was tracked in),
// a scan of another world placed nowhere, and the frozen map left as it was.
#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <random>

#include "fuzzy_slam/mapper.h"
#include "fuzzy_slam/relocalizer.h"
#include "synthetic_world.h"

using namespace fuzzy_slam;
using namespace fuzzy_slam::testing;

namespace {
// An office of two rooms joined by a door, furniture in both: no symmetry.
World twoRooms() {
  World w;
  // Outer walls of [-3, 10] x [-2.5, 2.5]; the wall x = 5 between the rooms
  // has a doorway for y in [-0.5, 0.5].
  w.segments = {{-3, -2.5, 10, -2.5}, {10, -2.5, 10, 2.5}, {10, 2.5, -3, 2.5},
                {-3, 2.5, -3, -2.5},  {5, -2.5, 5, -0.5},  {5, 0.5, 5, 2.5}};
  // Furniture: officeWorld's in the first room, more in the second.
  w.addBox(1.0, 0.8, 1.6, 1.4);
  w.addBox(-1.5, -1.8, -1.0, -1.2);
  w.addBox(3.2, -1.5, 3.5, -0.4);
  w.segments.push_back({-2.0, 1.2, -0.5, 2.5});
  w.addBox(7.0, 1.0, 8.0, 1.6);
  w.addBox(8.5, -2.0, 9.0, -0.8);
  w.segments.push_back({6.0, -2.5, 6.8, -1.6});
  return w;
}

// A hall whose walls look the same turned half round about its centre, the
// furniture all in its east half: a look-alike place for the walls alone.
World symmetricHall() {
  World w;
  w.addBox(-4, -2, 4, 2);
  w.addBox(1.5, -1.9, 2.5, -1.6);
  w.addBox(3.0, 0.8, 3.6, 1.4);
  w.addBox(2.8, -1.0, 3.3, -0.6);
  w.segments.push_back({1.0, 2.0, 2.0, 1.4});
  w.addBox(0.3, 1.4, 0.9, 1.9);
  w.addBox(0.6, -1.9, 1.2, -1.3);
  w.addBox(3.4, -1.8, 3.9, -1.3);
  w.addBox(2.2, 1.5, 2.8, 1.9);
  w.addBox(1.6, 0.6, 2.0, 1.0);
  w.addBox(3.5, -0.3, 3.9, 0.3);
  w.segments.push_back({1.8, -1.2, 2.4, -0.7});
  w.addBox(0.2, 0.9, 0.6, 1.2);
  w.addBox(0.2, -1.2, 0.5, -0.8);
  return w;
}

// A different building: a long corridor with side rooms.
World otherBuilding() {
  World w;
  w.addBox(-6, -1, 12, 1);
  for (double x = -4; x < 11; x += 3.5) w.addBox(x, 1, x + 0.4, 1.3);
  w.addBox(2, -3, 4, -1);
  return w;
}

// A drive through both rooms and back: forward, turning, forward.
std::vector<Pose2D> drive() {
  std::vector<Pose2D> p{Pose2D(-1.5, 0, 0)};
  auto go = [&](int n, double v, double w) {
    for (int i = 0; i < n; ++i) p.push_back(p.back().compose(Pose2D(v, 0, w)));
  };
  go(180, 0.05, 0.0);  // to x = 7.5 through the door
  go(30, 0.0, 0.105);  // half a turn
  go(160, 0.05, 0.0);  // back
  return p;
}

Scan scanAt(const World& w, const Pose2D& truth, int i) {
  return makeScan(w, truth, LaserSpec(), 0.01, static_cast<uint32_t>(i), 0.1 * i);
}

// A mapper that mapped `w` along `route` with exact odometry (map frame =
// the world's frame: the route starts at the world's origin pose).
Mapper mapped(const World& w, const std::vector<Pose2D>& route, MapperOptions o = {}) {
  Mapper m(o);
  for (size_t i = 0; i < route.size(); ++i)
    m.addScan(scanAt(w, route[i], static_cast<int>(i)), route[0].between(route[i]));
  return m;
}

// The truth of a pose of the drive in the map frame (the map starts at route[0]).
Pose2D inMap(const std::vector<Pose2D>& route, const Pose2D& world) {
  return route[0].between(world);
}
}  // namespace

TEST(Relocalizer, FindsAScanAnywhereInTheMapAtAnyHeading) {
  const World w = twoRooms();
  const auto route = drive();
  Mapper m = mapped(w, route);
  RelocalizationOptions ro;
  Relocalizer r(m.map(), ro, m.options().loop_closure, m.options().registration,
                m.options().odometry_error, DriftBound{0.25, 0.2});
  // Poses metres from the start and at headings far from the drive's.
  for (const Pose2D& truth :
       {Pose2D(3.5, 1.8, 2.5), Pose2D(8.0, 0.0, -1.2), Pose2D(0.0, -1.0, M_PI - 0.3)}) {
    const Scan s = scanAt(w, truth, 7);
    const GlobalMatch g = r.search(m.builder().hitPoints(s), 11);
    const Pose2D t = inMap(route, truth);
    ASSERT_TRUE(g.accepted) << g.reason;
    EXPECT_LT(std::hypot(g.pose.x - t.x, g.pose.y - t.y), 0.05) << g.pose.x << " " << g.pose.y;
    EXPECT_LT(std::abs(normalizeAngleDiff(g.pose.theta - t.theta)), 1.0 * M_PI / 180);
    EXPECT_LT(g.second_score, m.options().loop_closure.ambiguity_ratio * g.best_grid_score);
  }
}

TEST(Relocalizer, ThePlacePrefilterFindsTheWholeSearchsPoseWithFarFewerBounds) {
  // relocalization/place_candidates: the branch and bound near the places
  // whose range profile matches the scan's, against the whole map at every
  // heading (0).
  const World w = twoRooms();
  const auto route = drive();
  Mapper m = mapped(w, route);
  auto make = [&](const Mapper& mm, int candidates) {
    RelocalizationOptions ro;
    ro.place_candidates = candidates;
    return Relocalizer(mm.map(), ro, mm.options().loop_closure, mm.options().registration,
                       mm.options().odometry_error, DriftBound{0.25, 0.2});
  };
  Relocalizer whole = make(m, 0), near = make(m, 10);
  for (const Pose2D& truth :
       {Pose2D(3.5, 1.8, 2.5), Pose2D(8.0, 0.0, -1.2), Pose2D(0.0, -1.0, M_PI - 0.3)}) {
    const std::vector<WeightedPoint> pts = m.builder().hitPoints(scanAt(w, truth, 7));
    const GlobalMatch a = whole.search(pts, 11), b = near.search(pts, 11);
    ASSERT_TRUE(a.accepted) << a.reason;
    ASSERT_TRUE(b.accepted) << b.reason;
    EXPECT_LT(std::hypot(a.pose.x - b.pose.x, a.pose.y - b.pose.y), 0.02);
    EXPECT_LT(std::abs(normalizeAngleDiff(a.pose.theta - b.pose.theta)), 0.5 * M_PI / 180);
    EXPECT_LT(b.bounds * 5, a.bounds) << b.bounds << " vs " << a.bounds;
  }
  // Built on demand, freed by reset.
  EXPECT_GT(near.memoryBytes(), 0u);
  near.reset();
  EXPECT_EQ(near.memoryBytes(), 0u);
}

TEST(Relocalizer, AScanOfAnotherBuildingIsNotPlaced) {
  const World w = twoRooms();
  const auto route = drive();
  Mapper m = mapped(w, route);
  Relocalizer r(m.map(), RelocalizationOptions(), m.options().loop_closure,
                m.options().registration, m.options().odometry_error, DriftBound{0.25, 0.2});
  const World other = otherBuilding();
  auto drive = [&](Relocalizer& reloc, int& placed, int& optima, int& lost) {
    for (int i = 0; i < 40; ++i) {
      const Pose2D truth(-5.0 + 0.4 * i, 0.2 * std::sin(0.3 * i), 0.1 * i);
      const Relocalization x =
          reloc.add(m.builder().hitPoints(scanAt(other, truth, i)), Pose2D(), truth, 5 + i);
      placed += x.placed;
      optima += x.match.accepted;
      lost += x.lost;
    }
  };
  int placed = 0, optima = 0, lost = 0;
  drive(r, placed, optima, lost);
  EXPECT_EQ(placed, 0);
  // Some scans of the corridor do find an unambiguous optimum in the rooms'
  // walls: the next scans' agreement is what refuses them.
  EXPECT_GT(optima, 0);
  EXPECT_GT(lost, 0);
  // The same with each search spread over several scans, every scan
  // computing at most its budget.
  RelocalizationOptions spread;
  spread.bounds_per_scan = 3000;
  spread.lost_bounds_per_scan = 1000;
  Relocalizer s(m.map(), spread, m.options().loop_closure, m.options().registration,
                m.options().odometry_error, DriftBound{0.25, 0.2});
  placed = 0;
  size_t most = 0;
  for (int i = 0; i < 40; ++i) {
    const Pose2D truth(-5.0 + 0.4 * i, 0.2 * std::sin(0.3 * i), 0.1 * i);
    const Relocalization x =
        s.add(m.builder().hitPoints(scanAt(other, truth, i)), Pose2D(), truth, 5 + i);
    placed += x.placed;
    most = std::max(most, x.bounds);
  }
  EXPECT_EQ(placed, 0);
  EXPECT_LE(most, 3003u);
  // ... and with the place prefilter (relocalization/place_candidates).
  RelocalizationOptions near;
  near.place_candidates = 10;
  Relocalizer p(m.map(), near, m.options().loop_closure, m.options().registration,
                m.options().odometry_error, DriftBound{0.25, 0.2});
  placed = optima = lost = 0;
  drive(p, placed, optima, lost);
  EXPECT_EQ(placed, 0);
  EXPECT_GT(lost, 0);
}

TEST(Relocalizer, ASearchSpreadOverScansPlacesTheRobotWhereTheWholeSearchDoes) {
  // relocalization/bounds_per_scan: one global search over about 8 scans,
  // its optimum moved by the odometry to the scan that verifies it.
  const World w = twoRooms();
  const auto route = drive();
  Mapper m = mapped(w, route);
  std::vector<Pose2D> second{Pose2D(8.0, -0.5, 2.8)};
  for (int i = 0; i < 80; ++i) second.push_back(second.back().compose(Pose2D(0.04, 0, 0.01)));
  auto make = [&](int bounds_per_scan) {
    RelocalizationOptions ro;
    ro.bounds_per_scan = bounds_per_scan;
    return Relocalizer(m.map(), ro, m.options().loop_closure, m.options().registration,
                       m.options().odometry_error, DriftBound{0.25, 0.2});
  };
  Relocalizer whole = make(0);
  const GlobalMatch g = whole.search(m.builder().hitPoints(scanAt(w, second[0], 100)), 100);
  ASSERT_TRUE(g.accepted) << g.reason;
  const int per_scan = static_cast<int>(g.bounds / 8) + 1;
  struct Placed {
    size_t scan = 0;
    Pose2D pose;
    size_t most_bounds = 0;
  };
  auto relocalize = [&](Relocalizer& r) {
    std::optional<Placed> out;
    size_t most = 0;
    for (size_t i = 0; i < second.size() && !out; ++i) {
      const Relocalization x = r.add(m.builder().hitPoints(scanAt(w, second[i], 100 + int(i))),
                                     Pose2D(), second[0].between(second[i]), 100 + i);
      most = std::max(most, x.bounds);
      if (x.placed) out = Placed{i, x.laser_pose, most};
    }
    return out;
  };
  const auto at_once = relocalize(whole);
  Relocalizer spread = make(per_scan);
  const auto spread_out = relocalize(spread);
  ASSERT_TRUE(at_once);
  ASSERT_TRUE(spread_out);
  EXPECT_EQ(at_once->scan, 2u);  // the search's scan and two agreeing
  EXPECT_GE(spread_out->scan, 7u);
  EXPECT_LE(spread_out->scan, 12u);
  EXPECT_LE(spread_out->most_bounds, static_cast<size_t>(per_scan) + 3);
  const Pose2D t = inMap(route, second[spread_out->scan]);
  EXPECT_LT(std::hypot(spread_out->pose.x - t.x, spread_out->pose.y - t.y), 0.05);
  EXPECT_LT(std::abs(normalizeAngleDiff(spread_out->pose.theta - t.theta)), 1.0 * M_PI / 180);
  // A search in progress holds its open nodes; once placed, the search's
  // levels are freed.
  EXPECT_EQ(spread.memoryBytes(), 0u);
}

TEST(Localization, PlacesTheRobotFromAnUnknownPoseWithinAFewScans) {
  const World w = twoRooms();
  const auto route = drive();
  Mapper m = mapped(w, route);
  m.startLocalization();
  EXPECT_EQ(m.localizationState(), LocalizationState::Relocalizing);
  // A second drive starting metres away from the first and turned round,
  // with its own odometry frame.
  std::vector<Pose2D> second{Pose2D(8.0, -0.5, 2.8)};
  for (int i = 0; i < 60; ++i) second.push_back(second.back().compose(Pose2D(0.04, 0, 0.01)));
  std::optional<size_t> first_placed;
  double worst = 0.0;
  for (size_t i = 0; i < second.size(); ++i) {
    const MapperResult r =
        m.addScan(scanAt(w, second[i], 100 + static_cast<int>(i)), second[0].between(second[i]));
    if (r.localization == LocalizationState::Localized) {
      if (!first_placed) first_placed = i;
      const Pose2D t = inMap(route, second[i]);
      worst = std::max(worst, std::hypot(r.base_pose.x - t.x, r.base_pose.y - t.y));
    } else {
      EXPECT_FALSE(first_placed) << "lost again at scan " << i << ": " << r.message;
    }
  }
  ASSERT_TRUE(first_placed);
  EXPECT_LE(*first_placed, 5u);
  EXPECT_LT(worst, 0.05);
}

namespace {
// A localization along `truth`, the robot carried at scan `kidnap` (the
// wheels say it drove 4 cm on): where it left Localized after the kidnapping,
// where it was localized again (each pose from there checked against the
// truth), and how far the last scan's pose is from the truth (m).
struct Kidnapping {
  std::optional<size_t> lost, found;
  double last_off = 0.0;
};
Kidnapping localizeKidnapped(Mapper& m, const World& w, const std::vector<Pose2D>& route,
                             const std::vector<Pose2D>& truth, size_t kidnap, int first_seed) {
  Kidnapping k;
  Pose2D odom;
  for (size_t i = 0; i < truth.size(); ++i) {
    if (i > 0 && i != kidnap) odom = odom.compose(truth[i - 1].between(truth[i]));
    if (i == kidnap) odom = odom.compose(Pose2D(0.04, 0, 0));
    const MapperResult r = m.addScan(scanAt(w, truth[i], first_seed + static_cast<int>(i)), odom);
    if (i + 1 == kidnap) {
      EXPECT_EQ(r.localization, LocalizationState::Localized) << r.message;
    }
    if (i >= kidnap && !k.lost && r.localization != LocalizationState::Localized) k.lost = i;
    if (k.lost && !k.found && r.localization == LocalizationState::Localized) k.found = i;
    const Pose2D t = inMap(route, truth[i]);
    k.last_off = std::hypot(r.base_pose.x - t.x, r.base_pose.y - t.y);
    if (k.found) {
      EXPECT_LT(k.last_off, 0.05) << "scan " << i;
    }
  }
  return k;
}
}  // namespace

TEST(Localization, AKidnappedRobotIsFoundAgain) {
  const World w = twoRooms();
  const auto route = drive();
  Mapper m = mapped(w, route);
  m.startLocalization();
  // Localized in the first room, then carried into the second (the odometry
  // does not see it) and driven on.
  std::vector<Pose2D> truth{Pose2D(-1.0, -0.5, 0.3)};
  for (int i = 0; i < 30; ++i) truth.push_back(truth.back().compose(Pose2D(0.04, 0, 0.0)));
  const size_t kidnap = truth.size();
  truth.push_back(Pose2D(8.2, 0.2, -2.0));
  for (int i = 0; i < 60; ++i) truth.push_back(truth.back().compose(Pose2D(0.03, 0, 0.01)));
  const Kidnapping k = localizeKidnapped(m, w, route, truth, kidnap, 300);
  ASSERT_TRUE(k.lost);
  EXPECT_LE(*k.lost - kidnap, m.options().max_consecutive_failures);
  ASSERT_TRUE(k.found);
  EXPECT_LE(*k.found - *k.lost, 10u);
}

TEST(Localization, AKidnappedRobotInALookAlikePlaceIsFoundAgain) {
  // Carried to the pose turned half round about the hall's centre: its scans
  // register where the tracking was (only the furniture disagrees). The global
  // check of the weakly registered scans (relocalization/check_every) finds
  // it; without it the tracking follows the look-alike place.
  const World w = symmetricHall();
  std::vector<Pose2D> route{Pose2D(-3.0, 0, 0)};
  auto go = [&](int n, double v, double turn) {
    for (int i = 0; i < n; ++i) route.push_back(route.back().compose(Pose2D(v, 0, turn)));
  };
  go(120, 0.05, 0.0);
  go(30, 0.0, 0.105);
  go(120, 0.05, 0.0);
  // Localized in the furnished half, then carried into the bare one.
  std::vector<Pose2D> truth{Pose2D(0.5, 0.3, 0.0)};
  for (int i = 0; i < 30; ++i) truth.push_back(truth.back().compose(Pose2D(0.04, 0, 0.0)));
  const size_t kidnap = truth.size();
  const Pose2D next = truth.back().compose(Pose2D(0.04, 0, 0));
  truth.push_back(Pose2D(-next.x, -next.y, next.theta + M_PI));
  for (int i = 0; i < 40; ++i) truth.push_back(truth.back().compose(Pose2D(0.03, 0, 0.0)));
  for (const int check_every : {20, 0}) {
    SCOPED_TRACE("check_every " + std::to_string(check_every));
    MapperOptions o;
    o.relocalization.check_every = check_every;
    Mapper m = mapped(w, route, o);
    m.startLocalization();
    const Kidnapping k = localizeKidnapped(m, w, route, truth, kidnap, 900);
    if (check_every > 0) {
      ASSERT_TRUE(k.lost);
      EXPECT_LE(*k.lost - kidnap, static_cast<size_t>(check_every));
      ASSERT_TRUE(k.found);
      EXPECT_LE(*k.found - *k.lost, 10u);
    } else {
      EXPECT_FALSE(k.lost);
      EXPECT_GT(k.last_off, 1.0);  // tracked in the look-alike place, metres off
    }
  }
}

TEST(Localization, TheFrozenMapDoesNotChange) {
  const World w = twoRooms();
  const auto route = drive();
  Mapper m = mapped(w, route);
  m.startLocalization();
  const uint64_t version = m.mapVersion();
  const size_t integrated = m.scansIntegrated();
  const size_t mapped_path = m.trajectory().size();
  const DenseLayer before = m.map().cropAll(Layer::Combined);
  // Scans of a changed world (a new box in the first room) and of places the
  // drive never saw well.
  World changed = w;
  changed.addBox(0.0, -0.6, 0.4, -0.2);
  for (int i = 0; i < 40; ++i)
    m.addScan(scanAt(changed, route[static_cast<size_t>(i * 5)], 500 + i),
              route[0].between(route[static_cast<size_t>(i * 5)]));
  EXPECT_EQ(m.localizationState(), LocalizationState::Localized);
  EXPECT_EQ(m.mapVersion(), version);
  EXPECT_EQ(m.scansIntegrated(), integrated);
  EXPECT_EQ(m.trajectory().size(), mapped_path);
  const DenseLayer after = m.map().cropAll(Layer::Combined);
  ASSERT_EQ(before.width, after.width);
  ASSERT_EQ(before.height, after.height);
  EXPECT_EQ(before.data, after.data);
}

TEST(Localization, WithoutAMapItSaysLost) {
  MapperOptions o;
  o.mode = MapperMode::Localization;
  Mapper m(o);
  const MapperResult r = m.addScan(scanAt(officeWorld(), Pose2D(), 0), Pose2D());
  EXPECT_EQ(r.localization, LocalizationState::Lost);
  EXPECT_EQ(r.status, MapperResult::Status::RegistrationFailed);
  EXPECT_TRUE(m.map().empty());
}

TEST(Localization, ResumedMappingFromAnUnknownPoseGoesOnFromWhereTheScansArePlaced) {
  // Issue 21 item 2: the first room mapped; a new drive starts somewhere in
  // it, its pose not given, and goes on into the second room. Its first scans
  // are placed by the global search, then they are mapped from there.
  const World w = twoRooms();
  const std::vector<Pose2D> full = drive();
  const std::vector<Pose2D> route(full.begin(), full.begin() + 90);  // to x = 3 m
  Mapper m = mapped(w, route);
  auto knownInSecondRoom = [&]() {
    const double res = m.map().resolution();
    size_t n = 0;
    for (double x = 6.0; x < 9.8; x += res)
      for (double y = -2.3; y < 2.3; y += res) {
        const Pose2D c = inMap(route, Pose2D(x, y, 0));
        n += m.map().known(m.map().cellIndex(c.x), m.map().cellIndex(c.y));
      }
    return n;
  };
  const size_t known_before = knownInSecondRoom();
  const size_t mapped_before = m.trajectory().size();
  m.resumeByRelocalization();
  EXPECT_TRUE(m.localizing());
  std::vector<Pose2D> second{Pose2D(0.5, -0.8, 0.4)};
  for (int i = 0; i < 25; ++i) second.push_back(second.back().compose(Pose2D(0.02, 0, -0.016)));
  for (int i = 0; i < 150; ++i) second.push_back(second.back().compose(Pose2D(0.05, 0, 0)));
  std::optional<size_t> placed;
  double worst = 0.0;
  for (size_t i = 0; i < second.size(); ++i) {
    const MapperResult r =
        m.addScan(scanAt(w, second[i], 700 + static_cast<int>(i)), second[0].between(second[i]));
    if (r.relocalized) {
      ASSERT_FALSE(placed);
      placed = i;
      EXPECT_NE(r.message.find("mapping resumes"), std::string::npos) << r.message;
    }
    if (placed) {
      const Pose2D t = inMap(route, second[i]);
      worst = std::max(worst, std::hypot(r.base_pose.x - t.x, r.base_pose.y - t.y));
    }
    if (placed && i > *placed) {
      EXPECT_EQ(r.status, MapperResult::Status::Registered) << "scan " << i << ": " << r.message;
      EXPECT_EQ(r.localization, LocalizationState::Off);
    }
  }
  ASSERT_TRUE(placed);
  EXPECT_LE(*placed, 5u);
  EXPECT_FALSE(m.localizing());
  EXPECT_LT(worst, 0.05);
  // Every scan after the placed one mapped, and the second room with them.
  EXPECT_EQ(m.trajectory().size(), mapped_before + second.size() - *placed - 1);
  EXPECT_GT(knownInSecondRoom(), known_before + 1000);
}
