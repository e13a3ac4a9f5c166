// PlaceIndex: the relocalizer's prefilter ranks the place a scan was taken
// at, with its heading, among its best few; a scan of another world matches
// no place of the map well.
#include <gtest/gtest.h>

#include <cmath>

#include "fuzzy_slam/mapper.h"
#include "fuzzy_slam/place_index.h"
#include "synthetic_world.h"

using namespace fuzzy_slam;
using namespace fuzzy_slam::testing;

namespace {
// The office mapped along two laps with exact odometry: the map frame is the
// world's frame moved to the route's first pose.
struct MappedOffice {
  World world = officeWorld();
  std::vector<Pose2D> route = officeLaps(2);
  Mapper mapper;
  MappedOffice() {
    for (size_t i = 0; i < route.size(); ++i)
      mapper.addScan(
          makeScan(world, route[i], LaserSpec(), 0.01, static_cast<uint32_t>(i), 0.1 * i),
          route[0].between(route[i]));
  }
  std::vector<WeightedPoint> pointsAt(const World& w, const Pose2D& pose, uint32_t seed) const {
    return mapper.builder().hitPoints(makeScan(w, pose, LaserSpec(), 0.01, seed, 0.0));
  }
};

// A long corridor with doors: another building.
World corridor() {
  World w;
  w.addBox(-6, -1, 12, 1);
  for (double x = -4; x < 11; x += 3.5) w.addBox(x, 1, x + 0.4, 1.3);
  return w;
}

// The truth among the candidates: a place within the lattice's spacing of
// the laser at a heading within the relocalizer's tolerance.
bool holdsTruth(const std::vector<PlaceIndex::Candidate>& c, const Pose2D& t, const PlaceIndex& x) {
  for (const PlaceIndex::Candidate& k : c)
    if (std::hypot(k.pose.x - t.x, k.pose.y - t.y) <= x.spacing() &&
        std::abs(normalizeAngleDiff(k.pose.theta - t.theta)) <= 2.5 * x.headingStep())
      return true;
  return false;
}

const std::vector<Pose2D> kTruths{Pose2D(0.0, 0.0, 1.0), Pose2D(3.9, 1.6, -2.0),
                                  Pose2D(-2.2, -1.4, 2.8), Pose2D(2.4, -1.9, M_PI / 2)};
}  // namespace

TEST(PlaceIndex, TheTruePlaceAndHeadingRankAmongTheBest) {
  const MappedOffice o;
  const PlaceIndex index(o.mapper.map(), 0.5, 8.0);
  // The office's free space on a 0.5 m lattice, a profile each.
  ASSERT_GT(index.size(), 50u);
  EXPECT_LT(index.size(), 200u);
  EXPECT_GE(index.bytes(), index.size() * PlaceIndex::kDirections);
  for (const Pose2D& truth : kTruths) {
    SCOPED_TRACE(std::to_string(truth.x) + " " + std::to_string(truth.y));
    const Pose2D t = o.route[0].between(truth);
    const auto c = index.rank(o.pointsAt(o.world, truth, 3), 10, 2);
    ASSERT_FALSE(c.empty());
    EXPECT_LE(c.size(), 20u);
    EXPECT_TRUE(holdsTruth(c, t, index));
    // Best place first (each place's first heading is its best).
    for (size_t k = 2; k < c.size(); k += 2) EXPECT_LE(c[k].score, c[k - 2].score);
  }
}

TEST(PlaceIndex, AScanOfAnotherWorldMatchesNoPlaceAsWellAsTheTruth) {
  const MappedOffice o;
  const PlaceIndex index(o.mapper.map(), 0.5, 8.0);
  double truth = 0.0, other = 0.0;
  for (const Pose2D& t : kTruths)
    truth += index.rank(o.pointsAt(o.world, t, 3), 1, 1).front().score;
  truth /= kTruths.size();
  const World elsewhere = corridor();
  const int n = 10;
  for (int i = 0; i < n; ++i) {
    const Pose2D pose(-5.0 + 1.5 * i, 0.3 * std::sin(i), 0.6 * i);
    const auto c = index.rank(o.pointsAt(elsewhere, pose, 20 + i), 1, 1);
    ASSERT_EQ(c.size(), 1u);
    other += c.front().score;
  }
  other /= n;
  EXPECT_LT(other, truth - 0.05) << other << " vs " << truth;
}

TEST(PlaceIndex, AScanSeeingTooFewDirectionsRanksNothing) {
  const MappedOffice o;
  const PlaceIndex index(o.mapper.map(), 0.5, 8.0);
  std::vector<WeightedPoint> narrow;
  for (int k = 0; k < 50; ++k) narrow.push_back({Point2D{2.0, 0.001 * k}, 1.f});
  EXPECT_TRUE(index.rank(narrow, 10, 2).empty());
}
