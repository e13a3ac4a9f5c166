// fuzzy_slam_offline end to end: CARMEN logs and bags written from a
// synthetic world (known truth) are mapped by the real binary; its outputs are
// read back. Bad input and unwritable outputs give the documented messages and
// codes; log headers, sensor profiles and no-return values are read from the
// data and reported (issue 18).
#include <geometry_msgs/TransformStamped.h>
#include <gtest/gtest.h>
#include <limits.h>
#include <rosbag/bag.h>
#include <sensor_msgs/LaserScan.h>
#include <tf2_msgs/TFMessage.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <sstream>

#include "fuzzy_slam/io/log_reader.h"
#include "fuzzy_slam/io/map_server_files.h"
#include "fuzzy_slam/io/mapper_params.h"
#include "fuzzy_slam/io/occupancy_raster.h"
#include "fuzzy_slam/io/tum_trajectory.h"
#include "fuzzy_slam/ros/map_saver.h"
#include "fuzzy_slam/ros/msg_conversion.h"
#include "io_test_support.h"
#include "synthetic_world.h"

using namespace fuzzy_slam;
using fuzzy_slam::test::ScratchDir;

namespace {

std::string offlineBinary() {
  return fuzzy_slam::test::toolBinary("fuzzy_slam_offline");
}

struct RunResult {
  int code;
  std::string err;
};

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A text's lines, and back (each line ended by a newline).
std::vector<std::string> linesOf(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream is(text);
  for (std::string l; std::getline(is, l);) lines.push_back(l);
  return lines;
}
std::string joinLines(const std::vector<std::string>& lines) {
  std::string text;
  for (const auto& l : lines) text += l + "\n";
  return text;
}

// `limits`: shell commands before the run (ulimit, timeout prefix).
RunResult runOffline(const ScratchDir& dir, const std::string& args,
                     const std::string& limits = "") {
  const std::string err = dir.file("stderr.txt");
  const int rc =
      std::system((limits + offlineBinary() + " " + args + " --quiet 2> '" + err + "'").c_str());
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, readFile(err)};
}

std::vector<Pose2D> truthPath(int n) {
  // Through the office world, turning gently: 4 cm and 0.5 deg per scan.
  std::vector<Pose2D> p;
  Pose2D pose(-2.0, -0.3, 0.0);
  for (int i = 0; i < n; ++i) {
    p.push_back(pose);
    pose = pose.compose(Pose2D(0.04, 0.0, 0.5 * M_PI / 180));
  }
  return p;
}

// How a synthetic CARMEN log is written: beams over 180 deg in front, the
// header lines first, beams that see nothing reading `no_return` (plus
// (k % 6) cm, a SICK's jitter, when jitter is set).
struct CarmenLogSpec {
  int beams = 180;
  std::string header;
  double no_return = 81.83;
  bool jitter = false;
  fuzzy_slam::testing::World world = fuzzy_slam::testing::officeWorld();
};

// A SICK-style CARMEN log of the world along `truth`, odometry 3 % long in
// translation.
std::string writeCarmenLog(const ScratchDir& dir, const std::vector<Pose2D>& truth,
                           const CarmenLogSpec& c = CarmenLogSpec(),
                           const std::string& name = "synthetic.log") {
  fuzzy_slam::testing::LaserSpec spec;
  spec.beams = c.beams;
  spec.angle_min = -M_PI / 2;
  // 180 beams: 1 deg steps to +89 deg; 181 or 361: both ends included.
  spec.increment = M_PI / (c.beams % 2 == 0 ? c.beams : c.beams - 1);
  spec.range_min = 0.0;
  spec.range_max = 81.0;
  std::ostringstream log;
  log << "PARAM robot_frontlaser_offset 0.0 nohost 0\n" << c.header;
  Pose2D odom = truth[0];
  for (size_t i = 0; i < truth.size(); ++i) {
    if (i > 0) {
      Pose2D d = truth[i - 1].between(truth[i]);
      odom = odom.compose(Pose2D(1.03 * d.x, 1.03 * d.y, d.theta));
    }
    const Scan s = fuzzy_slam::testing::makeScan(c.world, truth[i], spec, 0.0);
    const double t = 10.0 + 0.1 * i;
    log << "FLASER " << c.beams;
    for (size_t k = 0; k < s.ranges.size(); ++k)
      log << " " << (s.ranges[k] > 0 ? s.ranges[k] : c.no_return + (c.jitter ? 0.01 * (k % 6) : 0));
    log << " " << odom.x << " " << odom.y << " " << odom.theta << " " << odom.x << " " << odom.y
        << " " << odom.theta << " " << t << " host " << t << "\n";
  }
  return dir.write(name, log.str());
}

// The largest position error of `traj` against `truth`, as motions from the first pose.
double worstError(const std::vector<io::StampedPose2D>& traj, const std::vector<Pose2D>& truth) {
  double worst = 0;
  for (size_t i = 0; i < truth.size() && i < traj.size(); ++i) {
    const Pose2D t = truth[0].between(truth[i]);
    const Pose2D e = traj[0].pose.between(traj[i].pose);
    worst = std::max(worst, std::hypot(t.x - e.x, t.y - e.y));
  }
  return traj.size() == truth.size() ? worst : 1e9;
}

}  // namespace

TEST(OfflineRunner, SyntheticCarmenLogEndToEnd) {
  ScratchDir dir;
  const auto truth = truthPath(60);
  const std::string log = writeCarmenLog(dir, truth);
  const std::string out = dir.file("out");
  const RunResult r = runOffline(dir, "--input " + log + " --output " + out + " --seed 3");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"trajectory.tum", "odometry.tum", "map.pgm", "map.yaml", "occupied.png",
                        "space.png", "combined.png", "summary.json"})
    EXPECT_TRUE(test::fileExists(out + "/" + f)) << f;

  // One pose per scan; the map frame starts at the first scan, so compare
  // motions from the first pose.
  const auto traj = io::readTum(out + "/trajectory.tum");
  ASSERT_EQ(traj.size(), truth.size());
  double worst = 0;
  for (size_t i = 0; i < truth.size(); ++i) {
    EXPECT_NEAR(traj[i].stamp, 10.0 + 0.1 * i, 1e-6);
    const Pose2D t = truth[0].between(truth[i]);
    const Pose2D e = traj[0].pose.between(traj[i].pose);
    worst = std::max(worst, std::hypot(t.x - e.x, t.y - e.y));
  }
  // The odometry alone ends 3 % x 2.4 m = 7 cm off; registration must do better.
  EXPECT_LT(worst, 0.05);

  const std::string j = readFile(out + "/summary.json");
  EXPECT_NE(j.find("\"scans_read\": 60,"), std::string::npos) << j;
  EXPECT_NE(j.find("\"sensor_profile\": \"sick_lms\""), std::string::npos) << j;
  EXPECT_NE(j.find("\"motion_model\": \"odometry\""), std::string::npos) << j;

  // The map shows the room's right wall (x = 5; the part no box hides) as
  // occupied and the middle as free.
  const io::OccupancyRaster m = io::readMapServer(out + "/map.yaml");
  auto at = [&](double x, double y) {
    // Map frame = first scan's pose: express the world point in it.
    const Point2D p = truth[0].inverse().transform({x, y});
    const int cx = static_cast<int>(std::floor((p.x - m.origin_x) / m.resolution));
    const int cy = static_cast<int>(std::floor((p.y - m.origin_y) / m.resolution));
    return (cx >= 0 && cy >= 0 && cx < m.width && cy < m.height) ? m.at(cx, cy) : -100;
  };
  int wall = 0;
  for (int k = 0; k < 20; ++k) {
    const double y = -0.3 + 0.05 * k;
    wall += (at(5.0 - 0.01, y) == 100 || at(5.0 + 0.01, y) == 100);
  }
  EXPECT_GE(wall, 16);
  EXPECT_EQ(at(0.0, -0.3), 0);

  // With loop closure: loops.csv, loops.png and submaps.csv, whose submaps
  // cover the trajectory's scans in order, each once.
  const std::string lc = dir.file("out_lc");
  const RunResult rl = runOffline(dir, "--input " + log + " --output " + lc +
                                           " --param loop_closure/enabled=true"
                                           " --param loop_closure/submap_distance=0.5");
  ASSERT_EQ(rl.code, 0) << rl.err;
  for (const char* f : {"loops.csv", "loops.png", "submaps.csv"})
    EXPECT_TRUE(test::fileExists(lc + "/" + f)) << f;
  std::ifstream sub(lc + "/submaps.csv");
  std::string line;
  std::getline(sub, line);
  EXPECT_EQ(line, "submap,first_stamp,last_stamp,scans");
  size_t next = 0, rows = 0;
  while (std::getline(sub, line)) {
    int k;
    double first, last;
    size_t n;
    ASSERT_EQ(std::sscanf(line.c_str(), "%d,%lf,%lf,%zu", &k, &first, &last, &n), 4) << line;
    EXPECT_EQ(k, static_cast<int>(rows++));
    EXPECT_NEAR(first, 10.0 + 0.1 * next, 1e-6) << line;
    EXPECT_NEAR(last, 10.0 + 0.1 * (next + n - 1), 1e-6) << line;
    next += n;
  }
  EXPECT_GE(rows, 3u);
  EXPECT_EQ(next, truth.size());

  // summary.json: the map memory is the global map's plus what draws it again
  // (the kept scans; with loop closure the submaps).
  auto summaryNumber = [](const std::string& run, const std::string& key) {
    const std::string text = readFile(run + "/summary.json"), field = "\"" + key + "\": ";
    const size_t at = text.find(field);
    return at == std::string::npos ? -1.0 : std::atof(text.c_str() + at + field.size());
  };
  EXPECT_GT(summaryNumber(out, "global_map_memory_mb"), 0.0);
  EXPECT_LT(summaryNumber(out, "global_map_memory_mb"), summaryNumber(out, "map_memory_mb"));
  EXPECT_GT(summaryNumber(lc, "global_map_memory_mb"), 0.0);
  EXPECT_LT(summaryNumber(lc, "global_map_memory_mb"), summaryNumber(lc, "map_memory_mb"));
}

TEST(OfflineRunner, MapPgmSaveMapAndTopicAgree) {
  // The ternary map three ways, under a rule set by parameters: the runner's
  // map.pgm, and from a Mapper fed the same log in this process, the /map
  // message and the save_map files. All three are the same cells.
  ScratchDir dir;
  const std::string log = writeCarmenLog(dir, truthPath(40));
  const std::vector<std::pair<std::string, std::string>> params = {
      {"sensor/profile", "sick_lms"},
      {"mapper/motion_model", "odometry"},
      {"mapper/seed", "2"},
      {"occupancy/occupied_thresh", "0.4"},
      {"occupancy/min_readings", "3"}};
  std::string args = "--input " + log + " --output " + dir.file("out");
  for (const auto& [name, value] : params) args += " --param " + name + "=" + value;
  const RunResult r = runOffline(dir, args);
  ASSERT_EQ(r.code, 0) << r.err;
  const io::OccupancyRaster pgm = io::readMapServer(dir.file("out/map.yaml"));

  MapperOptions options;
  io::applyParams(options, params);
  Mapper mapper(options);
  auto reader = io::openLog(log);
  io::LogRecord rec;
  while (reader->next(rec)) mapper.addScan(rec.scan, rec.odom);
  mapper.finish();
  const io::OccupancyRaster raster = io::occupancyFrom(mapper);
  ASSERT_GT(raster.width, 0);
  int occupied = 0, free = 0;
  for (int8_t v : raster.data) occupied += v == 100, free += v == 0;
  EXPECT_GT(occupied, 100);
  EXPECT_GT(free, 1000);

  EXPECT_EQ(pgm.width, raster.width);
  EXPECT_EQ(pgm.height, raster.height);
  EXPECT_NEAR(pgm.origin_x, raster.origin_x, 1e-6);
  EXPECT_NEAR(pgm.origin_y, raster.origin_y, 1e-6);
  EXPECT_EQ(pgm.data, raster.data);

  const nav_msgs::OccupancyGrid msg = ros_layer::toOccupancyGrid(mapper, "map", ros::Time(1));
  EXPECT_EQ(msg.info.width, static_cast<uint32_t>(raster.width));
  EXPECT_EQ(msg.info.height, static_cast<uint32_t>(raster.height));
  EXPECT_NEAR(msg.info.origin.position.x, raster.origin_x, 1e-6);
  EXPECT_NEAR(msg.info.origin.position.y, raster.origin_y, 1e-6);
  EXPECT_EQ(msg.data, raster.data);

  ros_layer::saveMapFiles(mapper, dir.file("saved"));
  const io::OccupancyRaster saved = io::readMapServer(dir.file("saved.yaml"));
  EXPECT_EQ(saved.width, raster.width);
  EXPECT_NEAR(saved.origin_x, raster.origin_x, 1e-6);
  EXPECT_EQ(saved.data, raster.data);

  // The rule set made a difference: under the defaults other cells are occupied.
  Mapper plain(
      (io::applyParams(options = MapperOptions(), {params.begin(), params.begin() + 3}), options));
  reader = io::openLog(log);
  while (reader->next(rec)) plain.addScan(rec.scan, rec.odom);
  EXPECT_NE(io::occupancyFrom(plain).data, raster.data);
}

TEST(OfflineRunner, IntelLoopClosureAcceptsNoWrongLoop) {
  // Seeds 11 and 12 of intel with loop closure each accepted a loop 0.31-0.32
  // m off the reference before the graph's consistency check
  // (LoopClosureOptions::max_loop_chi2); bench/check_loops.py judges every
  // accepted edge against the reference (exit code 1 on a wrong one), by the
  // anchor scans and by the submaps' content.
  const std::string data = fuzzy_slam::test::datasetsDir();
  const std::string log = data + "/intel.raw.log.gz", ref = data + "/intel.gt.tum";
  if (!fuzzy_slam::test::fileExists(log) || !fuzzy_slam::test::fileExists(ref))
    GTEST_SKIP() << log << " not found (set FUZZY_SLAM_DATASETS)";
  ScratchDir dir;
  for (int seed : {11, 12}) {
    const std::string out = dir.file("seed" + std::to_string(seed));
    const RunResult r =
        runOffline(dir, "--input '" + log + "' --output '" + out + "' --seed " +
                            std::to_string(seed) + " --param loop_closure/enabled=true");
    ASSERT_EQ(r.code, 0) << r.err;
    const std::string check = "/usr/bin/python3 " + std::string(FUZZY_SLAM_SOURCE_DIR) +
                              "/bench/check_loops.py '" + out + "/loops.csv' '" + ref +
                              "' --submaps '" + out + "/submaps.csv' --trajectory '" + out +
                              "/trajectory.tum'";
    const int rc = std::system(check.c_str());
    EXPECT_EQ(WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, 0) << "seed " << seed << ": " << check;
  }
}

TEST(OfflineRunner, CorruptLogStopsNamingFileAndLine) {
  ScratchDir dir;
  std::vector<std::string> lines = linesOf(readFile(writeCarmenLog(dir, truthPath(5))));
  // Break line 4 (the third FLASER): cut it in half.
  lines[3] = lines[3].substr(0, lines[3].size() / 2);
  const std::string log = dir.write("broken.log", joinLines(lines));
  const RunResult r = runOffline(dir, "--input " + log + " --output " + dir.file("o"));
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find(log + ":4:"), std::string::npos) << r.err;
}

TEST(OfflineRunner, UnwritableOutputAndBadParameters) {
  ScratchDir dir;
  const std::string log = writeCarmenLog(dir, truthPath(5));
  const std::string file = dir.write("plain_file", "x");
  RunResult r = runOffline(dir, "--input " + log + " --output " + file + "/sub");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(file), std::string::npos) << r.err;

  r = runOffline(dir,
                 "--input " + log + " --output " + dir.file("o") + " --param registration/nope=1");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("registration/nope"), std::string::npos) << r.err;

  r = runOffline(dir, "--input " + dir.file("missing.log") + " --output " + dir.file("o"));
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("missing.log"), std::string::npos) << r.err;
}

TEST(OfflineRunner, BadScansAreCountedAndNamed) {
  ScratchDir dir;
  std::vector<std::string> lines = linesOf(readFile(writeCarmenLog(dir, truthPath(12))));
  // Line 8 (scan 6) goes back in time; line 10 (scan 8) has no valid reading.
  lines[7].replace(lines[7].find(" 10.6 host"), 10, " 10.2 host");
  std::string no_returns = "FLASER 180";
  for (int k = 0; k < 180; ++k) no_returns += " 81.83";
  lines[9] = no_returns + " 0 0 0 0 0 0 10.85 host 10.85";
  const std::string log = dir.write("bad_scans.log", joinLines(lines));
  const std::string out = dir.file("o");
  const RunResult r = runOffline(dir, "--input " + log + " --output " + out);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find(log + ":8: scan rejected"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(log + ":10: scan rejected"), std::string::npos) << r.err;
  const std::string j = readFile(out + "/summary.json");
  EXPECT_NE(j.find("\"scans_read\": 12,"), std::string::npos) << j;
  EXPECT_NE(j.find("\"scans_rejected\": 2,"), std::string::npos) << j;
  EXPECT_NE(j.find("\"scans_used\": 10,"), std::string::npos) << j;
  EXPECT_EQ(io::readTum(out + "/trajectory.tum").size(), 10u);
}

namespace {

// The parameter table of docs/parameters.md: from the header line
// --list-params prints up to the first line that is not a table row.
const char* kParamsHeader = "| parameter | unit | default | range | description |";
const std::string kParamsDoc = std::string(FUZZY_SLAM_SOURCE_DIR) + "/docs/parameters.md";

std::vector<std::string> readLines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// The lines before the table (`before`) and the table itself.
std::vector<std::string> paramsTable(const std::vector<std::string>& doc,
                                     std::vector<std::string>* before = nullptr) {
  std::vector<std::string> table;
  bool in_table = false;
  for (const std::string& line : doc) {
    if (line == kParamsHeader) in_table = true;
    if (in_table && line.rfind("|", 0) != 0) break;
    if (in_table)
      table.push_back(line);
    else if (before)
      before->push_back(line);
  }
  return table;
}

std::vector<std::string> listedParams(const ScratchDir& dir) {
  const std::string out = dir.file("params.md");
  EXPECT_EQ(std::system((offlineBinary() + " --list-params > '" + out + "'").c_str()), 0);
  return readLines(out);
}

}  // namespace

// Issue 18 item 1: the field of view in radians next to a resolution in
// degrees (a public 361-beam log's header). Read as 3.14 deg, every beam was
// turned by up to 88 deg and the run went astray; read right, it maps.
TEST(OfflineRunner, RadianFieldOfViewIsReadRightAndReported) {
  ScratchDir dir;
  const auto truth = truthPath(40);
  CarmenLogSpec c;
  c.beams = 361;
  c.header =
      "PARAM laser_front_laser_fov 3.14159 nohost 0\n"
      "PARAM laser_front_laser_resolution 0.5 nohost 0\n";
  const std::string log = writeCarmenLog(dir, truth, c);
  const std::string out = dir.file("out");
  const RunResult r = runOffline(dir, "--input " + log + " --output " + out);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err.find("warning"), std::string::npos) << r.err;
  EXPECT_LT(worstError(io::readTum(out + "/trajectory.tum"), truth), 0.05);
  const std::string j = readFile(out + "/summary.json");
  EXPECT_NE(j.find("\"beams\": 361,"), std::string::npos) << j;
  EXPECT_NE(j.find("\"angle_min\": -1.5708,"), std::string::npos) << j;
  EXPECT_NE(j.find("\"angle_increment\": 0.00872665,"), std::string::npos) << j;
  EXPECT_NE(j.find("\"range_max\": 81.8,"), std::string::npos) << j;
  EXPECT_NE(j.find("PARAM laser_front_laser_fov 3.14159 (line 2) in radians"), std::string::npos)
      << j;
}

// A header that fits its beams in no reading: a warning on stderr (quiet or
// not) and in summary.json, naming the file and the PARAM lines.
TEST(OfflineRunner, HeaderThatFitsNoReadingWarns) {
  ScratchDir dir;
  const auto truth = truthPath(10);
  CarmenLogSpec c;
  c.beams = 361;
  c.header =
      "PARAM laser_front_laser_fov 180 nohost 0\n"
      "PARAM laser_front_laser_resolution 1 nohost 0\n";
  const std::string log = writeCarmenLog(dir, truth, c);
  const std::string out = dir.file("out");
  const RunResult r = runOffline(dir, "--input " + log + " --output " + out);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string want = "warning: " + log + ":4: PARAM laser_front_laser_fov 180 (line 2)";
  EXPECT_NE(r.err.find(want), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("laser_front_laser_resolution 1 (line 3) do not fit 361 beams"),
            std::string::npos)
      << r.err;
  EXPECT_NE(readFile(out + "/summary.json").find("do not fit 361 beams"), std::string::npos);
}

// Issue 18 item 2: without --sensor the profile comes from the scans: a
// ROBOTLASER1 log of a UTM-30LX (1081 beams, 0.25 deg, 270 deg, 60 m) is
// not mapped as a SICK LMS because it is a CARMEN log.
TEST(OfflineRunner, SensorProfileFromTheScans) {
  ScratchDir dir;
  const auto world = fuzzy_slam::testing::officeWorld();
  fuzzy_slam::testing::LaserSpec spec;
  spec.beams = 1081;
  spec.angle_min = -135 * M_PI / 180;
  spec.increment = 0.25 * M_PI / 180;
  spec.range_max = 60.0;
  std::ostringstream log;
  const auto truth = truthPath(5);
  for (size_t i = 0; i < truth.size(); ++i) {
    const Scan s = fuzzy_slam::testing::makeScan(world, truth[i], spec);
    log << "ROBOTLASER1 0 " << spec.angle_min << " " << 270 * M_PI / 180 << " " << spec.increment
        << " 60 0.01 0 1081";
    for (float v : s.ranges) log << " " << v;
    const Pose2D& p = truth[i];
    log << " 0 " << p.x << " " << p.y << " " << p.theta << " " << p.x << " " << p.y << " "
        << p.theta << " 0 0 0 0 0 " << 10.0 + 0.1 * i << " host 0\n";
  }
  const std::string path = dir.write("utm.log", log.str());
  const std::string out = dir.file("out");
  const RunResult r = runOffline(dir, "--input " + path + " --output " + out);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string j = readFile(out + "/summary.json");
  EXPECT_NE(j.find("\"sensor_profile\": \"utm30lx\""), std::string::npos) << j;
  EXPECT_NE(j.find("picked from the scans: 1081 beams 0.25 deg apart"), std::string::npos) << j;
  EXPECT_NE(j.find("\"range_max\": 30,"), std::string::npos) << j;  // the profile's
  // A SICK-like log (180 beams of 1 deg, 81.8 m) gets the SICK profile.
  const std::string sick = writeCarmenLog(dir, truthPath(5));
  ASSERT_EQ(runOffline(dir, "--input " + sick + " --output " + out).code, 0);
  EXPECT_NE(readFile(out + "/summary.json").find("\"sensor_profile\": \"sick_lms\""),
            std::string::npos);
}

// A no-return value at 51.06-51.11 m (infinite-corridor's SICK): found at the
// top of the range histogram and taken as no-returns, so the map holds the
// room and not arcs 51 m away; with sensor/range_max given it is not looked for.
TEST(OfflineRunner, NoReturnValueIsFoundInTheScans) {
  ScratchDir dir;
  const auto truth = truthPath(40);
  CarmenLogSpec c;
  c.world.segments.erase(c.world.segments.begin() + 1);  // the room's right wall: open
  c.no_return = 51.06;
  c.jitter = true;
  const std::string log = writeCarmenLog(dir, truth, c);
  const std::string out = dir.file("out");
  const RunResult r = runOffline(dir, "--input " + log + " --output " + out);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string j = readFile(out + "/summary.json");
  EXPECT_NE(j.find("\"no_return\": {\"found\": true, \"low\": 50.91, \"high\": 51.21"),
            std::string::npos)
      << j;
  EXPECT_EQ(j.find("\"readings\": 0,"), std::string::npos) << j;
  const io::OccupancyRaster m = io::readMapServer(out + "/map.yaml");
  // The room is 8 m x 5 m; arcs at 51 m would make the map 100 m wide.
  EXPECT_LT(m.width * m.resolution, 20.0);
  EXPECT_LT(m.height * m.resolution, 20.0);
  EXPECT_LT(worstError(io::readTum(out + "/trajectory.tum"), truth), 0.05);

  const RunResult g =
      runOffline(dir, "--input " + log + " --output " + out + " --param sensor/range_max=60");
  ASSERT_EQ(g.code, 0) << g.err;
  EXPECT_NE(readFile(out + "/summary.json").find("not looked for: sensor/range_max is given"),
            std::string::npos);
}

// A profile that throws away a large share of the readings (the URG-04LX's
// 4.095 m on a SICK log) is said loudly, quiet or not, and in summary.json.
TEST(OfflineRunner, WrongProfileWarns) {
  ScratchDir dir;
  const std::string log = writeCarmenLog(dir, truthPath(30));
  const std::string out = dir.file("out");
  const RunResult r = runOffline(dir, "--input " + log + " --output " + out + " --sensor urg04lx");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: " + log + ": first scans: sensor profile urg04lx drops"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("wrong profile?"), std::string::npos) << r.err;
  const std::string j = readFile(out + "/summary.json");
  EXPECT_NE(j.find("\"warnings\": [\n    \"" + log + ": first scans: sensor profile urg04lx"),
            std::string::npos)
      << j;
  // The right profile says nothing.
  const RunResult ok = runOffline(dir, "--input " + log + " --output " + out);
  EXPECT_EQ(ok.err.find("warning"), std::string::npos) << ok.err;
}

namespace {

// A bag of scans of the office world along `truth` (LaserScan on /scan,
// odom -> base_link on /tf, the laser at the base), with scans[i] spoilt by
// `spoil(i, msg)`.
std::string writeOfficeBag(const ScratchDir& dir, const std::vector<Pose2D>& truth,
                           const std::function<void(size_t, sensor_msgs::LaserScan&)>& spoil) {
  const std::string path = dir.file("office.bag");
  rosbag::Bag bag(path, rosbag::bagmode::Write);
  fuzzy_slam::testing::LaserSpec spec;
  spec.beams = 180;
  spec.angle_min = -M_PI / 2;
  spec.increment = M_PI / 180;
  spec.range_max = 81.0;
  Pose2D odom = truth[0];
  for (size_t i = 0; i < truth.size(); ++i) {
    if (i > 0) {
      const Pose2D d = truth[i - 1].between(truth[i]);
      odom = odom.compose(Pose2D(1.03 * d.x, 1.03 * d.y, d.theta));
    }
    const ros::Time t(10.0 + 0.1 * i);
    tf2_msgs::TFMessage tf;
    geometry_msgs::TransformStamped o;
    o.header.stamp = t;
    o.header.frame_id = "odom";
    o.child_frame_id = "base_link";
    o.transform.translation.x = odom.x;
    o.transform.translation.y = odom.y;
    o.transform.rotation.z = std::sin(odom.theta / 2);
    o.transform.rotation.w = std::cos(odom.theta / 2);
    tf.transforms.push_back(o);
    bag.write("/tf", t, tf);
    const Scan s =
        fuzzy_slam::testing::makeScan(fuzzy_slam::testing::officeWorld(), truth[i], spec);
    sensor_msgs::LaserScan m;
    m.header.stamp = t;
    m.header.frame_id = "base_link";
    m.angle_min = static_cast<float>(s.angle_min);
    m.angle_increment = static_cast<float>(s.angle_increment);
    m.angle_max = static_cast<float>(s.angle(s.ranges.size() - 1));
    m.range_min = 0.0f;
    m.range_max = 81.0f;
    m.ranges = s.ranges;
    spoil(i, m);
    bag.write("/scan", t, m);
  }
  return path;
}

}  // namespace

// The documented parameter table is the one --list-params prints: every
// parameter documented with its unit and default, none stale.
TEST(OfflineRunner, ParametersDocMatchesTheCode) {
  ScratchDir dir;
  const std::vector<std::string> want = listedParams(dir);
  ASSERT_GT(want.size(), 20u);
  ASSERT_EQ(want.front(), kParamsHeader);
  const std::vector<std::string> doc = readLines(kParamsDoc);
  ASSERT_FALSE(doc.empty()) << kParamsDoc;
  EXPECT_EQ(paramsTable(doc), want)
      << "regenerate docs/parameters.md with bash scripts/update_parameters_doc.sh";
}

// The documented regeneration command finds a stale table (--check: exit 1,
// file untouched) and rewrites it to --list-params, keeping the text around it.
TEST(OfflineRunner, ParametersDocScriptRewritesAStaleTable) {
  ScratchDir dir;
  const std::vector<std::string> want = listedParams(dir);
  std::vector<std::string> prose;
  const std::vector<std::string> doc = readLines(kParamsDoc);
  ASSERT_GT(paramsTable(doc, &prose).size(), 20u);
  // A stale copy: one default changed, the last row missing, text after it.
  const std::string copy = dir.file("parameters.md");
  {
    std::ofstream out(copy);
    for (const std::string& line : prose) out << line << "\n";
    for (size_t i = 0; i + 1 < want.size(); ++i)
      out << (i == 2 ? "| `sensor/profile` |  | sick_lms | stale |" : want[i]) << "\n";
    out << "\nText after the table.\n";
  }
  const std::string script = "FUZZY_SLAM_OFFLINE='" + offlineBinary() +
                             "' FUZZY_SLAM_PARAMETERS_DOC='" + copy + "' bash '" +
                             FUZZY_SLAM_SOURCE_DIR + "/scripts/update_parameters_doc.sh'";
  const std::vector<std::string> stale = readLines(copy);
  int rc = std::system((script + " --check > /dev/null 2>&1").c_str());
  EXPECT_EQ(WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, 1);
  EXPECT_EQ(readLines(copy), stale);
  rc = std::system((script + " > /dev/null").c_str());
  EXPECT_EQ(WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, 0);
  std::vector<std::string> kept;
  const std::vector<std::string> fixed = readLines(copy);
  EXPECT_EQ(paramsTable(fixed, &kept), want);
  EXPECT_EQ(kept, prose);
  ASSERT_GE(fixed.size(), 2u);
  EXPECT_EQ(fixed.back(), "Text after the table.");
  EXPECT_EQ(fixed[fixed.size() - 2], "");
  rc = std::system((script + " --check > /dev/null").c_str());
  EXPECT_EQ(WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, 0);
}

// The two fuzz finds of ../shared/fuzz-cases: a clear error, exit 1, within
// 2 GB of address space (the rawlog grew to 17 GB; the bag crashed).
TEST(OfflineRunner, FuzzCasesEndInAClearError) {
  const std::string cases = test::fuzzCasesDir();
  ScratchDir dir;
  int found = 0;
  for (const char* name : {"segfault.bag", "runaway-memory.rawlog"}) {
    const std::string input = cases + "/" + name;
    if (!test::fileExists(input)) continue;
    ++found;
    const RunResult r = runOffline(
        dir,
        "--input " + input + " --output " + dir.file("o") + " --sensor sick_lms --max-scans 60",
        "ulimit -v 2000000; timeout 60 ");
    EXPECT_EQ(r.code, 1) << name << ": " << r.err;
    EXPECT_NE(r.err.find("fuzzy_slam_offline: " + input + ":"), std::string::npos) << r.err;
  }
  if (!found) GTEST_SKIP() << cases << " not found";
}

// Issue 18 item 4: ten scans with angle_increment 0 in a bag were mapped
// (intel ended 2.26 m off); now they are rejected scans with the nodelet's
// reasons, not registration failures, and the run keeps its track.
TEST(OfflineRunner, MalformedBagScansAreRejectedNotRegistered) {
  ScratchDir dir;
  const auto truth = truthPath(40);
  const std::string bag = writeOfficeBag(dir, truth, [](size_t i, sensor_msgs::LaserScan& m) {
    if (i >= 20 && i < 30) m.angle_increment = 0.0f;
  });
  const std::string out = dir.file("out");
  const RunResult r = runOffline(dir, "--input " + bag + " --output " + out);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find(bag + ":21: scan rejected: angle_increment is zero"), std::string::npos)
      << r.err;
  const std::string j = readFile(out + "/summary.json");
  EXPECT_NE(j.find("\"scans_rejected\": 10,"), std::string::npos) << j;
  EXPECT_NE(j.find("\"registration_failures\": 0,"), std::string::npos) << j;
  EXPECT_NE(j.find("\"angle_increment is zero\": 10"), std::string::npos) << j;
  const auto traj = io::readTum(out + "/trajectory.tum");
  ASSERT_EQ(traj.size(), 30u);
  std::vector<Pose2D> kept(truth.begin(), truth.begin() + 20);
  kept.insert(kept.end(), truth.begin() + 30, truth.end());
  EXPECT_LT(worstError(traj, kept), 0.05);
}

// --- Issue 18: real logs with faults (skip without the data sets).
namespace {

int runScript(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

// ATE RMSE (m) of `est` against `ref` by bench/score.py; -1 when it fails.
double ate(const ScratchDir& dir, const std::string& est, const std::string& ref,
           const std::string& ref_compose = "") {
  const std::string out = dir.file("score.json");
  const std::string cmd = "/usr/bin/python3 " + std::string(FUZZY_SLAM_SOURCE_DIR) +
                          "/bench/score.py --json '" + est + "' '" + ref + "'" +
                          (ref_compose.empty() ? "" : " --ref-compose " + ref_compose) + " > '" +
                          out + "'";
  if (runScript(cmd) != 0) return -1;
  const std::string j = readFile(out);
  const size_t k = j.find("\"ate_rmse\":");
  return k == std::string::npos ? -1 : std::atof(j.c_str() + k + 11);
}

// A faulty copy of a log by bench/faulty_logs.py ("gap FIRST COUNT", "rotate DEG").
std::string faultyLog(const ScratchDir& dir, const std::string& src, const std::string& name,
                      const std::string& mode, const std::string& args) {
  const std::string dst = dir.file(name);
  EXPECT_EQ(runScript("/usr/bin/python3 " + std::string(FUZZY_SLAM_SOURCE_DIR) +
                      "/bench/faulty_logs.py " + mode + " '" + src + "' '" + dst + "' " + args),
            0);
  return dst;
}

std::string verdictOf(const std::string& summary_json) {
  const std::string j = readFile(summary_json);
  const size_t k = j.find("\"verdict\": \"");
  return k == std::string::npos ? "" : j.substr(k + 12, j.find('"', k + 12) - k - 12);
}

}  // namespace

TEST(OfflineRunner, AGapOfUnreadableScansDoesNotForkTheMap) {
  // Issue 18 item 3: ten unreadable scans (every range 0) at scans 50-59 of
  // intel's first 150 ended 1.02 / 1.06 m (seeds 1 / 2) from the reference,
  // against 0.06 / 0.10 m with nine; the same at 80-88 (nine) with seed 1,
  // 1.33 m. The rejected scans are no failed registrations and the scans
  // after the gap are re-acquired: each run ends near the nine-scan one.
  const std::string data = fuzzy_slam::test::datasetsDir();
  const std::string log = data + "/intel.raw.log.gz", ref = data + "/intel.gt.tum";
  if (!fuzzy_slam::test::fileExists(log) || !fuzzy_slam::test::fileExists(ref))
    GTEST_SKIP() << log << " not found (set FUZZY_SLAM_DATASETS)";
  ScratchDir dir;
  auto run = [&](int first, int count, int seed) {
    const std::string name = "gap" + std::to_string(first) + "_" + std::to_string(count);
    const std::string in = faultyLog(dir, log, name + ".log", "gap",
                                     std::to_string(first) + " " + std::to_string(count));
    const std::string out = dir.file(name + "_seed" + std::to_string(seed));
    const RunResult r = runOffline(dir, "--input '" + in + "' --output '" + out +
                                            "' --max-scans 150 --seed " + std::to_string(seed));
    EXPECT_EQ(r.code, 0) << r.err;
    const std::string j = readFile(out + "/summary.json");
    EXPECT_NE(j.find("\"scans_rejected\": " + std::to_string(count) + ","), std::string::npos) << j;
    EXPECT_EQ(r.err.find("failures in a row"), std::string::npos) << r.err;
    return ate(dir, out + "/trajectory.tum", ref);
  };
  for (int seed : {1, 2}) {
    const double nine = run(50, 9, seed), ten = run(50, 10, seed);
    EXPECT_GT(nine, 0.0);
    EXPECT_LT(ten, 0.25) << "seed " << seed;
    EXPECT_LT(ten, nine + 0.15) << "seed " << seed;
  }
  const double late = run(80, 9, 1);
  EXPECT_GT(late, 0.0);
  EXPECT_LT(late, 0.25);
}

TEST(OfflineRunner, ScanRotatedIntelWarnsAndStaysWithinTheOdometrysError) {
  // Issue 18 item 6: intel with every beam turned by 88 deg (a misread laser
  // geometry) ran with exit 0 and no word. The self-check finds the run
  // failing, says so on stderr and in summary.json, and places scans by the
  // odometry from then on: the trajectory is no further from the reference
  // than the odometry's.
  const std::string data = fuzzy_slam::test::datasetsDir();
  const std::string log = data + "/intel.raw.log.gz", ref = data + "/intel.gt.tum";
  if (!fuzzy_slam::test::fileExists(log) || !fuzzy_slam::test::fileExists(ref))
    GTEST_SKIP() << log << " not found (set FUZZY_SLAM_DATASETS)";
  ScratchDir dir;
  const std::string in = faultyLog(dir, log, "rot88.log", "rotate", "88");
  const std::string out = dir.file("rot88");
  const RunResult r = runOffline(dir, "--input '" + in + "' --output '" + out + "' --seed 1");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: tracking quality failing"), std::string::npos) << r.err;
  EXPECT_EQ(verdictOf(out + "/summary.json"), "failing");
  const std::string j = readFile(out + "/summary.json");
  EXPECT_NE(j.find("\"quality\": {"), std::string::npos) << j;
  EXPECT_EQ(j.find("\"scans_dead_reckoned\": 0,"), std::string::npos) << j;
  const double est = ate(dir, out + "/trajectory.tum", ref);
  const double odom = ate(dir, out + "/odometry.tum", ref);
  EXPECT_GT(est, 0.0);
  EXPECT_GT(odom, 1.0);  // metres: the odometry alone drifts
  EXPECT_LE(est, odom);
}

TEST(OfflineRunner, SharedLogsAreJudgedGoodAndBeatTheirOdometry) {
  // Issue 18: on the shared logs, run as their headers and data need, the
  // self-check's verdict is good and no trajectory is further from its
  // reference than the log's own odometry (bench/run_quality.py has the
  // figures).
  const std::string data = fuzzy_slam::test::datasetsDir();
  const std::string simul =
      "/usr/share/mrpt/datasets/graphslam-engine-demos/action_observations_map/simul.rawlog";
  struct Case {
    std::string name, input, args, ref, ref_compose;
  };
  const std::vector<Case> cases = {
      {"intel", data + "/intel.raw.log.gz", "", data + "/intel.gt.tum", ""},
      {"infinite-corridor", data + "/infinite-corridor.raw.log.gz", "--param sensor/range_max=50.9",
       data + "/infinite-corridor.gt.tum", ""},
      {"belgioioso", data + "/belgioioso.raw.log.gz", "--sensor sick_lms",
       data + "/belgioioso.gt.tum", ""},
      {"freiburg-101", data + "/freiburg-101.raw.log.gz", "--sensor sick_lms",
       data + "/freiburg-101.gt.tum", ""},
      {"orebro", data + "/orebro.raw.log.gz", "--sensor sick_lms", data + "/orebro.gt.tum", ""},
      {"seattle", data + "/seattle.raw.log.gz", "--sensor sick_lms", data + "/seattle.gt.tum", ""},
      {"exp2", data + "/urg04lx-mines-exp2.dat.gz", "--sensor urg04lx", "", ""},
      // The reference holds the robot base; the laser is 0.2 m ahead of it.
      {"simul", simul, "", simul + ".GT.txt", "0.2,0,0"},
  };
  ScratchDir dir;
  size_t ran = 0;
  for (const Case& c : cases) {
    if (!fuzzy_slam::test::fileExists(c.input)) continue;
    ++ran;
    const std::string out = dir.file(c.name);
    const RunResult r =
        runOffline(dir, "--input '" + c.input + "' --output '" + out + "' " + c.args);
    ASSERT_EQ(r.code, 0) << c.name << ": " << r.err;
    EXPECT_EQ(verdictOf(out + "/summary.json"), "good") << c.name << ": " << r.err;
    EXPECT_EQ(r.err.find("warning: tracking quality"), std::string::npos) << c.name << r.err;
    if (c.ref.empty()) continue;
    const double est = ate(dir, out + "/trajectory.tum", c.ref, c.ref_compose);
    const double odom = ate(dir, out + "/odometry.tum", c.ref, c.ref_compose);
    EXPECT_GT(est, 0.0) << c.name;
    EXPECT_LT(est, odom) << c.name;
  }
  if (ran == 0) GTEST_SKIP() << "no shared log found (set FUZZY_SLAM_DATASETS)";
}
