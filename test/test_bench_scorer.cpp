// Runs the unit tests of bench/score.py (self-check against itself and a
// rigidly moved copy, known errors), of bench/repeat_log.py and of the
// simulated campus and infinite-corridor (bench/test_sim_campus.py,
// bench/test_sim_corridors.py) inside the gtest suite, and
// the scorer's own --self-check on the intel reference when the data is there.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "io_test_support.h"

namespace {
int run(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}
const std::string kSource = FUZZY_SLAM_SOURCE_DIR;
}  // namespace

TEST(BenchScorer, PythonUnitTests) {
  EXPECT_EQ(run("/usr/bin/python3 " + kSource + "/bench/test_score.py"), 0);
}

TEST(BenchScorer, RepeatLogUnitTests) {
  EXPECT_EQ(run("/usr/bin/python3 " + kSource + "/bench/test_repeat_log.py"), 0);
}

TEST(BenchScorer, SimCampusUnitTests) {
  EXPECT_EQ(run("/usr/bin/python3 " + kSource + "/bench/test_sim_campus.py"), 0);
}

TEST(BenchScorer, SimCorridorsUnitTests) {
  EXPECT_EQ(run("/usr/bin/python3 " + kSource + "/bench/test_sim_corridors.py"), 0);
}

TEST(BenchScorer, SelfCheckOnIntelReference) {
  const std::string ref = fuzzy_slam::test::datasetsDir() + "/intel.gt.tum";
  if (!fuzzy_slam::test::fileExists(ref))
    GTEST_SKIP() << ref << " not found (set FUZZY_SLAM_DATASETS)";
  EXPECT_EQ(run("/usr/bin/python3 " + kSource + "/bench/score.py --self-check " + ref), 0);
}
