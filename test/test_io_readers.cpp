// Log readers: CARMEN (synthetic lines and the intel log), URG-04LX .dat,
// MRPT rawlog (simul.rawlog from mrpt-common), rosbag (written here, read
// back), format detection and errors naming file and line.
#include <gtest/gtest.h>
#include <mrpt/io/CFileGZOutputStream.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/obs/CObservationOdometry.h>
#include <mrpt/serialization/CArchive.h>
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <sensor_msgs/LaserScan.h>
#include <std_msgs/String.h>
#include <tf2_msgs/TFMessage.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "fuzzy_slam/io/laser_scan_message.h"
#include "fuzzy_slam/io/log_reader.h"
#include "fuzzy_slam/io/tum_trajectory.h"
#include "fuzzy_slam/io/urg_dat_reader.h"
#include "io_test_support.h"

using namespace fuzzy_slam;
using namespace fuzzy_slam::io;
using fuzzy_slam::test::ScratchDir;

namespace {

constexpr double kDeg = M_PI / 180.0;
const std::string kSimulRawlog =
    "/usr/share/mrpt/datasets/graphslam-engine-demos/action_observations_map/simul.rawlog";

std::string flaserLine(int n, double first_range, double max_value_at, double stamp) {
  std::ostringstream o;
  o << "FLASER " << n;
  for (int k = 0; k < n; ++k) o << " " << (k == max_value_at ? 81.83 : first_range + 0.01 * k);
  o << " 1.5 2.5 0.3 1.0 2.0 0.25 " << stamp << " host " << stamp + 0.001;
  return o.str();
}

std::vector<LogRecord> readAll(const std::string& path,
                               const LogReaderOptions& o = LogReaderOptions()) {
  auto reader = openLog(path, o);
  std::vector<LogRecord> out;
  LogRecord r;
  while (reader->next(r)) out.push_back(r);
  return out;
}

std::string errorOf(const std::string& path) {
  try {
    readAll(path);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(CarmenReader, FlaserBeamAnglesMaxRangeAndOdometry) {
  ScratchDir dir;
  const std::string log = dir.write("a.log",
                                    "# comment\nPARAM robot_frontlaser_offset 0.1 nohost 0\n"
                                    "ODOM 1 2 0.25 0 0 0 10.0 host 10.0\n" +
                                        flaserLine(180, 1.0, 7, 10.5) + "\nTRUEPOS 1 2 3\n" +
                                        flaserLine(181, 2.0, -1, 11.0) + "\n");
  EXPECT_EQ(detectLogFormat(log), "carmen");
  const auto recs = readAll(log);
  ASSERT_EQ(recs.size(), 2u);

  const Scan& s = recs[0].scan;
  EXPECT_EQ(recs[0].line, 4u);
  ASSERT_EQ(s.ranges.size(), 180u);
  // 180 beams over 180 deg: 1 deg apart from -90 deg (180/n, not 180/(n-1)).
  EXPECT_NEAR(s.angle_min, -90 * kDeg, 1e-12);
  EXPECT_NEAR(s.angle_increment, 1.0 * kDeg, 1e-12);
  EXPECT_NEAR(s.angle(179), 89 * kDeg, 1e-12);
  EXPECT_FLOAT_EQ(s.ranges[0], 1.0f);
  EXPECT_FLOAT_EQ(s.ranges[10], 1.1f);
  // 81.83 is the SICK's "no return": max range, not an obstacle.
  EXPECT_TRUE(s.isMaxRange(7));
  EXPECT_FALSE(s.isValid(7));
  EXPECT_TRUE(s.isValid(6));
  EXPECT_EQ(s.countValid(), 179u);
  EXPECT_DOUBLE_EQ(s.stamp, 10.5);
  EXPECT_NEAR(s.sensor_pose.x, 0.1, 1e-12);
  ASSERT_TRUE(recs[0].odom);
  EXPECT_DOUBLE_EQ(recs[0].odom->x, 1.0);
  EXPECT_DOUBLE_EQ(recs[0].odom->y, 2.0);
  EXPECT_DOUBLE_EQ(recs[0].odom->theta, 0.25);

  // 181 readings include both ends: 1 deg steps, -90..+90 deg.
  const Scan& t = recs[1].scan;
  EXPECT_EQ(recs[1].line, 6u);
  EXPECT_NEAR(t.angle_increment, 1.0 * kDeg, 1e-12);
  EXPECT_NEAR(t.angle(180), 90 * kDeg, 1e-12);
}

TEST(CarmenReader, ParamFieldOfViewAndResolution) {
  ScratchDir dir;
  const std::string log = dir.write("b.log",
                                    "PARAM laser_front_laser_fov 100 h 0\n"
                                    "PARAM laser_front_laser_resolution 0.5 h 0\n"
                                    "PARAM laser_front_laser_maxrange 30 h 0\n" +
                                        flaserLine(201, 1.0, -1, 1.0) + "\n");
  const auto recs = readAll(log);
  ASSERT_EQ(recs.size(), 1u);
  EXPECT_NEAR(recs[0].scan.angle_min, -50 * kDeg, 1e-12);
  EXPECT_NEAR(recs[0].scan.angle_increment, 0.5 * kDeg, 1e-12);
  EXPECT_DOUBLE_EQ(recs[0].scan.range_max, 30.0);
}

TEST(CarmenReader, RobotLaserLine) {
  ScratchDir dir;
  // type start fov res maxrange accuracy remission_mode n r.. m rem.. laser(x y th)
  // robot(x y th) tv rv fsd ssd turn_axis timestamp host logger_ts
  const std::string log = dir.write("c.log",
                                    "ROBOTLASER1 0 -1.5 3.0 0.75 20 0.01 0 5 1 2 3 20 5 0 "
                                    "1.17551651 0.09588511 0.5 1 0 0.5 0 0 0 0 0 42.0 host 42.0\n");
  const auto recs = readAll(log);
  ASSERT_EQ(recs.size(), 1u);
  const LogRecord& r = recs[0];
  EXPECT_DOUBLE_EQ(r.scan.angle_min, -1.5);
  EXPECT_DOUBLE_EQ(r.scan.angle_increment, 0.75);
  EXPECT_TRUE(r.scan.isMaxRange(3));
  EXPECT_DOUBLE_EQ(r.scan.stamp, 42.0);
  ASSERT_TRUE(r.odom);
  EXPECT_DOUBLE_EQ(r.odom->x, 1.0);
  // The laser is 0.2 m ahead of the robot along its heading (0.5 rad).
  EXPECT_NEAR(r.scan.sensor_pose.x, 0.2, 1e-8);
  EXPECT_NEAR(r.scan.sensor_pose.y, 0.0, 1e-8);
  EXPECT_NEAR(r.scan.sensor_pose.theta, 0.0, 1e-12);
}

// Issue 18 item 1: a public CARMEN log writes its field of view in radians
// next to a resolution in degrees; 361 beams fit only 3.14159 rad / 0.5 deg.
TEST(CarmenReader, RadianFieldOfViewNextToDegreeResolution) {
  ScratchDir dir;
  const std::string log = dir.write("rad.log",
                                    "PARAM laser_front_laser_fov 3.14159 nohost 0\n"
                                    "PARAM laser_front_laser_resolution 0.5 nohost 0\n" +
                                        flaserLine(361, 1.0, -1, 1.0) + "\n");
  auto reader = openLog(log);
  LogRecord r;
  ASSERT_TRUE(reader->next(r));
  EXPECT_NEAR(r.scan.angle_min, -90 * kDeg, 1e-5);
  EXPECT_NEAR(r.scan.angle_increment, 0.5 * kDeg, 1e-12);
  EXPECT_NEAR(r.scan.angle(360), 90 * kDeg, 1e-5);
  EXPECT_TRUE(reader->warnings().empty());  // one reading fits: no warning
  EXPECT_NE(
      reader->geometrySource().find("PARAM laser_front_laser_fov 3.14159 (line 1) in radians"),
      std::string::npos)
      << reader->geometrySource();
}

// A header that fits its beams in no unit: said once, naming the file and
// the PARAM lines; the field of view is kept and the step follows the beams.
TEST(CarmenReader, HeaderThatFitsNoReadingWarnsOnce) {
  ScratchDir dir;
  const std::string log =
      dir.write("bad_header.log",
                "PARAM laser_front_laser_fov 180 nohost 0\n"
                "PARAM laser_front_laser_resolution 1 nohost 0\n" +
                    flaserLine(361, 1.0, -1, 1.0) + "\n" + flaserLine(361, 1.0, -1, 2.0) + "\n");
  auto reader = openLog(log);
  std::vector<LogRecord> recs;
  for (LogRecord r; reader->next(r);) recs.push_back(r);
  ASSERT_EQ(recs.size(), 2u);
  EXPECT_NEAR(recs[1].scan.angle_min, -90 * kDeg, 1e-9);
  EXPECT_NEAR(recs[1].scan.angle_increment, 0.5 * kDeg, 1e-12);
  ASSERT_EQ(reader->warnings().size(), 1u);
  const std::string& w = reader->warnings()[0];
  EXPECT_EQ(w.rfind(log + ":3: ", 0), 0u) << w;
  EXPECT_NE(w.find("PARAM laser_front_laser_fov 180 (line 1)"), std::string::npos) << w;
  EXPECT_NE(w.find("PARAM laser_front_laser_resolution 1 (line 2)"), std::string::npos) << w;
  EXPECT_NE(w.find("do not fit 361 beams"), std::string::npos) << w;
}

// The logs' own headers: resolution alone (belgioioso, freiburg-101: 0.5
// deg, 361 and 360 beams) or nothing (180 beams, 1 deg).
TEST(CarmenReader, ResolutionAloneSpansTheBeams) {
  ScratchDir dir;
  const std::string log =
      dir.write("res.log",
                "PARAM laser_front_laser_resolution 0.5 nohost 0\n"
                "PARAM robot_front_laser_max 80.99 nohost 0\n" +
                    flaserLine(361, 1.0, -1, 1.0) + "\n" + flaserLine(360, 1.0, -1, 2.0) + "\n");
  const auto recs = readAll(log);
  ASSERT_EQ(recs.size(), 2u);
  EXPECT_NEAR(recs[0].scan.angle_min, -90 * kDeg, 1e-9);
  EXPECT_NEAR(recs[0].scan.angle(360), 90 * kDeg, 1e-9);
  EXPECT_NEAR(recs[1].scan.angle_min, -90 * kDeg, 1e-9);
  EXPECT_NEAR(recs[1].scan.angle(359), 89.5 * kDeg, 1e-9);
  EXPECT_DOUBLE_EQ(recs[0].scan.range_max, 80.99);
}

// A ROBOTLASER1 line is documented in radians; one written in degrees (a
// start of -90, a field of view of 180 > 2 pi) is read in degrees.
TEST(CarmenReader, RobotLaserLineInDegrees) {
  ScratchDir dir;
  std::ostringstream line;
  line << "ROBOTLASER1 0 -90 180 1 20 0.01 0 181";
  for (int k = 0; k < 181; ++k) line << " " << 1.0 + 0.01 * k;
  line << " 0 0 0 0 1 0 0.5 0 0 0 0 0 42.0 host 42.0\n";
  const std::string log = dir.write("deg.log", line.str());
  auto reader = openLog(log);
  LogRecord r;
  ASSERT_TRUE(reader->next(r));
  EXPECT_TRUE(r.rejected.empty()) << r.rejected;
  EXPECT_NEAR(r.scan.angle_min, -90 * kDeg, 1e-9);
  EXPECT_NEAR(r.scan.angle_increment, 1.0 * kDeg, 1e-9);
  EXPECT_NE(reader->geometrySource().find("ROBOTLASER1 fov 180 (line 1) in degrees"),
            std::string::npos)
      << reader->geometrySource();
  EXPECT_TRUE(reader->warnings().empty());

  // A line whose field of view and resolution fit its beams in no unit:
  // warned once, naming the file and line; the field of view is kept.
  std::ostringstream bad;
  for (int i = 0; i < 2; ++i) {
    bad << "ROBOTLASER1 0 -1.5707963 3.1415927 0.0174533 20 0.01 0 361";
    for (int k = 0; k < 361; ++k) bad << " " << 1.0 + 0.01 * k;
    bad << " 0 0 0 0 1 0 0.5 0 0 0 0 0 " << 43.0 + i << " host 0\n";
  }
  const std::string badlog = dir.write("bad_rl.log", bad.str());
  auto r2 = openLog(badlog);
  std::vector<LogRecord> recs;
  for (LogRecord x; r2->next(x);) recs.push_back(x);
  ASSERT_EQ(recs.size(), 2u);
  EXPECT_NEAR(recs[1].scan.angle_min, -90 * kDeg, 1e-6);
  EXPECT_NEAR(recs[1].scan.angle_increment, 0.5 * kDeg, 1e-6);
  ASSERT_EQ(r2->warnings().size(), 1u);
  EXPECT_EQ(r2->warnings()[0].rfind(badlog + ":1: ROBOTLASER1 fov 3.1415927 (line 1)", 0), 0u)
      << r2->warnings()[0];
  EXPECT_NE(r2->warnings()[0].find("do not fit 361 beams"), std::string::npos);
}

TEST(CarmenReader, GzipReadsLikePlain) {
  ScratchDir dir;
  const std::string text =
      flaserLine(180, 1.0, 3, 5.0) + "\n" + flaserLine(180, 2.0, 4, 6.0) + "\n";
  const std::string plain = dir.write("p.log", text);
  const std::string gz = dir.file("p.log.gz");
  gzFile f = gzopen(gz.c_str(), "wb");
  gzwrite(f, text.data(), text.size());
  gzclose(f);
  const auto a = readAll(plain), b = readAll(gz);
  ASSERT_EQ(a.size(), 2u);
  ASSERT_EQ(b.size(), 2u);
  EXPECT_EQ(a[1].scan.ranges, b[1].scan.ranges);
  EXPECT_EQ(a[1].line, b[1].line);
}

TEST(CarmenReader, CorruptLinesNameFileAndLine) {
  ScratchDir dir;
  std::string bad_number = flaserLine(180, 1.0, -1, 5.0);
  bad_number.replace(bad_number.find(" 1.05 "), 6, " 1.o5 ");
  const std::string p1 = dir.write(
      "bad1.log", "PARAM x 1 h 0\n\n" + flaserLine(180, 1.0, -1, 4.0) + "\n" + bad_number + "\n");
  const std::string e1 = errorOf(p1);
  EXPECT_NE(e1.find(p1 + ":4:"), std::string::npos) << e1;
  EXPECT_NE(e1.find("1.o5"), std::string::npos) << e1;

  // A truncated line: fewer fields than its beam count needs.
  const std::string full = flaserLine(180, 1.0, -1, 4.0);
  const std::string p2 =
      dir.write("bad2.log", full + "\n" + full.substr(0, full.size() / 2) + "\n");
  const std::string e2 = errorOf(p2);
  EXPECT_NE(e2.find(p2 + ":2:"), std::string::npos) << e2;

  const std::string p3 = dir.write("bad3.log", "FLASER -3 1 2 3\n");
  EXPECT_NE(errorOf(p3).find(p3 + ":1:"), std::string::npos);
  const std::string p4 = dir.write("bad4.log", "ODOM 1 2 nan 0 0 0 1 h 1\n");
  EXPECT_NE(errorOf(p4).find(p4 + ":1:"), std::string::npos);
}

TEST(CarmenReader, IntelLog) {
  const std::string path = test::datasetsDir() + "/intel.raw.log.gz";
  if (!test::fileExists(path)) GTEST_SKIP() << path << " not found (set FUZZY_SLAM_DATASETS)";
  const auto recs = readAll(path);
  ASSERT_EQ(recs.size(), 910u);
  const LogRecord& r = recs[0];
  EXPECT_EQ(r.line, 5u);
  EXPECT_EQ(r.scan.ranges.size(), 180u);
  EXPECT_FLOAT_EQ(r.scan.ranges[0], 1.09f);
  EXPECT_DOUBLE_EQ(r.scan.stamp, 32.9068);
  ASSERT_TRUE(r.odom);
  EXPECT_DOUBLE_EQ(r.odom->x, 0.600266);
  EXPECT_DOUBLE_EQ(r.odom->theta, -0.354665);
  // The odometry of each scan is the log's baseline file, stamp for stamp.
  const auto odom = readTum(test::datasetsDir() + "/intel.odom.tum");
  ASSERT_EQ(odom.size(), recs.size());
  for (size_t i = 0; i < recs.size(); i += 97) {
    EXPECT_NEAR(recs[i].scan.stamp, odom[i].stamp, 1e-6);
    EXPECT_NEAR(recs[i].odom->x, odom[i].pose.x, 1e-5);
    EXPECT_NEAR(recs[i].odom->y, odom[i].pose.y, 1e-5);
  }
}

TEST(UrgDatReader, FirstScanOfExp2) {
  const std::string path = test::datasetsDir() + "/urg04lx-mines-exp2.dat.gz";
  if (!test::fileExists(path)) GTEST_SKIP() << path << " not found (set FUZZY_SLAM_DATASETS)";
  EXPECT_EQ(detectLogFormat(path), "urg_dat");
  auto reader = openLog(path);
  LogRecord r;
  ASSERT_TRUE(reader->next(r));
  const Scan& s = r.scan;
  EXPECT_EQ(r.line, 1u);
  EXPECT_DOUBLE_EQ(s.stamp, 361.431443);
  ASSERT_EQ(s.ranges.size(), 682u);
  // Step 44 .. 725 of 1024 per turn, step 384 straight ahead.
  EXPECT_NEAR(s.angle_min, -340 * 2 * M_PI / 1024, 1e-12);
  EXPECT_NEAR(s.angle_increment, 2 * M_PI / 1024, 1e-12);
  EXPECT_NEAR(s.angle(340), 0.0, 1e-12);
  EXPECT_FLOAT_EQ(s.ranges[100], 1.551f);
  // 0 mm = no return: max range, not an obstacle.
  EXPECT_TRUE(s.isMaxRange(0));
  // 421 zeros; 23 more readings are URG error codes (1..19 mm), below
  // range_min: neither obstacles nor free space.
  EXPECT_EQ(s.countValid(), 682u - 421u - 23u);
  EXPECT_FALSE(s.isMaxRange(
      std::find_if(s.ranges.begin(), s.ranges.end(), [](float r) { return r > 0 && r < 0.02f; }) -
      s.ranges.begin()));
  EXPECT_DOUBLE_EQ(s.sensor_pose.x, 0.145);
  ASSERT_TRUE(r.odom);
  EXPECT_DOUBLE_EQ(r.odom->norm(), 0.0);
  size_t n = 1;
  while (reader->next(r)) ++n;
  EXPECT_EQ(n, 641u);
}

namespace {

// Median distance from each hit of scan b (placed by its odometry) to the
// nearest hit of scan a: small when the odometry moves the scans right.
double chamfer(const Scan& a, const Pose2D& pa, const Scan& b, const Pose2D& pb) {
  std::vector<Point2D> A;
  for (size_t k = 0; k < a.ranges.size(); ++k)
    if (a.isValid(k))
      A.push_back(
          pa.compose(a.sensor_pose)
              .transform({a.ranges[k] * std::cos(a.angle(k)), a.ranges[k] * std::sin(a.angle(k))}));
  std::vector<double> d;
  for (size_t k = 0; k < b.ranges.size(); ++k) {
    if (!b.isValid(k)) continue;
    const Point2D q =
        pb.compose(b.sensor_pose)
            .transform({b.ranges[k] * std::cos(b.angle(k)), b.ranges[k] * std::sin(b.angle(k))});
    double best = 1e9;
    for (const auto& p : A) best = std::min(best, std::hypot(p.x - q.x, p.y - q.y));
    d.push_back(best);
  }
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  return d[d.size() / 2];
}

}  // namespace

TEST(UrgDatReader, EncoderTurnMatchesScans) {
  // The sign convention of the encoders (right faster = counter-clockwise)
  // is checked against the laser: with the turn sign flipped, scans three
  // apart overlay clearly worse during the log's turns.
  const std::string path = test::datasetsDir() + "/urg04lx-mines-exp2.dat.gz";
  if (!test::fileExists(path)) GTEST_SKIP() << path << " not found (set FUZZY_SLAM_DATASETS)";
  const auto recs = readAll(path);
  ASSERT_GT(recs.size(), 600u);
  auto mirrored = [](const Pose2D& p) { return Pose2D(p.x, -p.y, -p.theta); };  // flips every turn
  double as_read = 0, flipped = 0;
  int turning_pairs = 0;
  for (size_t i = 5; i + 3 < recs.size(); i += 6) {
    const Pose2D a = *recs[i].odom, b = *recs[i + 3].odom;
    if (std::abs(normalizeAngleDiff(b.theta - a.theta)) < 3 * kDeg) continue;
    ++turning_pairs;
    as_read += chamfer(recs[i].scan, a, recs[i + 3].scan, b);
    // Flipping the turn sign mirrors the whole odometry path about x.
    flipped += chamfer(recs[i].scan, mirrored(a), recs[i + 3].scan, mirrored(b));
  }
  ASSERT_GT(turning_pairs, 10);
  EXPECT_LT(as_read, 0.7 * flipped) << as_read / turning_pairs << " vs " << flipped / turning_pairs;
}

TEST(UrgDatReader, OdometryIsTakenAtTheScansTime) {
  // Lines 0.1 s apart; the right wheel gains 100 ticks per line (the robot
  // turns on the spot at a constant rate). A line's encoders are
  // odometry_lead newer than its scan, so its odometry is the turn at
  // stamp - lead: with 0.175 s, line k gets the turn of line k - 1.75.
  ScratchDir dir;
  std::ostringstream log;
  for (int k = 0; k < 6; ++k) {
    log << 1000000 + 100000 * k << " 0 " << 0 << " " << 100 * k;
    for (int i = 4; i < 24; ++i) log << " 0";
    for (int i = 0; i < 682; ++i) log << " 1500";
    log << " 0\n";
  }
  const std::string p = dir.write("turn.dat", log.str());
  const UrgDatGeometry g;
  const double per_line = (100 * 2 * M_PI * g.wheel_radius / g.ticks_per_revolution) /
                          (2 * g.half_axle);  // rad of turn per line
  for (double lead : {0.0, 0.175}) {
    UrgDatGeometry gl;
    gl.odometry_lead = lead;
    UrgDatReader reader(p, gl);
    LogRecord r;
    for (int k = 0; k < 6; ++k) {
      ASSERT_TRUE(reader.next(r));
      const double want = std::max(0.0, k - lead / 0.1) * per_line;
      EXPECT_NEAR(r.odom->theta, want, 1e-9) << "line " << k << ", lead " << lead;
      EXPECT_DOUBLE_EQ(r.scan.stamp, 1.0 + 0.1 * k);  // the scans keep the log's stamps
    }
  }
}

TEST(UrgDatReader, OdometryLeadFitsExp2) {
  // On exp2, with the lead, scans three apart overlay better during turns
  // than with the encoders taken at the line's own stamp (mean nearest-hit
  // distance 0.040 against 0.098 m over 45 turning pairs).
  const std::string path = test::datasetsDir() + "/urg04lx-mines-exp2.dat.gz";
  if (!test::fileExists(path)) GTEST_SKIP() << path << " not found (set FUZZY_SLAM_DATASETS)";
  UrgDatGeometry none;
  none.odometry_lead = 0.0;
  auto read = [&](const UrgDatGeometry& g) {
    UrgDatReader reader(path, g);
    std::vector<LogRecord> out;
    for (LogRecord r; reader.next(r);) out.push_back(r);
    return out;
  };
  const auto with = read(UrgDatGeometry()), without = read(none);
  ASSERT_EQ(with.size(), without.size());
  double d_with = 0, d_without = 0;
  int pairs = 0;
  for (size_t i = 5; i + 3 < with.size(); i += 6) {
    if (std::abs(normalizeAngleDiff(without[i + 3].odom->theta - without[i].odom->theta)) <
        3 * kDeg)
      continue;
    ++pairs;
    d_with += chamfer(with[i].scan, *with[i].odom, with[i + 3].scan, *with[i + 3].odom);
    d_without +=
        chamfer(without[i].scan, *without[i].odom, without[i + 3].scan, *without[i + 3].odom);
  }
  ASSERT_GT(pairs, 10);
  std::printf("chamfer with lead %.4f, without %.4f m (%d pairs)\n", d_with / pairs,
              d_without / pairs, pairs);
  EXPECT_LT(d_with, 0.6 * d_without) << d_with / pairs << " vs " << d_without / pairs;
}

TEST(UrgDatReader, WrongFieldCountNamesLine) {
  ScratchDir dir;
  std::ostringstream good;
  good << "1000 0 10 10";
  for (int i = 4; i < 24; ++i) good << " 0";
  for (int i = 0; i < 682; ++i) good << " " << 1000 + i;
  good << " 0";
  const std::string p = dir.write("u.dat", good.str() + "\n" + good.str() + " 7\n");
  EXPECT_EQ(detectLogFormat(p), "urg_dat");
  const std::string e = errorOf(p);
  EXPECT_NE(e.find(p + ":2:"), std::string::npos) << e;
  EXPECT_NE(e.find("708"), std::string::npos) << e;
}

TEST(RawlogReader, SimulRawlog) {
  if (!test::fileExists(kSimulRawlog)) GTEST_SKIP() << kSimulRawlog << " not found (mrpt-common)";
  EXPECT_EQ(detectLogFormat(kSimulRawlog), "rawlog");
  const auto recs = readAll(kSimulRawlog);
  ASSERT_EQ(recs.size(), 1733u);
  const Scan& s = recs[0].scan;
  ASSERT_EQ(s.ranges.size(), 361u);
  EXPECT_NEAR(s.angle_min, -M_PI / 2, 1e-6);
  EXPECT_NEAR(s.angle_increment, M_PI / 360, 1e-6);
  EXPECT_NEAR(s.range_max, 80.0, 1e-6);
  EXPECT_NEAR(s.sensor_pose.x, 0.2, 1e-6);
  EXPECT_NEAR(s.stamp, 1464600320.989009, 1e-5);
  EXPECT_NEAR(s.ranges[0], 25.941175, 1e-4);
  // The log opens with a sensory frame before any odometry increment: that
  // scan is at the odometry's origin.
  ASSERT_TRUE(recs[0].odom);
  EXPECT_DOUBLE_EQ(recs[0].odom->norm(), 0.0);

  // The accumulated odometry follows the ground truth (simul.rawlog.GT.txt:
  // "t x y theta" of the robot base, one per scan and a last extra one) step
  // by step, and the scan stamps are the ground truth's.
  std::ifstream in(kSimulRawlog + ".GT.txt");
  std::vector<std::array<double, 4>> gt;
  for (std::array<double, 4> v; in >> v[0] >> v[1] >> v[2] >> v[3];) gt.push_back(v);
  ASSERT_EQ(gt.size(), recs.size() + 1);
  std::vector<double> step_error;
  for (size_t i = 1; i < recs.size(); ++i) {
    EXPECT_NEAR(recs[i].scan.stamp, gt[i][0], 1e-5);
    const Pose2D g0(gt[i - 1][1], gt[i - 1][2], gt[i - 1][3]), g1(gt[i][1], gt[i][2], gt[i][3]);
    const Pose2D dg = g0.between(g1), dodo = recs[i - 1].odom->between(*recs[i].odom);
    step_error.push_back(std::hypot(dg.x - dodo.x, dg.y - dodo.y));
  }
  std::nth_element(step_error.begin(), step_error.begin() + step_error.size() / 2,
                   step_error.end());
  EXPECT_LT(step_error[step_error.size() / 2], 0.03);  // robot steps are ~0.08 m
}

// An old-format rawlog: its scans' sensor poses are CPose3D objects of a version the entry
// check leaves to MRPT, which then reads on from the file past the checked bytes.
TEST(RawlogReader, OldFormatEntriesAreDecodedToTheEnd) {
  const std::string path =
      "/usr/share/mrpt/datasets/2006-01ENE-21-SENA_Telecom Faculty_one_loop_only.rawlog";
  if (!test::fileExists(path)) GTEST_SKIP() << path << " not found (mrpt-common)";
  const auto recs = readAll(path);
  ASSERT_EQ(recs.size(), 225u);
  for (const LogRecord& r : recs) {
    EXPECT_GT(r.scan.ranges.size(), 100u);
    EXPECT_TRUE(r.odom);
  }
}

TEST(RawlogReader, ObservationsOnlyLayout) {
  // Written here with MRPT: odometry observations (absolute poses) and
  // scans, the layout of newer rawlogs; one scan is left to right.
  ScratchDir dir;
  const std::string path = dir.file("obs.rawlog");
  {
    mrpt::io::CFileGZOutputStream f(path);
    auto ar = mrpt::serialization::archiveFrom(f);
    for (int i = 0; i < 3; ++i) {
      auto odo = mrpt::obs::CObservationOdometry::Create();
      odo->timestamp = mrpt::Clock::fromDouble(50.0 + i);
      odo->odometry = mrpt::poses::CPose2D(0.5 * i, 0.1, 0.2 * i);
      ar << *odo;
      auto scan = mrpt::obs::CObservation2DRangeScan::Create();
      scan->timestamp = mrpt::Clock::fromDouble(50.2 + i);
      scan->aperture = M_PI;
      scan->maxRange = 30.0f;
      scan->rightToLeft = i != 2;
      scan->sensorPose = mrpt::poses::CPose3D(0.1, 0.0, 0.3, 0.0, 0.0, 0.0);
      scan->resizeScan(181);
      for (size_t k = 0; k < 181; ++k) scan->setScanRange(k, 1.0f + 0.01f * k);
      for (size_t k = 0; k < 181; ++k) scan->setScanRangeValidity(k, k != 5);
      scan->setScanRange(5, 30.0f);  // invalid at the maximum: no return
      ar << *scan;
    }
  }
  auto reader = openLog(path);
  EXPECT_TRUE(reader->hasOdometry());
  std::vector<LogRecord> recs;
  for (LogRecord r; reader->next(r);) recs.push_back(r);
  ASSERT_EQ(recs.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    const LogRecord& r = recs[i];
    EXPECT_NEAR(r.scan.stamp, 50.2 + i, 1e-5);
    ASSERT_TRUE(r.odom);
    EXPECT_NEAR(r.odom->x, 0.5 * i, 1e-9);  // the odometry read just before
    EXPECT_NEAR(r.odom->theta, 0.2 * i, 1e-9);
    EXPECT_NEAR(r.scan.sensor_pose.x, 0.1, 1e-9);
    EXPECT_NEAR(r.scan.angle_min, -M_PI / 2, 1e-6);  // MRPT keeps the aperture in float
    EXPECT_NEAR(r.scan.angle_increment, M_PI / 180, 1e-8);
    EXPECT_EQ(r.line, static_cast<size_t>(2 * i + 2));
  }
  EXPECT_FLOAT_EQ(recs[0].scan.ranges[0], 1.0f);
  EXPECT_TRUE(recs[0].scan.isMaxRange(5));
  // Left to right: stored reversed, so beam 0 is still the rightmost.
  EXPECT_FLOAT_EQ(recs[2].scan.ranges[0], 2.8f);
  EXPECT_TRUE(recs[2].scan.isMaxRange(175));
}

namespace {

sensor_msgs::LaserScan makeScan(double t, const std::string& frame, bool clockwise) {
  sensor_msgs::LaserScan m;
  m.header.stamp = ros::Time(t);
  m.header.frame_id = frame;
  m.angle_min = clockwise ? 1.0 : -1.0;
  m.angle_increment = clockwise ? -0.01 : 0.01;
  m.angle_max = -m.angle_min;
  m.range_min = 0.1;
  m.range_max = 10.0;
  for (int k = 0; k < 201; ++k) m.ranges.push_back(1.0f + 0.01f * k);
  return m;
}

geometry_msgs::TransformStamped makeTf(double t, const std::string& parent,
                                       const std::string& child, double x, double y, double yaw) {
  geometry_msgs::TransformStamped tf;
  tf.header.stamp = ros::Time(t);
  tf.header.frame_id = parent;
  tf.child_frame_id = child;
  tf.transform.translation.x = x;
  tf.transform.translation.y = y;
  tf.transform.rotation.z = std::sin(yaw / 2);
  tf.transform.rotation.w = std::cos(yaw / 2);
  return tf;
}

// A bag with 3 scans at t = 100.05, 100.15, 100.25 and the base moving along
// x at 1 m/s turning at 0.5 rad/s, as /odom messages and/or /tf.
std::string writeBag(const ScratchDir& dir, const std::string& name, bool odom_topic,
                     bool tf_odom) {
  const std::string path = dir.file(name);
  rosbag::Bag bag(path, rosbag::bagmode::Write);
  tf2_msgs::TFMessage stat;
  stat.transforms.push_back(makeTf(100.0, "base_link", "laser", 0.3, 0.0, 0.0));
  bag.write("/tf_static", ros::Time(100.0), stat);
  for (int i = 0; i <= 30; ++i) {
    const double t = 100.0 + 0.01 * i;
    if (odom_topic) {
      nav_msgs::Odometry o;
      o.header.stamp = ros::Time(t);
      o.header.frame_id = "odom";
      o.child_frame_id = "base_link";
      o.pose.pose.position.x = t - 100.0;
      o.pose.pose.orientation.z = std::sin(0.25 * (t - 100.0));
      o.pose.pose.orientation.w = std::cos(0.25 * (t - 100.0));
      bag.write("/odom", ros::Time(t), o);
    }
    if (tf_odom && i % 2 == 0) {
      tf2_msgs::TFMessage m;
      m.transforms.push_back(makeTf(t, "odom", "base_link", t - 100.0, 0.0, 0.5 * (t - 100.0)));
      bag.write("/tf", ros::Time(t), m);
    }
    if (i % 10 == 5) bag.write("/scan", ros::Time(t), makeScan(t, "laser", i == 25));
  }
  bag.close();
  return path;
}

}  // namespace

TEST(RosbagReader, ScansWithOdometryTopic) {
  ScratchDir dir;
  const std::string bag = writeBag(dir, "odom.bag", true, false);
  EXPECT_EQ(detectLogFormat(bag), "rosbag");
  auto reader = openLog(bag);
  EXPECT_TRUE(reader->hasOdometry());
  std::vector<LogRecord> recs;
  for (LogRecord r; reader->next(r);) recs.push_back(r);
  ASSERT_EQ(recs.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    const LogRecord& r = recs[i];
    EXPECT_NEAR(r.scan.stamp, 100.05 + 0.1 * i, 1e-6);
    ASSERT_TRUE(r.odom);
    EXPECT_NEAR(r.odom->x, 0.05 + 0.1 * i, 1e-6);
    EXPECT_NEAR(r.odom->theta, 0.5 * (0.05 + 0.1 * i), 1e-6);
    EXPECT_NEAR(r.scan.sensor_pose.x, 0.3, 1e-9);  // from /tf_static
    EXPECT_EQ(r.scan.ranges.size(), 201u);
    EXPECT_NEAR(r.scan.angle_min, -1.0, 1e-6);
    EXPECT_NEAR(r.scan.angle_increment, 0.01, 1e-6);
  }
  // The clockwise scan comes out counter-clockwise: same beam directions.
  EXPECT_FLOAT_EQ(recs[2].scan.ranges[0], 3.0f);  // the beam at -1 rad was the last one
  EXPECT_FLOAT_EQ(recs[1].scan.ranges[0], 1.0f);
}

// Issue 18 item 4: a bag's malformed scans come back rejected with the
// reasons the nodelet's sensor bridge gives (one conversion, one check).
TEST(RosbagReader, MalformedScansAreRejectedWithTheBridgesReasons) {
  ScratchDir dir;
  const std::string path = dir.file("bad.bag");
  std::vector<sensor_msgs::LaserScan> sent;
  {
    rosbag::Bag bag(path, rosbag::bagmode::Write);
    for (int i = 0; i < 6; ++i) {
      sensor_msgs::LaserScan m = makeScan(100.0 + i, "laser", false);
      if (i == 1) m.angle_increment = 0.0f;
      if (i == 2) m.angle_increment = std::nanf("");
      if (i == 3) m.ranges.resize(100);
      if (i == 4) std::swap(m.range_min, m.range_max);
      bag.write("/scan", m.header.stamp, m);
      sent.push_back(m);
    }
  }
  std::vector<LogRecord> recs = readAll(path);
  ASSERT_EQ(recs.size(), 6u);
  for (size_t i = 0; i < recs.size(); ++i) {
    EXPECT_EQ(recs[i].rejected, fromLaserScan(sent[i]).error) << i;
    EXPECT_EQ(recs[i].rejected.empty(), i == 0 || i == 5) << i << ": " << recs[i].rejected;
    EXPECT_EQ(recs[i].line, i + 1);
  }
  EXPECT_EQ(recs[1].rejected, "angle_increment is zero");
}

TEST(RosbagReader, OdometryFromTfInterpolated) {
  ScratchDir dir;
  const std::string bag = writeBag(dir, "tf.bag", false, true);
  auto reader = openLog(bag);
  EXPECT_TRUE(reader->hasOdometry());
  LogRecord r;
  ASSERT_TRUE(reader->next(r));
  ASSERT_TRUE(r.odom);
  // /tf every 0.02 s, the scan at 100.05: interpolated between 100.04 and 100.06.
  EXPECT_NEAR(r.odom->x, 0.05, 1e-6);
  EXPECT_NEAR(r.odom->theta, 0.025, 1e-6);
}

TEST(RosbagReader, NoOdometryAndNoScans) {
  ScratchDir dir;
  const std::string bag = writeBag(dir, "bare.bag", false, false);
  auto reader = openLog(bag);
  EXPECT_FALSE(reader->hasOdometry());
  LogRecord r;
  ASSERT_TRUE(reader->next(r));
  EXPECT_FALSE(r.odom);

  const std::string empty = dir.file("empty.bag");
  {
    rosbag::Bag b(empty, rosbag::bagmode::Write);
    std_msgs::String s;
    b.write("/chatter", ros::Time(1.0), s);
  }
  try {
    openLog(empty);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("LaserScan"), std::string::npos) << e.what();
  }
}

TEST(LogFormat, UnknownAndMissingFiles) {
  ScratchDir dir;
  const std::string p = dir.write("x.txt", "hello world\n");
  EXPECT_THROW(detectLogFormat(p), std::runtime_error);
  EXPECT_THROW(openLog(dir.file("missing.log")), std::runtime_error);
  const std::string garbage = dir.write("garbage.bag", "#ROSBAG V2.0\nnot really a bag");
  EXPECT_THROW(openLog(garbage), std::runtime_error);
  const std::string bad_rawlog =
      dir.write("bad.rawlog", "this is not a serialized MRPT object stream....");
  EXPECT_NE(errorOf(bad_rawlog).find(bad_rawlog + ":entry 1:"), std::string::npos)
      << errorOf(bad_rawlog);
}

// An aperture written in degrees (180, more than a turn in radians) and a
// laser mounted upside down (rolled by pi): the beams still point where the
// laser looked, counter-clockwise in the robot's frame.
TEST(RawlogReader, ApertureInDegreesAndUpsideDownLaser) {
  ScratchDir dir;
  const std::string path = dir.file("odd.rawlog");
  {
    mrpt::io::CFileGZOutputStream f(path);
    auto ar = mrpt::serialization::archiveFrom(f);
    for (int i = 0; i < 2; ++i) {
      auto scan = mrpt::obs::CObservation2DRangeScan::Create();
      scan->timestamp = mrpt::Clock::fromDouble(10.0 + i);
      scan->aperture = i == 0 ? 180.0f : static_cast<float>(M_PI);
      scan->maxRange = 30.0f;
      // Scan 1: upside down (roll pi), turned 0.3 rad left on the robot.
      scan->sensorPose =
          i == 0 ? mrpt::poses::CPose3D() : mrpt::poses::CPose3D(0.1, 0.0, 0.3, 0.3, 0.0, M_PI);
      scan->resizeScan(181);
      for (size_t k = 0; k < 181; ++k) {
        scan->setScanRange(k, 1.0f + 0.01f * k);
        scan->setScanRangeValidity(k, true);
      }
      ar << *scan;
    }
  }
  auto reader = openLog(path);
  std::vector<LogRecord> recs;
  for (LogRecord r; reader->next(r);) recs.push_back(r);
  ASSERT_EQ(recs.size(), 2u);
  EXPECT_TRUE(recs[0].rejected.empty()) << recs[0].rejected;
  EXPECT_NEAR(recs[0].scan.angle_min, -M_PI / 2, 1e-6);
  EXPECT_NEAR(recs[0].scan.angle_increment, M_PI / 180, 1e-8);
  ASSERT_EQ(reader->warnings().size(), 1u);
  EXPECT_NE(reader->warnings()[0].find("read in degrees"), std::string::npos)
      << reader->warnings()[0];
  // Upside down: the laser's first beam (its right, -90 deg) points to the
  // robot's left, so it is the last one here, at +90 deg from the mount's heading.
  const Scan& u = recs[1].scan;
  EXPECT_NEAR(u.sensor_pose.theta, 0.3, 1e-6);  // where its x axis points
  EXPECT_GT(u.angle_increment, 0.0);
  EXPECT_FLOAT_EQ(u.ranges[180], 1.0f);
  EXPECT_NEAR(u.angle(180), M_PI / 2, 1e-6);
}

TEST(RawlogReader, TruncatedFileNamesTheEntry) {
  if (!test::fileExists(kSimulRawlog)) GTEST_SKIP() << kSimulRawlog << " not found (mrpt-common)";
  ScratchDir dir;
  std::ifstream in(kSimulRawlog, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string cut = dir.file("cut.rawlog");
  std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() / 2 + 7);
  const std::string e = errorOf(cut);
  EXPECT_NE(e.find(cut + ":entry "), std::string::npos) << e;
  EXPECT_EQ(e.find(":entry 1:"), std::string::npos) << e;  // far into the log
}
