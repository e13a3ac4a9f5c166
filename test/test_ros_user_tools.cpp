// What a ROS user types first: rosrun finds the package's programs without
// complaints (a workspace inside the checkout it links to made rosrun's
// `find -L` print "File system loop detected" on every call), and the
// installed tf tools answer; log_to_rosbag summarizes its warnings.
#include <gtest/gtest.h>
#include <limits.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <sstream>
#include <string>

#include "io_test_support.h"

namespace {

// stdout and stderr of a shell command, and its exit status.
std::pair<std::string, int> run(const std::string& command) {
  FILE* p = popen((command + " 2>&1").c_str(), "r");
  if (!p) return {"", -1};
  std::string out;
  std::array<char, 4096> buf;
  for (size_t n; (n = fread(buf.data(), 1, buf.size(), p)) > 0;) out.append(buf.data(), n);
  const int rc = pclose(p);
  return {out, WIFEXITED(rc) ? WEXITSTATUS(rc) : -1};
}

}  // namespace

TEST(RosUserTools, RosrunFindsTheOfflineRunnerWithoutAFileSystemLoop) {
  const auto [out, rc] = run("timeout 60 rosrun fuzzy_slam fuzzy_slam_offline --help");
  EXPECT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("usage: fuzzy_slam_offline"), std::string::npos) << out;
  EXPECT_EQ(out.find("File system loop"), std::string::npos) << out;
  EXPECT_EQ(out.find("find:"), std::string::npos) << out;
}

TEST(RosUserTools, TfCommandLineToolsAreInstalled) {
  // Without arguments tf_echo prints its usage and exits.
  const auto [echo, echo_rc] = run("timeout 60 rosrun tf tf_echo");
  EXPECT_NE(echo.find("Usage: tf_echo"), std::string::npos) << echo_rc << ": " << echo;
  const auto [which, which_rc] = run("command -v view_frames rosrun");
  EXPECT_EQ(which_rc, 0) << which;
}

TEST(RosUserTools, LogToRosbagThrottlesItsWarnings) {
  // 40 scans, the last 39 at one stamp: 38 skipped scans.
  fuzzy_slam::test::ScratchDir dir;
  std::ostringstream log;
  for (int i = 0; i < 40; ++i) {
    log << "FLASER 180";
    for (int k = 0; k < 180; ++k) log << " 2.5";
    log << " 0 0 0 0 0 0 " << (i == 0 ? 10.0 : 10.5) << " host 10\n";
  }
  const std::string input = dir.write("stalled.log", log.str());
  char self[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", self, sizeof(self) - 1);
  const std::string exe(self, n > 0 ? n : 0);
  const std::string tool = exe.substr(0, exe.rfind('/')) + "/log_to_rosbag";
  const auto [out, rc] = run(tool + " " + input + " " + dir.file("out.bag"));
  EXPECT_EQ(rc, 0) << out;
  size_t shown = 0;
  for (size_t at = 0; (at = out.find(": scan skipped: ", at)) != std::string::npos; ++at) ++shown;
  EXPECT_EQ(shown, 10u) << out;
  EXPECT_NE(out.find(input + ": 38 scans skipped in all"), std::string::npos) << out;
  EXPECT_NE(out.find("wrote 2 scans"), std::string::npos) << out;
}
