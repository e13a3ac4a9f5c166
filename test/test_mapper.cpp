// Mapper: drives through a synthetic office with drifting odometry and
// without any, and checks the estimated path against the truth.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <optional>
#include <random>

#include "fuzzy_slam/mapper.h"
#include "synthetic_world.h"

using namespace fuzzy_slam;
using namespace fuzzy_slam::testing;

namespace {
// A route through the office: forward, a turn in place, forward again.
std::vector<Pose2D> route(int n, double v_per_scan, double w_per_scan) {
  std::vector<Pose2D> p{Pose2D(-1.5, 0, 0)};
  for (int i = 1; i < n; ++i) {
    const bool turning =
        i > n / 3 && i < n / 3 + static_cast<int>(M_PI / std::max(w_per_scan, 1e-9));
    p.push_back(p.back().compose(turning ? Pose2D(0.0, 0, w_per_scan) : Pose2D(v_per_scan, 0, 0)));
  }
  return p;
}

double worstError(const Mapper& m, const std::vector<Pose2D>& truth) {
  // The map frame is the first base pose: compare relative to it.
  double worst = 0;
  for (size_t i = 0; i < m.trajectory().size(); ++i) {
    const Pose2D est = m.trajectory()[i].base_pose;
    const Pose2D ref = truth[0].between(truth[i]);
    worst = std::max(worst, std::hypot(est.x - ref.x, est.y - ref.y));
  }
  return worst;
}
}  // namespace

TEST(Mapper, TracksWithDriftingOdometry) {
  const World w = officeWorld();
  const auto truth = route(60, 0.05, 0.1);
  for (const bool loops : {true, false}) {  // the default, and the scan-to-map mapper alone
    MapperOptions o;
    o.loop_closure.enabled = loops;
    Mapper m(o);
    std::mt19937 rng(3);
    std::normal_distribution<double> n(0, 1);
    Pose2D odom;
    for (size_t i = 0; i < truth.size(); ++i) {
      if (i > 0) {  // odometry: 3 % long, turns 5 % short, plus noise
        const Pose2D d = truth[i - 1].between(truth[i]);
        odom = odom.compose(
            Pose2D(d.x * 1.03 + 0.003 * n(rng), 0.002 * n(rng), d.theta * 0.95 + 0.003 * n(rng)));
      }
      const Scan s = makeScan(w, truth[i], LaserSpec(), 0.01, static_cast<uint32_t>(i), 0.1 * i);
      const MapperResult r = m.addScan(s, odom);
      EXPECT_NE(r.status, MapperResult::Status::Rejected) << r.message;
    }
    EXPECT_EQ(m.trajectory().size(), truth.size()) << loops;
    EXPECT_LT(worstError(m, truth), 0.05) << loops;
    EXPECT_EQ(m.registrationFailures(), 0u) << loops;
    EXPECT_GT(m.scansIntegrated(), 0u) << loops;
    EXPECT_EQ(m.submapGraph().submaps().empty(), !loops);  // and the kept scans in the graph
    EXPECT_EQ(m.keptScans().empty(), loops);
  }
}

TEST(Mapper, TracksATurningRobotAt10HzWithoutOdometry) {
  // 0.5 m/s and 60 deg/s at 10 Hz: 5 cm and 6 deg per scan, no prediction.
  const World w = officeWorld();
  const auto truth = route(60, 0.05, 6.0 * M_PI / 180);
  for (MotionModel model : {MotionModel::None, MotionModel::ConstantVelocity}) {
    MapperOptions o;
    o.motion_model = model;
    Mapper m(o);
    for (size_t i = 0; i < truth.size(); ++i)
      m.addScan(makeScan(w, truth[i], LaserSpec(), 0.01, static_cast<uint32_t>(i), 0.1 * i));
    EXPECT_LT(worstError(m, truth), 0.08) << toString(model);
    const double dth = normalizeAngle(m.trajectory().back().base_pose.theta -
                                      truth[0].between(truth.back()).theta);
    EXPECT_LT(std::abs(dth), 2.0 * M_PI / 180) << toString(model);
  }
}

TEST(Mapper, RejectsBadScansWithoutTouchingTheMap) {
  const World w = officeWorld();
  Mapper m;
  ASSERT_EQ(m.addScan(makeScan(w, Pose2D(), LaserSpec(), 0, 1, 1.0)).status,
            MapperResult::Status::Initialized);
  const uint64_t version = m.mapVersion();
  Scan empty = makeScan(w, Pose2D(), LaserSpec(), 0, 1, 2.0);
  for (auto& r : empty.ranges) r = std::nanf("");
  EXPECT_EQ(m.addScan(empty).status, MapperResult::Status::Rejected);
  // Time going backwards.
  const MapperResult back = m.addScan(makeScan(w, Pose2D(), LaserSpec(), 0, 1, 0.5));
  EXPECT_EQ(back.status, MapperResult::Status::Rejected);
  EXPECT_NE(back.message.find("backwards"), std::string::npos);
  EXPECT_EQ(m.mapVersion(), version);
  EXPECT_EQ(m.trajectory().size(), 1u);
  m.reset();
  EXPECT_TRUE(m.map().empty());
  EXPECT_TRUE(m.trajectory().empty());
}

TEST(Mapper, ReadingsBeyondTheProfilesRatedRangeAreNoReturns) {
  // A URG-04LX reports up to 5.6 m, but eq. (4) is fitted on 20-4095 mm and
  // beyond 4.7 m rises again (K(5 m) = 0.54): such readings must not be
  // written as obstacles. Right half: a wall at 2 m; left half: 5 m.
  Mapper m;  // default profile: urg04lx, range_max 4.095 m
  ASSERT_NEAR(ConfidenceModel(m.options().sensor).kRaw(5.0), 0.54, 0.01);
  Scan s;
  s.stamp = 1.0;
  s.angle_min = -M_PI / 2;
  s.angle_increment = M_PI / 180;
  s.range_max = 5.6;
  for (int k = 0; k <= 180; ++k) s.ranges.push_back(k < 90 ? 2.0f : 5.0f);
  ASSERT_EQ(m.addScan(s).status, MapperResult::Status::Initialized);
  const FuzzyGrid& g = m.map();
  auto occupiedAt = [&](double r, double a) {
    return g.occupied(g.cellIndex(r * std::cos(a)), g.cellIndex(r * std::sin(a)));
  };
  EXPECT_GT(occupiedAt(2.0, -M_PI / 4), 0.3f);
  EXPECT_EQ(occupiedAt(5.0, M_PI / 4), 0.f);
  // With the profile's range_max raised the 5 m wall is a hit again (with
  // eq. (4)'s K), so the limit is what kept it out.
  MapperOptions o;
  o.sensor.range_max = 10.0;
  Mapper wide(o);
  ASSERT_EQ(wide.addScan(s).status, MapperResult::Status::Initialized);
  const FuzzyGrid& gw = wide.map();
  EXPECT_GT(
      gw.occupied(gw.cellIndex(5.0 * std::cos(M_PI / 4)), gw.cellIndex(5.0 * std::sin(M_PI / 4))),
      0.2f);
}

TEST(Mapper, RejectsInvalidOptions) {
  MapperOptions o;
  o.registration.window_xy = -1;
  EXPECT_THROW(Mapper{o}, std::invalid_argument);
  o = MapperOptions();
  o.local_map.resolution = 0;
  EXPECT_THROW(Mapper{o}, std::invalid_argument);
  o = MapperOptions();
  o.unknown_level = 1.5;
  EXPECT_THROW(Mapper{o}, std::invalid_argument);
}

TEST(Mapper, MapsOnAfterLosingTheMapInsteadOfStayingLost) {
  // The robot is carried elsewhere (a gap, a kidnapping) while odometry says
  // it stood still: nothing it sees there matches the map. After
  // max_consecutive_failures scans it maps on from there.
  const World w = officeWorld();
  World far;  // a narrow corridor with a pillar: unlike the office
  far.addBox(-0.8, -4.0, 0.9, 4.0);
  far.addBox(0.3, 1.0, 0.6, 1.3);
  MapperOptions o;
  o.max_consecutive_failures = 5;
  Mapper m(o);
  Pose2D odom;
  m.addScan(makeScan(w, Pose2D(), LaserSpec(), 0.01, 1, 0.0), odom);
  int failed = 0, reanchored_at = -1;
  for (int i = 1; i <= 12; ++i) {
    const MapperResult r =
        m.addScan(makeScan(far, Pose2D(0, 0, 0), LaserSpec(), 0.01, i, 0.1 * i), odom);
    if (r.status == MapperResult::Status::RegistrationFailed) ++failed;
    if (r.reanchored && reanchored_at < 0) reanchored_at = i;
  }
  // It failed 5 times, the 5th was written into the map, and it registers
  // from then on (the corridor seen from the same place is on the map now).
  EXPECT_EQ(reanchored_at, 5);
  EXPECT_EQ(failed, 5);
  EXPECT_EQ(m.trajectory().size(), 13u);
  // With the option off it stays lost.
  o.max_consecutive_failures = 0;
  Mapper lost(o);
  lost.addScan(makeScan(w, Pose2D(), LaserSpec(), 0.01, 1, 0.0), odom);
  size_t lost_failures = 0;
  for (int i = 1; i <= 12; ++i)
    lost_failures +=
        lost.addScan(makeScan(far, Pose2D(0, 0, 0), LaserSpec(), 0.01, i, 0.1 * i), odom).status ==
        MapperResult::Status::RegistrationFailed;
  EXPECT_EQ(lost_failures, 12u);
}

TEST(MotionPredictor, VelocityIsNotExtrapolatedOverLongGaps) {
  MotionPredictor p(MotionModel::ConstantVelocity, 1.0);
  p.update(0.0, Pose2D(0, 0, 0), std::nullopt);
  p.update(0.1, Pose2D(0.05, 0, 0), std::nullopt);  // 0.5 m/s
  EXPECT_NEAR(p.predict(0.2, std::nullopt).x, 0.10, 1e-9);
  EXPECT_NEAR(p.predict(10.1, std::nullopt).x, 0.55, 1e-9);  // at most 1 s of motion
}

TEST(Mapper, FarSeeingScansUpdateTheMapLessOften) {
  // 2 m of straight driving, 5 cm per scan, in a hall whose walls lie 15-20 m
  // away (median range ~17 m) and in a room 1.5-2 m wide. The map is
  // updated every map_update_distance (0.1 m), or every
  // map_update_range_fraction (0.03) of the median range when that is more:
  // about every 0.5 m in the hall, every 0.1 m in the room.
  auto integrations = [](double half_width, double fraction) {
    World w;
    w.addBox(-half_width, -half_width, half_width + 2.0, half_width);
    LaserSpec spec;
    spec.range_max = 60.0;
    MapperOptions o;
    o.sensor.range_max = 60.0;
    o.map_update_range_fraction = fraction;
    Mapper m(o);
    Pose2D odom;
    for (int i = 0; i <= 40; ++i) {
      odom = Pose2D(0.05 * i, 0.0, 0.0);
      m.addScan(makeScan(w, odom, spec, 0.0, static_cast<uint32_t>(i), 0.1 * i), odom);
    }
    return m.scansIntegrated();
  };
  // Measured: 18, 4 and 12 (a registered step a hair under 0.1 m waits for
  // the next scan).
  EXPECT_GE(integrations(17.0, 0.0), 15u);  // every 0.1 m: up to 1 + 20
  EXPECT_LE(integrations(17.0, 0.03), 6u);  // every ~0.5 m: 1 + 4
  EXPECT_EQ(integrations(1.7, 0.03), integrations(1.7, 0.0));
  MapperOptions bad;
  bad.map_update_range_fraction = -0.1;
  EXPECT_THROW(Mapper{bad}, std::invalid_argument);
}

namespace {
// Odometry of a route: translation 2 % long, turns `turn_gain` of the truth.
std::vector<Pose2D> odometryOf(const std::vector<Pose2D>& truth, double turn_gain) {
  std::vector<Pose2D> odom{Pose2D()};
  for (size_t i = 1; i < truth.size(); ++i) {
    const Pose2D d = truth[i - 1].between(truth[i]);
    odom.push_back(odom.back().compose(Pose2D(1.02 * d.x, 1.02 * d.y, turn_gain * d.theta)));
  }
  return odom;
}
}  // namespace

TEST(Mapper, AGapOfUnreadableScansIsReacquiredNotWrittenBlind) {
  // Issue 18 item 3. The robot drives, then turns 100 deg while ten scans come
  // back unreadable (all NaN); the odometry turns 12 % short, so after the gap
  // it is 12 deg off: three times the registration window (4 deg), which left
  // the map forked by 2.8 deg. The rejected scans are no failed
  // registrations; the next good scan is re-acquired by the wider searches,
  // not registered in the small window nor written at its predicted pose.
  const World w = officeWorld();
  std::vector<Pose2D> truth{Pose2D(-1.5, 0, 0)};
  for (int i = 1; i < 60; ++i) {
    const bool turning = i >= 20 && i < 30;
    truth.push_back(
        truth.back().compose(turning ? Pose2D(0.01, 0, 10 * M_PI / 180) : Pose2D(0.04, 0, 0)));
  }
  const auto odom = odometryOf(truth, 0.88);
  Mapper m;
  size_t rejected = 0;
  std::optional<MapperResult> after_gap;
  for (size_t i = 0; i < truth.size(); ++i) {
    Scan s = makeScan(w, truth[i], LaserSpec(), 0.01, static_cast<uint32_t>(i), 0.1 * i);
    if (i >= 20 && i < 30)
      for (float& r : s.ranges) r = std::nanf("");
    const MapperResult r = m.addScan(s, odom[i]);
    rejected += r.status == MapperResult::Status::Rejected;
    if (i == 30) after_gap = r;
    EXPECT_FALSE(r.reanchored) << "scan " << i << ": " << r.message;
  }
  EXPECT_EQ(rejected, 10u);
  EXPECT_EQ(m.registrationFailures(), 0u);
  ASSERT_TRUE(after_gap);
  EXPECT_EQ(after_gap->status, MapperResult::Status::Registered) << after_gap->message;
  EXPECT_TRUE(after_gap->reacquired);
  // The gap's first scan where it is, and the rest of the path after it.
  const Pose2D at = truth[0].between(truth[30]);
  EXPECT_NEAR(normalizeAngleDiff(after_gap->base_pose.theta - at.theta), 0.0, 1.0 * M_PI / 180);
  EXPECT_LT(std::hypot(after_gap->base_pose.x - at.x, after_gap->base_pose.y - at.y), 0.05);
  EXPECT_LT(worstError(m,
                       [&] {
                         std::vector<Pose2D> placed;
                         for (size_t i = 0; i < truth.size(); ++i)
                           if (i < 20 || i >= 30) placed.push_back(truth[i]);
                         return placed;
                       }()),
            0.05);
}

TEST(Mapper, ACorrectionBeyondTheOdometrysDriftIsKeptOnlyWhenUnambiguous) {
  // Issue 18 item 6. The odometry says the robot stands still, the scans see
  // it drive 8 cm per scan. In the office the registration is unambiguous:
  // questioned (more than the odometry can drift), kept, and the self-check
  // warns that scans and odometry disagree. In a corridor whose walls carry a
  // post every 0.5 m, a match 0.5 m further scores as well: the correction is
  // refused there and the estimate stays with the odometry.
  World posts;
  posts.segments.push_back({-30, -1.0, 30, -1.0});
  posts.segments.push_back({-30, 1.0, 30, 1.0});
  for (int k = -60; k <= 60; ++k) {
    posts.addBox(0.5 * k - 0.05, -1.0, 0.5 * k + 0.05, -0.9);
    posts.addBox(0.5 * k - 0.05, 0.9, 0.5 * k + 0.05, 1.0);
  }
  for (const bool office : {true, false}) {
    const World w = office ? officeWorld() : posts;
    Mapper m;
    size_t implausible = 0, refused = 0;
    Pose2D truth(office ? -1.5 : 0.0, 0, 0);
    for (int i = 0; i < 25; ++i) {
      if (i > 0) truth = truth.compose(Pose2D(0.08, 0, 0));
      const MapperResult r = m.addScan(
          makeScan(w, truth, LaserSpec(), 0.01, static_cast<uint32_t>(i), 0.1 * i), Pose2D());
      implausible += r.implausible;
      refused += r.refused;
    }
    const Pose2D end = m.trajectory().back().base_pose;
    if (office) {
      EXPECT_GT(implausible, 0u);
      EXPECT_EQ(refused, 0u);
      EXPECT_NEAR(end.x, 24 * 0.08, 0.05);  // followed the scans
      EXPECT_EQ(m.quality().recent().verdict, QualityVerdict::Degraded);
      EXPECT_NE(m.quality().recent().reason.find("more than it can drift"), std::string::npos);
    } else {
      EXPECT_GT(refused, 0u);
      EXPECT_LT(std::abs(end.x), 0.5);  // not the 1.9 m the scans would say
    }
  }
}

TEST(Mapper, FailingTrackingFallsBackToOdometryAndSaysSo) {
  // Issue 18 item 6. The laser's field of view was read in the wrong unit
  // (issue 18 item 1): every beam is squeezed 57 times closer to the middle.
  // Registrations fail or score low, the self-check's verdict becomes failing,
  // and from then on scans are placed by the odometry alone: the path moves
  // as the odometry does. The registrations before held the estimate further
  // from the odometry than it can drift, so the fallback starts where the
  // odometry carries the pose from the stretch's start: the path ends as far
  // from the truth as the odometry does.
  const World w = officeWorld();
  const auto truth = route(120, 0.04, 0.05);
  const auto odom = odometryOf(truth, 0.97);
  Mapper m;
  std::optional<size_t> first_dead_reckoned;
  for (size_t i = 0; i < truth.size(); ++i) {
    Scan s = makeScan(w, truth[i], LaserSpec(), 0.01, static_cast<uint32_t>(i), 0.1 * i);
    s.angle_min /= 180 / M_PI;
    s.angle_increment /= 180 / M_PI;
    const MapperResult r = m.addScan(s, odom[i]);
    if (r.status == MapperResult::Status::DeadReckoned && !first_dead_reckoned) {
      first_dead_reckoned = i;
      EXPECT_NE(r.message.find("registrations dropped"), std::string::npos) << r.message;
    }
    if (first_dead_reckoned) {
      EXPECT_EQ(r.status, MapperResult::Status::DeadReckoned) << i;
    }
  }
  EXPECT_EQ(m.quality().worst().verdict, QualityVerdict::Failing) << m.quality().worst().reason;
  ASSERT_TRUE(first_dead_reckoned);
  EXPECT_LE(*first_dead_reckoned, 30u);
  EXPECT_EQ(m.scansDeadReckoned(), truth.size() - *first_dead_reckoned);
  const auto& traj = m.trajectory();
  const Pose2D moved = traj[*first_dead_reckoned].base_pose.between(traj.back().base_pose);
  const Pose2D by_odom = odom[*first_dead_reckoned].between(odom.back());
  EXPECT_NEAR(moved.x, by_odom.x, 1e-6);
  EXPECT_NEAR(moved.y, by_odom.y, 1e-6);
  EXPECT_NEAR(moved.theta, by_odom.theta, 1e-6);
  const Pose2D ref = truth[0].between(truth.back()), est = traj.back().base_pose;
  const Pose2D odom_end = odom.front().between(odom.back());
  EXPECT_LT(std::hypot(est.x - ref.x, est.y - ref.y),
            std::hypot(odom_end.x - ref.x, odom_end.y - ref.y) + 0.05);
}
