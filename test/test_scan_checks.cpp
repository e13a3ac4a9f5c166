// scan_checks: which sensor made a scan, the no-return value at the top of
// the range histogram (issue 18 item 2; on synthetic scans and MRPT's SENA
// log, a Debian dependency), and the filter that makes those readings
// no-returns and counts what a profile drops.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "fuzzy_slam/confidence_model.h"
#include "fuzzy_slam/io/log_reader.h"
#include "fuzzy_slam/scan_checks.h"
#include "synthetic_world.h"

using namespace fuzzy_slam;
using fuzzy_slam::testing::LaserSpec;
using fuzzy_slam::testing::World;

namespace {

constexpr double kDeg = M_PI / 180.0;

Scan geometry(size_t beams, double step_deg, double range_max) {
  Scan s;
  s.ranges.assign(beams, 1.0f);
  s.angle_increment = step_deg * kDeg;
  s.angle_min = -0.5 * (beams - 1) * s.angle_increment;
  s.range_max = range_max;
  return s;
}

// SICK-like scans (1 deg, 180 beams) along a line through `world`; beams
// that see nothing read `no_return` (plus a jitter of up to 5 cm), as
// infinite-corridor's SICK does at 51.06-51.11 m.
std::vector<Scan> sickScans(const World& world, int n, double no_return) {
  LaserSpec spec;
  spec.beams = 180;
  spec.angle_min = -90 * kDeg;
  spec.increment = kDeg;
  spec.range_min = 0.0;
  spec.range_max = 81.8;
  std::vector<Scan> scans;
  for (int i = 0; i < n; ++i) {
    Scan s = fuzzy_slam::testing::makeScan(world, Pose2D(-2.0 + 0.1 * i, -0.3, 0.05 * i), spec,
                                           0.005, i + 1);
    for (size_t k = 0; k < s.ranges.size(); ++k)
      if (s.ranges[k] == 0.f) s.ranges[k] = static_cast<float>(no_return + 0.01 * ((i + k) % 6));
    scans.push_back(s);
  }
  return scans;
}

// The office room with its right wall (x = 5) gone: a door to nowhere.
World openOffice() {
  World w = fuzzy_slam::testing::officeWorld();
  w.segments.erase(w.segments.begin() + 1);
  return w;
}

}  // namespace

TEST(IdentifySensor, ByStepFieldOfViewAndRange) {
  // URG-04LX: 682 beams of 360/1024 deg, 5.6 m.
  EXPECT_EQ(identifySensor(geometry(682, 360.0 / 1024, 5.6)).profile, "urg04lx");
  // UTM-30LX: 1081 beams of 0.25 deg over 270 deg, 60 m (urg_node's range_max).
  EXPECT_EQ(identifySensor(geometry(1081, 0.25, 60.0)).profile, "utm30lx");
  EXPECT_EQ(identifySensor(geometry(721, 0.25, 30.0)).profile, "utm30lx");
  // SICK LMS: 1 or 0.5 deg over 180 deg, or 0.25 over 100 deg, at 81.8 m.
  EXPECT_EQ(identifySensor(geometry(180, 1.0, 81.8)).profile, "sick_lms");
  EXPECT_EQ(identifySensor(geometry(361, 0.5, 81.8)).profile, "sick_lms");
  EXPECT_EQ(identifySensor(geometry(401, 0.25, 81.8)).profile, "sick_lms");
  // An unknown step: by range_max.
  const SensorIdentification odd = identifySensor(geometry(100, 0.7, 4.0));
  EXPECT_EQ(odd.profile, "urg04lx");
  EXPECT_NE(odd.reason.find("by range_max"), std::string::npos) << odd.reason;
  EXPECT_EQ(identifySensor(geometry(100, 0.7, 20.0)).profile, "utm30lx");
  EXPECT_EQ(identifySensor(geometry(100, 0.7, 80.0)).profile, "sick_lms");
  // Every pick is a profile the mapper knows.
  for (const auto& s :
       {geometry(682, 360.0 / 1024, 5.6), geometry(1081, 0.25, 60.0), geometry(180, 1.0, 81.8)})
    EXPECT_NO_THROW(sensorProfile(identifySensor(s).profile));
}

TEST(NoReturnPeak, FoundAtTheTopOfTheHistogram) {
  const auto scans = sickScans(openOffice(), 20, 51.06);
  const NoReturnPeak p = findNoReturnPeak(scans);
  ASSERT_TRUE(p.found) << p.reason;
  EXPECT_NEAR(p.top, 51.11, 1e-4);
  // Every no-return reading is in the band, no wall reading (all < 10 m) is.
  EXPECT_TRUE(p.contains(51.06f));
  EXPECT_TRUE(p.contains(51.11f));
  EXPECT_TRUE(p.contains(50.95f));
  EXPECT_FALSE(p.contains(10.0f));
  EXPECT_GT(p.readings, 100u);
  EXPECT_EQ(p.below, 0u);
}

TEST(NoReturnPeak, NoneInAClosedRoomOrAnEmptyLog) {
  // Every beam hits a wall: the top of the histogram is the far corners, as
  // sparse as the rest.
  const NoReturnPeak p = findNoReturnPeak(sickScans(fuzzy_slam::testing::officeWorld(), 20, 51.06));
  EXPECT_FALSE(p.found) << p.reason;
  EXPECT_FALSE(p.contains(static_cast<float>(p.top)));
  EXPECT_FALSE(findNoReturnPeak({}).found);
  // A few far readings are not a peak.
  auto scans = sickScans(fuzzy_slam::testing::officeWorld(), 20, 51.06);
  scans[3].ranges[10] = scans[7].ranges[50] = 51.06f;
  EXPECT_FALSE(findNoReturnPeak(scans).found);
}

TEST(NoReturnPeak, WideSpreadOfFarWallsIsNotAPeak) {
  // A long hall, the robot driving along it: its far end reads 20-22 m, a
  // different value in every scan, spread as densely as the walls below.
  World hall;
  hall.addBox(-1.0, -3.0, 24.0, 3.0);
  std::vector<Scan> scans;
  LaserSpec spec;
  spec.beams = 361;
  spec.angle_min = -90 * kDeg;
  spec.increment = 0.5 * kDeg;
  spec.range_max = 81.8;
  for (int i = 0; i < 20; ++i)
    scans.push_back(fuzzy_slam::testing::makeScan(hall, Pose2D(0.1 * i, 0.0, 0.0), spec, 0.005, i));
  const NoReturnPeak p = findNoReturnPeak(scans);
  EXPECT_FALSE(p.found) << p.reason;
}

// A standing robot seeing a far wall through a door: as sharp a peak as a
// no-return value, but in a few neighbouring beams (MRPT's SENA log starts
// so: beams 26-34 at 46.3-46.5 m in all of its first 20 scans).
TEST(NoReturnPeak, FarWallThroughADoorIsNotOne) {
  World w;
  w.addBox(-5, -5, 5, 5);
  w.segments.erase(w.segments.begin() + 1);  // the right wall, with a door at |y| < 0.3:
  w.segments.push_back({5, -5, 5, -0.3});
  w.segments.push_back({5, 0.3, 5, 5});
  w.segments.push_back({5, -0.3, 46, -0.3});  // a corridor to a wall 46 m away
  w.segments.push_back({5, 0.3, 46, 0.3});
  w.segments.push_back({46, -0.3, 46, 0.3});
  LaserSpec spec;
  spec.beams = 361;
  spec.angle_min = -90 * kDeg;
  spec.increment = 0.5 * kDeg;
  spec.range_max = 81.8;
  std::vector<Scan> scans;
  for (int i = 0; i < 20; ++i)
    scans.push_back(fuzzy_slam::testing::makeScan(w, Pose2D(), spec, 0.002, i + 1));
  const NoReturnPeak p = findNoReturnPeak(scans);
  EXPECT_NEAR(p.top, 46.0, 0.3);
  EXPECT_GE(p.readings, kNoReturnMinReadings);
  EXPECT_LT(p.spread, kNoReturnMinSpread);
  EXPECT_FALSE(p.found) << p.reason;
  EXPECT_NE(p.reason.find("neighbouring beams"), std::string::npos) << p.reason;
}

TEST(NoReturnPeak, NoneInMrptsSenaLog) {
  const std::string path =
      "/usr/share/mrpt/datasets/2006-01ENE-21-SENA_Telecom Faculty_one_loop_only.rawlog";
  std::ifstream exists(path);
  if (!exists) GTEST_SKIP() << path << " not found (mrpt-common)";
  auto reader = io::openLog(path);
  std::vector<Scan> scans;
  for (io::LogRecord r; scans.size() < 20 && reader->next(r);) scans.push_back(r.scan);
  const NoReturnPeak p = findNoReturnPeak(scans);
  EXPECT_FALSE(p.found) << p.reason;
}

TEST(SensorInputFilter, NoReturnsBecomeInfiniteAndDroppedReadingsAreCounted) {
  const auto scans = sickScans(openOffice(), 20, 51.06);
  const NoReturnPeak p = findNoReturnPeak(scans);
  ASSERT_TRUE(p.found);
  // Under the SICK profile (80 m) the 51 m readings would be obstacles.
  SensorInputFilter f(p, sensorProfile("sick_lms").range_max);
  size_t peak = 0, valid_before = 0, valid_after = 0;
  for (Scan s : scans) {
    for (float r : s.ranges) peak += p.contains(r);
    valid_before += s.countValid();
    f.apply(s);
    valid_after += s.countValid();
    for (size_t k = 0; k < s.ranges.size(); ++k) EXPECT_TRUE(s.isValid(k) || s.isMaxRange(k));
  }
  EXPECT_GT(peak, 0u);
  EXPECT_EQ(f.noReturnReadings(), peak);
  EXPECT_EQ(valid_before - valid_after, peak);
  // Nothing beyond 80 m: the SICK profile keeps every wall reading.
  EXPECT_EQ(f.fit().beyond, 0u);
  EXPECT_EQ(f.fit().valid, valid_after);
  EXPECT_FALSE(f.fit().poor());

  // Under the URG-04LX profile (4.095 m) the far half of the room is lost.
  SensorInputFilter urg(p, sensorProfile("urg04lx").range_max);
  for (Scan s : scans) urg.apply(s);
  EXPECT_GT(urg.fit().beyond, 0u);
  EXPECT_TRUE(urg.fit().poor()) << urg.fit().share();
}

TEST(ScanGeometry, RejectsWhatCannotBePlaced) {
  Scan s = geometry(181, 1.0, 30.0);
  EXPECT_EQ(scanGeometryError(s), "");
  EXPECT_EQ(scanGeometryError(s, s.angle(180)), "");
  Scan zero = s;
  zero.angle_increment = 0.0;
  EXPECT_EQ(scanGeometryError(zero), "angle_increment is zero");
  Scan nan = s;
  nan.angle_increment = std::nan("");
  EXPECT_EQ(scanGeometryError(nan), "scan angles are not finite");
  Scan inverted = s;
  inverted.range_min = 40.0;
  EXPECT_NE(scanGeometryError(inverted).find("not a valid interval"), std::string::npos);
  EXPECT_NE(scanGeometryError(s, s.angle(100)).find("wrong range count"), std::string::npos);
  // A clockwise scan is fine and comes back counter-clockwise, same beams.
  const Scan cw = reversed(s);
  const CheckedScan c = checkScan(cw, cw.angle(180));
  ASSERT_TRUE(c.ok()) << c.error;
  EXPECT_GT(c.scan.angle_increment, 0.0);
  EXPECT_NEAR(c.scan.angle_min, s.angle_min, 1e-12);
}
