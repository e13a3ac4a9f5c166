// fuzzy_slam_offline end to end: a CARMEN log written from a synthetic world
// (known truth) is mapped by the real binary; its outputs are read back.
// Bad input and unwritable outputs give the documented messages and codes.
#include <gtest/gtest.h>
#include <limits.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "fuzzy_slam/io/map_server_files.h"
#include "fuzzy_slam/io/tum_trajectory.h"
#include "io_test_support.h"
#include "synthetic_world.h"

using namespace fuzzy_slam;
using fuzzy_slam::test::ScratchDir;

namespace {

std::string offlineBinary() {
  char buf[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  std::string self(buf, n > 0 ? n : 0);
  return self.substr(0, self.rfind('/')) + "/fuzzy_slam_offline";
}

struct RunResult {
  int code;
  std::string err;
};

RunResult runOffline(const ScratchDir& dir, const std::string& args) {
  const std::string err = dir.file("stderr.txt");
  const int rc = std::system((offlineBinary() + " " + args + " --quiet 2> '" + err + "'").c_str());
  std::ifstream in(err);
  std::stringstream s;
  s << in.rdbuf();
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, s.str()};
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

// A 180-beam SICK-style CARMEN log of the world along `truth`, odometry 3 %
// long in translation.
std::string writeCarmenLog(const ScratchDir& dir, const std::vector<Pose2D>& truth) {
  const auto world = fuzzy_slam::testing::officeWorld();
  fuzzy_slam::testing::LaserSpec spec;
  spec.beams = 180;
  spec.angle_min = -M_PI / 2;
  spec.increment = M_PI / 180;
  spec.range_min = 0.0;
  spec.range_max = 81.0;
  std::ostringstream log;
  log << "PARAM robot_frontlaser_offset 0.0 nohost 0\n";
  Pose2D odom = truth[0];
  for (size_t i = 0; i < truth.size(); ++i) {
    if (i > 0) {
      Pose2D d = truth[i - 1].between(truth[i]);
      odom = odom.compose(Pose2D(1.03 * d.x, 1.03 * d.y, d.theta));
    }
    const Scan s = fuzzy_slam::testing::makeScan(world, truth[i], spec, 0.0);
    const double t = 10.0 + 0.1 * i;
    log << "FLASER 180";
    for (float r : s.ranges) log << " " << (r > 0 ? r : 81.83f);
    log << " " << odom.x << " " << odom.y << " " << odom.theta << " " << odom.x << " " << odom.y
        << " " << odom.theta << " " << t << " host " << t << "\n";
  }
  return dir.write("synthetic.log", log.str());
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

  std::ifstream js(out + "/summary.json");
  std::stringstream j;
  j << js.rdbuf();
  EXPECT_NE(j.str().find("\"scans_read\": 60,"), std::string::npos) << j.str();
  EXPECT_NE(j.str().find("\"sensor_profile\": \"sick_lms\""), std::string::npos) << j.str();
  EXPECT_NE(j.str().find("\"motion_model\": \"odometry\""), std::string::npos) << j.str();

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
  const auto truth = truthPath(5);
  std::string text;
  {
    std::ifstream in(writeCarmenLog(dir, truth));
    std::stringstream s;
    s << in.rdbuf();
    text = s.str();
  }
  // Break line 4 (the third FLASER): cut it in half.
  std::vector<std::string> lines;
  std::istringstream is(text);
  for (std::string l; std::getline(is, l);) lines.push_back(l);
  lines[3] = lines[3].substr(0, lines[3].size() / 2);
  std::string broken;
  for (const auto& l : lines) broken += l + "\n";
  const std::string log = dir.write("broken.log", broken);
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
  const auto truth = truthPath(12);
  std::string text;
  {
    std::ifstream in(writeCarmenLog(dir, truth));
    std::stringstream s;
    s << in.rdbuf();
    text = s.str();
  }
  std::vector<std::string> lines;
  std::istringstream is(text);
  for (std::string l; std::getline(is, l);) lines.push_back(l);
  // Line 8 (scan 6) goes back in time; line 10 (scan 8) has no valid reading.
  lines[7].replace(lines[7].find(" 10.6 host"), 10, " 10.2 host");
  std::string no_returns = "FLASER 180";
  for (int k = 0; k < 180; ++k) no_returns += " 81.83";
  lines[9] = no_returns + " 0 0 0 0 0 0 10.85 host 10.85";
  std::string edited;
  for (const auto& l : lines) edited += l + "\n";
  const std::string log = dir.write("bad_scans.log", edited);
  const std::string out = dir.file("o");
  const RunResult r = runOffline(dir, "--input " + log + " --output " + out);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find(log + ":8: scan rejected"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(log + ":10: scan rejected"), std::string::npos) << r.err;
  std::ifstream js(out + "/summary.json");
  std::stringstream j;
  j << js.rdbuf();
  EXPECT_NE(j.str().find("\"scans_read\": 12,"), std::string::npos) << j.str();
  EXPECT_NE(j.str().find("\"scans_rejected\": 2,"), std::string::npos) << j.str();
  EXPECT_NE(j.str().find("\"scans_used\": 10,"), std::string::npos) << j.str();
  EXPECT_EQ(io::readTum(out + "/trajectory.tum").size(), 10u);
}

// The README's parameter table is the one --list-params prints: every
// parameter documented with its unit and default, none stale.
TEST(OfflineRunner, ReadmeParameterTableMatchesTheCode) {
  ScratchDir dir;
  const std::string out = dir.file("params.md");
  ASSERT_EQ(std::system((offlineBinary() + " --list-params > '" + out + "'").c_str()), 0);
  std::ifstream printed(out), readme(std::string(FUZZY_SLAM_SOURCE_DIR) + "/README.md");
  ASSERT_TRUE(readme.good());
  std::vector<std::string> want, have;
  for (std::string line; std::getline(printed, line);) want.push_back(line);
  bool in_table = false;
  for (std::string line; std::getline(readme, line);) {
    if (line == "| parameter | unit | default | description |") in_table = true;
    if (in_table && line.rfind("|", 0) != 0) break;
    if (in_table) have.push_back(line);
  }
  ASSERT_GT(want.size(), 20u);
  EXPECT_EQ(have, want) << "regenerate the README table with fuzzy_slam_offline --list-params";
}

// --- Issue 18: real logs with faults (skip without the data sets).
namespace {

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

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
