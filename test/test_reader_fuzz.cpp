// Readers against hostile files: seeded mutations (truncation, bit flips,
// byte insertions and deletions, huge and negative numbers, NaN, missing
// fields) of real CARMEN, URG .dat, MRPT rawlog and rosbag inputs. Each
// mutated file is read in a child process with an address-space limit and an
// alarm; it must end in a successful read or in an error naming the file and
// the line, entry, message or byte offset, never in a signal, an allocation
// failure or the alarm. The two fuzz finds of ../shared/fuzz-cases and
// synthetic copies of them are regression cases.
//
// FUZZY_SLAM_FUZZ_SEED and FUZZY_SLAM_FUZZ_SCALE (a factor on the number of
// mutations) widen a run by hand.
#include <gtest/gtest.h>
#include <mrpt/io/CFileGZOutputStream.h>
#include <mrpt/io/CFileOutputStream.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/obs/CObservationOdometry.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/serialization/CArchive.h>
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <sensor_msgs/LaserScan.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <tf2_msgs/TFMessage.h>
#include <unistd.h>
#include <zlib.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <random>
#include <regex>
#include <sstream>

#include "fuzzy_slam/io/log_reader.h"
#include "io_test_support.h"

using namespace fuzzy_slam;
using fuzzy_slam::test::ScratchDir;

namespace {

const std::string kSimulRawlog =
    "/usr/share/mrpt/datasets/graphslam-engine-demos/action_observations_map/simul.rawlog";
const std::string kFuzzCases = test::fuzzCasesDir();

uint32_t fuzzSeed() {
  const char* s = std::getenv("FUZZY_SLAM_FUZZ_SEED");
  return s ? static_cast<uint32_t>(std::strtoul(s, nullptr, 10)) : 18u;
}

int scaled(int n) {
  const char* s = std::getenv("FUZZY_SLAM_FUZZ_SCALE");
  return s ? std::max(1, static_cast<int>(n * std::atof(s))) : n;
}

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void writeFile(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

// The first `max_bytes` (decompressed) of a gzip or plain file, cut after the
// last whole line when `lines` is set.
std::string headOf(const std::string& path, size_t max_bytes, bool lines) {
  gzFile f = gzopen(path.c_str(), "rb");
  if (!f) return "";
  std::string buf(max_bytes, '\0');
  const int n = gzread(f, &buf[0], static_cast<unsigned>(max_bytes));
  gzclose(f);
  buf.resize(n > 0 ? n : 0);
  if (lines && buf.size() == max_bytes) buf.resize(buf.rfind('\n') + 1);
  return buf;
}

// What a read in the child ended with.
struct Outcome {
  enum { Read, Error, Crashed } kind = Read;
  std::string text;  // the error message, or how the child died
};

// Reads every record of `path` in a child process: at most 1 GB more address
// space than the test has and 20 s, so a runaway allocation or a hang fails
// the case instead of the machine.
Outcome readInChild(const std::string& path, const std::string& format) {
  int fds[2];
  if (pipe(fds) != 0) return {Outcome::Crashed, "pipe failed"};
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    rlimit as;
    getrlimit(RLIMIT_AS, &as);
    std::ifstream statm("/proc/self/statm");
    uint64_t pages = 0;
    statm >> pages;
    as.rlim_cur = pages * sysconf(_SC_PAGESIZE) + (1ull << 30);
    setrlimit(RLIMIT_AS, &as);
    alarm(20);
    std::string result = "R";
    try {
      io::LogReaderOptions o;
      o.format = format;
      auto reader = io::openLog(path, o);
      io::LogRecord r;
      while (reader->next(r)) {
      }
    } catch (const std::exception& e) {
      result = std::string("E") + e.what();
    }
    if (write(fds[1], result.data(), result.size()) < 0) _exit(3);
    _exit(0);
  }
  close(fds[1]);
  std::string text;
  char buf[4096];
  for (ssize_t n; (n = read(fds[0], buf, sizeof(buf))) > 0;) text.append(buf, n);
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (WIFSIGNALED(status))
    return {Outcome::Crashed, std::string("killed by signal ") + strsignal(WTERMSIG(status))};
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || text.empty())
    return {Outcome::Crashed, "exited " + std::to_string(WEXITSTATUS(status))};
  if (text[0] == 'R') return {Outcome::Read, ""};
  return {Outcome::Error, text.substr(1)};
}

// An error must name the file and where in it: "file:12:", "file:entry 3:",
// "file:message 7 of /scan:" or a byte offset of a bag. A bag without a scan
// topic is wrong as a whole.
bool namesFileAndPlace(const std::string& error, const std::string& path) {
  if (error.rfind(path + ":", 0) != 0) return false;
  static const std::regex place(
      R"(^:(\d+|entry \d+|message \d+ of \S+):|(offset|byte) \d+|^: no sensor_msgs/LaserScan topic)");
  return std::regex_search(error.substr(path.size()), place);
}

// Mutations of text logs: whole-token edits keep most lines parseable, so
// the reader's number and count checks are what gets exercised.
const char* kHostileTokens[] = {"nan",
                                "-nan",
                                "inf",
                                "-inf",
                                "1e308",
                                "-1",
                                "-2147483649",
                                "0",
                                "4294967296",
                                "99999999999999",
                                "1e-320",
                                "0x10",
                                "",
                                "18446744073709551616"};

std::string mutateText(const std::string& in, std::mt19937& rng, std::string& what) {
  std::string s = in;
  auto pick = [&](size_t n) { return std::uniform_int_distribution<size_t>(0, n - 1)(rng); };
  // A token start: a non-space after a space.
  auto tokenAt = [&](size_t& begin, size_t& end) {
    begin = pick(s.size());
    while (begin > 0 && !std::isspace(static_cast<unsigned char>(s[begin - 1]))) --begin;
    end = begin;
    while (end < s.size() && !std::isspace(static_cast<unsigned char>(s[end]))) ++end;
  };
  size_t b, e;
  switch (pick(7)) {
    case 0:
      what = "truncate";
      s.resize(pick(s.size()));
      break;
    case 1: {
      what = "bit flips";
      for (size_t k = 0, n = 1 + pick(8); k < n; ++k) s[pick(s.size())] ^= 1 << pick(8);
      break;
    }
    case 2:
      what = "insert bytes";
      for (size_t k = 0, n = 1 + pick(16); k < n; ++k)
        s.insert(s.begin() + pick(s.size()), static_cast<char>(pick(256)));
      break;
    case 3:
      what = "delete bytes";
      s.erase(pick(s.size()), 1 + pick(64));
      break;
    case 4:
      for (size_t k = 0, n = 1 + pick(3); k < n; ++k) {
        tokenAt(b, e);
        const char* t = kHostileTokens[pick(sizeof(kHostileTokens) / sizeof(*kHostileTokens))];
        what = std::string("token -> '") + t + "'";
        s.replace(b, e - b, t);
      }
      break;
    case 5:
      what = "drop token";
      tokenAt(b, e);
      s.erase(b, std::min(e + 1, s.size()) - b);
      break;
    default: {
      what = "drop line";
      const size_t at = s.rfind('\n', pick(s.size()));
      const size_t from = at == std::string::npos ? 0 : at + 1;
      const size_t to = s.find('\n', from);
      s.erase(from, to == std::string::npos ? std::string::npos : to - from + 1);
      break;
    }
  }
  return s;
}

// Mutations of binary inputs: lengths and counts are 4-byte little-endian
// fields, so huge, negative and NaN words go there.
std::string mutateBinary(const std::string& in, std::mt19937& rng, std::string& what) {
  std::string s = in;
  auto pick = [&](size_t n) { return std::uniform_int_distribution<size_t>(0, n - 1)(rng); };
  const uint32_t words[] = {0xffffffffu,           0x7fffffffu, 0x80000000u,
                            0x00040000u,           0x10000000u, 0x7fc00000u /* NaN */,
                            0x7f800000u /* inf */, 0xfffffffeu, 0u};
  switch (pick(6)) {
    case 0:
      what = "truncate";
      s.resize(pick(s.size()));
      break;
    case 1:
      what = "bit flips";
      for (size_t k = 0, n = 1 + pick(8); k < n; ++k) s[pick(s.size())] ^= 1 << pick(8);
      break;
    case 2:
      what = "insert bytes";
      for (size_t k = 0, n = 1 + pick(8); k < n; ++k)
        s.insert(s.begin() + pick(s.size()), static_cast<char>(pick(256)));
      break;
    case 3:
      what = "delete bytes";
      s.erase(pick(s.size()), 1 + pick(16));
      break;
    case 4: {
      what = "insert \"-1\"";
      s.insert(pick(s.size()), "-1");
      break;
    }
    default: {
      const uint32_t w = words[pick(sizeof(words) / sizeof(*words))];
      const size_t at = pick(s.size() > 4 ? s.size() - 4 : 1);
      std::ostringstream o;
      o << "word 0x" << std::hex << w << " at " << std::dec << at;
      what = o.str();
      if (s.size() >= at + 4) std::memcpy(&s[at], &w, 4);
      break;
    }
  }
  return s;
}

struct FuzzStats {
  int reads = 0, errors = 0;
};

// Mutates `original` `cases` times and checks every outcome; the failures
// are reported with the mutation, so a find can be reproduced.
FuzzStats fuzz(const std::string& name, const std::string& original, const std::string& format,
               const std::string& extension, bool binary, int cases, uint32_t seed) {
  ScratchDir dir;
  std::mt19937 rng(seed);
  FuzzStats stats;
  int failures = 0;
  for (int i = 0; i < cases && failures < 10; ++i) {
    std::string what;
    const std::string bytes =
        binary ? mutateBinary(original, rng, what) : mutateText(original, rng, what);
    const std::string path = dir.file(name + "_" + std::to_string(i) + extension);
    writeFile(path, bytes);
    const Outcome o = readInChild(path, format);
    const std::string id =
        name + " case " + std::to_string(i) + " (seed " + std::to_string(seed) + ", " + what + ")";
    if (o.kind == Outcome::Crashed) {
      ADD_FAILURE() << id << ": " << o.text;
      ++failures;
      writeFile(dir.path() + "/../fuzzy_slam_fuzz_" + name + "_" + std::to_string(i) + extension,
                bytes);  // kept for a look
    } else if (o.kind == Outcome::Error) {
      ++stats.errors;
      if (!namesFileAndPlace(o.text, path)) {
        ADD_FAILURE() << id << ": the error does not name the file and place: " << o.text;
        ++failures;
      }
    } else {
      ++stats.reads;
    }
    std::remove(path.c_str());
  }
  return stats;
}

// A small bag as log_to_rosbag writes it (scans, /tf odometry, the laser
// mount on /tf_static), plus an odometry topic.
std::string writeBag(const std::string& path, rosbag::CompressionType compression, int scans) {
  rosbag::Bag bag;
  bag.open(path, rosbag::bagmode::Write);
  bag.setCompression(compression);
  bag.setChunkThreshold(4096);  // several chunks
  for (int i = 0; i < scans; ++i) {
    ros::Time t(100.0 + 0.1 * i);
    if (i == 0) {
      tf2_msgs::TFMessage mount;
      geometry_msgs::TransformStamped m;
      m.header.stamp = t;
      m.header.frame_id = "base_link";
      m.child_frame_id = "laser";
      m.transform.translation.x = 0.1;
      m.transform.rotation.w = 1.0;
      mount.transforms.push_back(m);
      bag.write("/tf_static", t, mount);
    }
    tf2_msgs::TFMessage tf;
    geometry_msgs::TransformStamped o;
    o.header.stamp = t;
    o.header.frame_id = "odom";
    o.child_frame_id = "base_link";
    o.transform.translation.x = 0.05 * i;
    o.transform.rotation.w = 1.0;
    tf.transforms.push_back(o);
    bag.write("/tf", t, tf);
    nav_msgs::Odometry odom;
    odom.header.stamp = t;
    odom.header.frame_id = "odom";
    odom.pose.pose.position.x = 0.05 * i;
    odom.pose.pose.orientation.w = 1.0;
    bag.write("/odom", t, odom);
    sensor_msgs::LaserScan s;
    s.header.stamp = t;
    s.header.frame_id = "laser";
    s.angle_min = -M_PI / 2;
    s.angle_increment = M_PI / 180;
    s.angle_max = s.angle_min + 180 * s.angle_increment;
    s.range_min = 0.02f;
    s.range_max = 30.0f;
    for (int k = 0; k < 181; ++k) s.ranges.push_back(2.0f + 0.01f * k + 0.1f * i);
    bag.write("/scan", t, s);
  }
  bag.close();
  return readFile(path);
}

// A rawlog of both layouts' objects as MRPT 2.5 writes them: action
// collections with odometry increments, sensory frames with scans, then
// odometry observations and scans on their own.
std::string writeRawlog(const std::string& path, int entries) {
  {
    mrpt::io::CFileOutputStream f(path);
    auto ar = mrpt::serialization::archiveFrom(f);
    for (int i = 0; i < entries; ++i) {
      auto scan = mrpt::obs::CObservation2DRangeScan::Create();
      scan->timestamp = mrpt::Clock::fromDouble(50.0 + i);
      scan->aperture = M_PI;
      scan->maxRange = 30.0f;
      scan->sensorPose = mrpt::poses::CPose3D(0.1, 0.0, 0.3, 0.0, 0.0, 0.0);
      scan->resizeScan(61);
      for (size_t k = 0; k < 61; ++k) scan->setScanRange(k, 1.0f + 0.05f * k);
      for (size_t k = 0; k < 61; ++k) scan->setScanRangeValidity(k, k % 7 != 0);
      if (i < entries / 2) {
        mrpt::obs::CActionRobotMovement2D move;
        move.computeFromOdometry(mrpt::poses::CPose2D(0.1, 0.0, 0.02),
                                 mrpt::obs::CActionRobotMovement2D::TMotionModelOptions());
        mrpt::obs::CActionCollection actions;
        actions.insert(move);
        ar << actions;
        mrpt::obs::CSensoryFrame frame;
        frame.insert(scan);
        ar << frame;
      } else {
        auto odo = mrpt::obs::CObservationOdometry::Create();
        odo->timestamp = mrpt::Clock::fromDouble(49.9 + i);
        odo->odometry = mrpt::poses::CPose2D(0.1 * i, 0.0, 0.01 * i);
        ar << *odo;
        ar << *scan;
      }
    }
  }
  return readFile(path);
}

}  // namespace

TEST(ReaderFuzz, CarmenLogs) {
  const std::string ds = test::datasetsDir();
  std::vector<std::pair<std::string, std::string>> inputs;
  for (const char* log : {"intel.raw.log.gz", "freiburg-101.raw.log.gz"}) {
    // intel's first 200 lines (100 scans), freiburg's first 300 (PARAM lines, 65 scans).
    std::string text = headOf(ds + "/" + log, 1 << 20, true);
    size_t end = 0;
    for (int l = 0; l < (log[0] == 'i' ? 200 : 300) && end != std::string::npos; ++l)
      end = text.find('\n', end + 1);
    if (!text.empty())
      inputs.push_back({log, text.substr(0, end == std::string::npos ? end : end + 1)});
  }
  // ROBOTLASER1 and PARAM lines, which the logs above lack, written here.
  std::ostringstream robot;
  robot << "PARAM laser_front_laser_fov 180 nohost 0\nPARAM laser_front_laser_resolution 1 x 0\n";
  for (int i = 0; i < 40; ++i) {
    robot << "ROBOTLASER1 0 -1.5708 3.14159 0.0174533 30 0.01 0 181";
    for (int k = 0; k < 181; ++k) robot << " " << 1.0 + 0.01 * k;
    robot << " 0 " << 0.1 * i << " 0 0 " << 0.1 * i << " 0 0 0 0 0 0 0 " << 10.0 + 0.1 * i
          << " host " << 10.0 + 0.1 * i << "\n";
  }
  inputs.push_back({"robotlaser", robot.str()});
  for (size_t i = 0; i < inputs.size(); ++i) {
    const FuzzStats st = fuzz("carmen_" + std::to_string(i), inputs[i].second, "carmen", ".log",
                              false, scaled(400), fuzzSeed() + i);
    EXPECT_GT(st.reads, 0) << inputs[i].first;  // not every mutation breaks a log
    EXPECT_GT(st.errors, 0) << inputs[i].first;
  }
}

TEST(ReaderFuzz, UrgDatLog) {
  // exp2's first 20 lines (scans).
  std::string text = headOf(test::datasetsDir() + "/urg04lx-mines-exp2.dat.gz", 1 << 20, true);
  size_t end = 0;
  for (int l = 0; l < 20 && end != std::string::npos; ++l) end = text.find('\n', end + 1);
  if (end != std::string::npos) text.resize(end + 1);
  if (text.empty()) {
    // The layout of exp2 (datasets README), synthetic.
    std::ostringstream o;
    for (int i = 0; i < 20; ++i) {
      o << 1000000 + 100000 * i << " 0 " << 10 * i << " " << 12 * i;
      for (int k = 4; k < 24; ++k) o << " 0";
      for (int k = 0; k < 682; ++k) o << " " << 1000 + k;
      o << " 0\n";
    }
    text = o.str();
  }
  const FuzzStats st = fuzz("urg", text, "urg_dat", ".dat", false, scaled(400), fuzzSeed());
  EXPECT_GT(st.reads, 0);
  EXPECT_GT(st.errors, 0);
}

TEST(ReaderFuzz, Rawlogs) {
  ScratchDir dir;
  std::vector<std::string> inputs = {writeRawlog(dir.file("written.rawlog"), 16)};
  // simul.rawlog's first entries (about 60 of its 3466 objects), uncompressed.
  if (test::fileExists(kSimulRawlog)) inputs.push_back(headOf(kSimulRawlog, 48 * 1024, false));
  for (size_t i = 0; i < inputs.size(); ++i) {
    const FuzzStats st = fuzz("rawlog_" + std::to_string(i), inputs[i], "rawlog", ".rawlog", true,
                              scaled(300), fuzzSeed() + 10 + i);
    EXPECT_GT(st.reads + st.errors, 0);
    EXPECT_GT(st.errors, 0);
  }
}

TEST(ReaderFuzz, Rosbags) {
  ScratchDir dir;
  const std::pair<rosbag::CompressionType, const char*> kinds[] = {
      {rosbag::compression::Uncompressed, "none"},
      {rosbag::compression::BZ2, "bz2"},
      {rosbag::compression::LZ4, "lz4"}};
  for (const auto& [compression, name] : kinds) {
    const std::string bag = writeBag(dir.file(std::string(name) + ".bag"), compression, 12);
    // The unmutated bag reads back whole.
    ASSERT_EQ(readInChild(dir.file(std::string(name) + ".bag"), "rosbag").kind, Outcome::Read)
        << name;
    const FuzzStats st =
        fuzz(std::string("bag_") + name, bag, "rosbag", ".bag", true,
             scaled(compression == rosbag::compression::Uncompressed ? 400 : 150), fuzzSeed() + 20);
    EXPECT_GT(st.errors, 0) << name;
  }
}

// ../shared/fuzz-cases/segfault.bag and a synthetic equal: a file header
// field whose length runs past its header.
TEST(ReaderFuzz, BagHeaderFieldPastItsHeader) {
  ScratchDir dir;
  std::string bag = writeBag(dir.file("ok.bag"), rosbag::compression::Uncompressed, 3);
  const size_t field = bag.find("index_pos=");
  ASSERT_NE(field, std::string::npos);
  const uint32_t len = 0x00040000;
  std::memcpy(&bag[field - 4], &len, 4);
  std::vector<std::string> paths = {dir.file("field.bag")};
  writeFile(paths[0], bag);
  if (test::fileExists(kFuzzCases + "/segfault.bag")) paths.push_back(kFuzzCases + "/segfault.bag");
  for (const std::string& p : paths) {
    const Outcome o = readInChild(p, "auto");
    ASSERT_EQ(o.kind, Outcome::Error) << p << ": " << o.text;
    EXPECT_NE(o.text.find(p + ": corrupt bag: file header record at offset 13"), std::string::npos)
        << o.text;
  }
}

// A cut bag says so, with the offset, instead of "wanted 4 bytes, read 0".
TEST(ReaderFuzz, TruncatedBagSaysWhere) {
  ScratchDir dir;
  const std::string bag = writeBag(dir.file("ok.bag"), rosbag::compression::Uncompressed, 12);
  for (size_t cut : {bag.size() - 3, bag.size() / 2, size_t(30), size_t(8)}) {
    const std::string p = dir.file("cut_" + std::to_string(cut) + ".bag");
    writeFile(p, bag.substr(0, cut));
    const Outcome o = readInChild(p, "auto");
    ASSERT_EQ(o.kind, Outcome::Error) << p;
    EXPECT_NE(o.text.find(p + ": truncated bag: "), std::string::npos) << o.text;
    EXPECT_TRUE(namesFileAndPlace(o.text, p) || cut < 13) << o.text;
  }
}

// ../shared/fuzz-cases/runaway-memory.rawlog and a synthetic equal: an action
// collection declaring 4149750989 actions.
TEST(ReaderFuzz, RawlogCountBeyondTheFile) {
  ScratchDir dir;
  std::string raw = writeRawlog(dir.file("ok.rawlog"), 4);
  const size_t name = raw.find("CActionCollection");
  ASSERT_NE(name, std::string::npos);
  const uint32_t count = 4149750989u;
  std::memcpy(&raw[name + std::strlen("CActionCollection") + 1], &count, 4);  // after the version
  std::vector<std::string> paths = {dir.file("count.rawlog")};
  writeFile(paths[0], raw);
  if (test::fileExists(kFuzzCases + "/runaway-memory.rawlog"))
    paths.push_back(kFuzzCases + "/runaway-memory.rawlog");
  for (const std::string& p : paths) {
    const Outcome o = readInChild(p, "auto");
    ASSERT_EQ(o.kind, Outcome::Error) << p << ": " << o.text;
    EXPECT_NE(o.text.find("actions: count 4149750989"), std::string::npos) << o.text;
    EXPECT_TRUE(namesFileAndPlace(o.text, p)) << o.text;
  }
}

// A scan declaring more beams than the file holds, and a Thrun motion model
// declaring two billion particles (MRPT would draw them while decoding).
TEST(ReaderFuzz, RawlogScanAndParticleCounts) {
  ScratchDir dir;
  const std::string raw = writeRawlog(dir.file("ok.rawlog"), 4);
  std::string beams = raw;
  const size_t scan = beams.find("CPose3D");  // the beam count follows the sensor pose
  ASSERT_NE(scan, std::string::npos);
  const size_t after_pose = scan + std::strlen("CPose3D") + 1 + 12 * 8;  // its end flag
  const uint32_t n = 500000000u;
  std::memcpy(&beams[after_pose + 1], &n, 4);
  writeFile(dir.file("beams.rawlog"), beams);
  Outcome o = readInChild(dir.file("beams.rawlog"), "rawlog");
  ASSERT_EQ(o.kind, Outcome::Error) << o.text;
  EXPECT_NE(o.text.find(":entry 2: "), std::string::npos) << o.text;

  std::string thrun = raw;
  const size_t move = thrun.find("CActionRobotMovement2D");
  ASSERT_NE(move, std::string::npos);
  // version, method, CPose2D (1 + 20 name + 1 version + 24 + 1 end), model, 6 floats
  const size_t model = move + std::strlen("CActionRobotMovement2D") + 1 + 4 + 47;
  const int32_t thrun_model = 1, particles = 2000000000;
  std::memcpy(&thrun[model], &thrun_model, 4);
  std::memcpy(&thrun[model + 4 + 24], &particles, 4);
  writeFile(dir.file("thrun.rawlog"), thrun);
  o = readInChild(dir.file("thrun.rawlog"), "rawlog");
  ASSERT_EQ(o.kind, Outcome::Error) << o.text;
  EXPECT_NE(o.text.find("2000000000 particles"), std::string::npos) << o.text;
}
