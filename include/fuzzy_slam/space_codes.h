// The space fields of a FuzzyGrid cell in 16 bits each (Decisions: space
// fields in 16 bits, in bench/RESULTS.md): most of a long-range scanner's map
// is free space alone, so these two fields are most of its memory.
//
// - The peak of M_s over time (eq. 6 extended over scans, in [0, 1]) in steps
//   of 1/65535: a monotone rounding, so the max of codes is the code of the
//   max and the union over time is taken on the codes.
// - The evidence E_s (a sum of M_s over scans, >= 0) as a float without sign
//   bit, 5 exponent and 11 mantissa bits: 2^-15 to about 1.3e5 in relative
//   steps of 2^-11, each sum rounded without bias (addSpaceEvidence). mu_o and
//   mu_s read it only through the ratio E_o / (E_o + E_s), and eq. (7) only
//   through mu_s, so a relative step is what it needs. A positive sum below
//   2^-15 is kept as 2^-15: a seen cell stays seen (E_o + E_s > 0).
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>

namespace fuzzy_slam {

inline uint16_t spacePeakCode(float v) {
  return static_cast<uint16_t>(std::min(std::max(v, 0.f), 1.f) * 65535.f + 0.5f);
}
inline float spacePeak(uint16_t code) {
  return static_cast<float>(code) * (1.f / 65535.f);
}

// The float bits of the value code 0 would stand for: code c holds the bits
// kSpaceEvidenceBase + (c << 12), so code 1 is 2^-15 (exponent 112).
constexpr uint32_t kSpaceEvidenceBase = (112u << 23) - (1u << 12);

// `round` (below 1 << 12) is added before the code's 12 dropped bits go:
// half a step, the default, rounds to the nearest code.
inline uint16_t spaceEvidenceCode(float v, uint32_t round = 1u << 11) {
  if (!(v > 0.f)) return 0;
  uint32_t u;
  std::memcpy(&u, &v, sizeof u);
  if (u <= kSpaceEvidenceBase + (1u << 12)) return 1;
  const uint32_t c = (u - kSpaceEvidenceBase + round) >> 12;
  return static_cast<uint16_t>(std::min<uint32_t>(c, 65535u));
}
inline float spaceEvidence(uint16_t code) {
  if (code == 0) return 0.f;
  const uint32_t u = kSpaceEvidenceBase + (static_cast<uint32_t>(code) << 12);
  float v;
  std::memcpy(&v, &u, sizeof v);
  return v;
}

// The rounding of the evidence sums one view (a scan's local map) adds, from
// its sensor pose's bits: a fraction of a step in [0, 1 << 12) that changes
// from scan to scan, so that each cell's sum is rounded down or up with the
// odds of its remainder (addSpaceEvidence).
inline uint32_t spaceViewRounding(double x, double y, double theta) {
  uint64_t h = 0;
  for (const double d : {x, y, theta}) {
    uint64_t b;
    std::memcpy(&b, &d, sizeof b);
    h = (h ^ b) * 0x9e3779b97f4a7c15ull;
    h ^= h >> 29;
  }
  return static_cast<uint32_t>(h >> 52);
}

// The code of E_s + v with the view's rounding (spaceViewRounding): a sum of
// many views keeps its expected value instead of stalling where one view is
// below half a step (beyond 2^12 views of the same strength; M_s is often
// exactly 1). The same code, value and view give the same code: a region
// drawn again gets what integrating every scan gave it.
inline uint16_t addSpaceEvidence(uint16_t code, float v, uint32_t rounding) {
  return spaceEvidenceCode(spaceEvidence(code) + v, rounding);
}

}  // namespace fuzzy_slam
