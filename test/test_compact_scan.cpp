// The kept scans (CompactScan): every reading comes back with its kind, the
// packed codes (PackedRangeCodes) give every 16-bit code back, and a smooth
// scan takes less than a byte a beam.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <random>
#include <vector>

#include "fuzzy_slam/compact_scan.h"
#include "fuzzy_slam/packed_range_codes.h"
#include "synthetic_world.h"

using namespace fuzzy_slam;
using namespace fuzzy_slam::testing;

namespace {
// Ranges in whole millimetres, as the logs record them.
enum class Kind { Hit, NoReturn, Invalid };
Kind kindOf(const Scan& s, size_t k) {
  return s.isValid(k) ? Kind::Hit : s.isMaxRange(k) ? Kind::NoReturn : Kind::Invalid;
}

void expectRoundTrip(const std::vector<uint16_t>& codes) {
  const PackedRangeCodes packed(codes);
  ASSERT_EQ(packed.size(), codes.size());
  const std::vector<uint16_t> back = packed.codes();
  ASSERT_EQ(back.size(), codes.size());
  for (size_t k = 0; k < codes.size(); ++k) ASSERT_EQ(back[k], codes[k]) << "code " << k;
}
}  // namespace

TEST(PackedRangeCodes, GivesEveryCodeBack) {
  // Every code, rising, falling and shuffled: steps of one, big jumps, the
  // no-return and invalid codes among them.
  std::vector<uint16_t> all(65536);
  std::iota(all.begin(), all.end(), 0);
  expectRoundTrip(all);
  std::reverse(all.begin(), all.end());
  expectRoundTrip(all);
  std::shuffle(all.begin(), all.end(), std::mt19937(3));
  expectRoundTrip(all);
  // Steps at the edges of each symbol's reach, with and without a common
  // divisor, around no-returns and invalid readings (they do not move the
  // previous hit).
  const uint16_t nr = PackedRangeCodes::kNoReturn, inv = PackedRangeCodes::kInvalid;
  for (int unit : {1, 10, 7, 2}) {
    std::vector<uint16_t> codes;
    int v = 3000;
    for (int step : {0, 6, -6, 7, -7, 127, -127, 128, -128, 129, -129, 2000, -4000, 1, -1}) {
      v += step;
      codes.push_back(static_cast<uint16_t>(v * unit));
      codes.push_back(nr);
      codes.push_back(static_cast<uint16_t>(v * unit));
      codes.push_back(inv);
    }
    codes.push_back(1 * unit);
    codes.push_back(static_cast<uint16_t>(65534 / unit * unit));
    codes.push_back(1 * unit);
    expectRoundTrip(codes);
  }
  expectRoundTrip({});
  expectRoundTrip({nr, nr, inv});
  expectRoundTrip({65534});  // one hit: its own divisor
  expectRoundTrip({inv, 65534, 1, nr, 65534});
}

TEST(PackedRangeCodes, NeighbouringBeamsTakeHalfAByte) {
  // A wall seen by a fan: steps of a few units take one symbol each, whether
  // in millimetres or in centimetres (the divisor).
  std::vector<uint16_t> mm, cm;
  for (int k = 0; k < 400; ++k) {
    mm.push_back(static_cast<uint16_t>(2000 + 3 * k));
    cm.push_back(static_cast<uint16_t>(10 * (200 + (k % 5))));
  }
  EXPECT_EQ(PackedRangeCodes(mm).heapBytes(), 200 + 2u);  // the first, a jump from 0: 5 symbols
  EXPECT_EQ(PackedRangeCodes(cm).heapBytes(), 200 + 2u);
}

TEST(CompactScan, KeepsEveryReadingAndItsKind) {
  Scan s;
  s.angle_min = -1.2, s.angle_increment = 0.01, s.range_min = 0.02, s.range_max = 4.095;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  s.ranges = {1.234f, 2.43f, 0.f, nan, inf, 4.095f, 4.0949f, 0.01f, 0.02f, 3.0001f};
  const CompactScan c(s, Pose2D(1, 2, 0.3));
  Scan d;
  c.decode(d);
  EXPECT_EQ(d.angle_min, s.angle_min);
  EXPECT_EQ(d.angle_increment, s.angle_increment);
  EXPECT_EQ(d.range_min, s.range_min);
  EXPECT_EQ(d.range_max, s.range_max);
  EXPECT_DOUBLE_EQ(c.laserPose().theta, 0.3);
  ASSERT_EQ(d.ranges.size(), s.ranges.size());
  for (size_t k = 0; k < s.ranges.size(); ++k) {
    ASSERT_EQ(kindOf(d, k), kindOf(s, k)) << "reading " << k << " = " << s.ranges[k];
    // Within a step (1 mm): a reading that rounds onto range_max steps back.
    if (kindOf(s, k) == Kind::Hit) {
      EXPECT_NEAR(d.ranges[k], s.ranges[k], 0.001) << k;
    }
  }
  // Whole millimetres come back as the same floats; a reading rounded onto
  // range_max stays a hit.
  EXPECT_EQ(d.ranges[0], 1.234f);
  EXPECT_EQ(d.ranges[1], 2.43f);
  EXPECT_EQ(d.ranges[8], 0.02f);
  EXPECT_LT(d.ranges[6], 4.095f);
  // Beyond 65 m of rated range the steps are 2 mm: centimetres still exact.
  s.range_max = 80.0;
  s.ranges = {2.43f, 71.25f, 12.345f, 81.91f};
  CompactScan(s, Pose2D()).decode(d);
  EXPECT_EQ(d.ranges[0], 2.43f);
  EXPECT_EQ(d.ranges[1], 71.25f);
  EXPECT_NEAR(d.ranges[2], 12.345f, 0.001);
  EXPECT_EQ(kindOf(d, 3), Kind::NoReturn);
}

TEST(CompactScan, ASmoothScanTakesUnder2BytesABeamAndComesBackFromItsStoredCodes) {
  // The office seen by a URG-04LX (0.35 deg apart) in whole millimetres:
  // every reading back to the bit, in under 1.5 bytes a beam (2 as plain
  // 16-bit codes), with the sensor's noise under 2; in centimetres (the
  // divisor) under a byte.
  const World w = officeWorld();
  const Pose2D at(0.3, -0.2, 0.4);
  const Scan noisy = inMillimetres(makeScan(w, at, LaserSpec(), 0.01, 7));
  const size_t beams = noisy.ranges.size();
  EXPECT_LT(CompactScan(noisy, Pose2D()).memoryBytes(), sizeof(CompactScan) + 2 * beams);
  Scan cm = makeScan(w, at);
  for (float& r : cm.ranges) r = static_cast<float>(std::round(r * 100.0) / 100.0);
  EXPECT_LT(CompactScan(cm, Pose2D()).memoryBytes(), sizeof(CompactScan) + beams);
  const Scan s = inMillimetres(makeScan(w, at));
  const CompactScan c(s, Pose2D(1, 2, 0.3));
  ASSERT_TRUE(c.exact());
  EXPECT_LT(c.memoryBytes(), sizeof(CompactScan) + 3 * beams / 2);
  Scan d;
  c.decode(d);
  ASSERT_EQ(d.ranges.size(), s.ranges.size());
  size_t hits = 0;
  for (size_t k = 0; k < s.ranges.size(); ++k) {
    ASSERT_EQ(kindOf(d, k), kindOf(s, k)) << k;
    if (kindOf(s, k) != Kind::Hit) continue;
    ++hits;
    ASSERT_EQ(d.ranges[k], s.ranges[k]) << k;
  }
  EXPECT_GT(hits, s.ranges.size() / 2);
  // What a state file keeps (16-bit codes) makes the same scan again.
  const CompactScan::Stored st = c.stored();
  ASSERT_EQ(st.ranges.size(), s.ranges.size());
  EXPECT_EQ(CompactScan(st).stored().ranges, st.ranges);
  Scan e;
  CompactScan(st).decode(e);
  for (size_t k = 0; k < s.ranges.size(); ++k) {
    ASSERT_EQ(kindOf(e, k), kindOf(d, k)) << k;
    if (kindOf(d, k) == Kind::Hit) {
      ASSERT_EQ(e.ranges[k], d.ranges[k]) << k;
    }
  }
}
