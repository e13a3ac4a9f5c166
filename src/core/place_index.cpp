#include "fuzzy_slam/place_index.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <numeric>
#include <queue>

namespace fuzzy_slam {

namespace {
// Ranges differ by at most this much per direction in a profile's cost (m):
// a person or a moved chair in one direction does not outweigh the rest.
constexpr double kClip = 1.0;
// Directions a scan must see for its profile to rank places.
constexpr int kMinSeen = 10;
// Headings of one place kept at least this many directions apart.
constexpr int kHeadingSeparation = 3;
// Directions summed between checks of a rotation's cost against the ranking.
constexpr int kBlock = 16;
static_assert(PlaceIndex::kDirections % kBlock == 0, "whole blocks");
}  // namespace

PlaceIndex::PlaceIndex(const FuzzyGrid& map, double spacing, double max_range)
    : spacing_(spacing), max_range_(max_range) {
  int min_ix = 0, min_iy = 0, max_ix = -1, max_iy = -1;
  if (!map.bounds(min_ix, min_iy, max_ix, max_iy)) return;
  // Where the laser can stand and a ray goes on: known cells below u (eq. 7),
  // in a mask padded by a ray's length so that no ray leaves it.
  const double res = map.resolution();
  const int steps = static_cast<int>(std::ceil(max_range / res));
  const int pad = steps + 1;
  const int width = max_ix - min_ix + 1 + 2 * pad, height = max_iy - min_iy + 1 + 2 * pad;
  std::vector<uint8_t> free(static_cast<size_t>(width) * height, 0);
  const float u = static_cast<float>(map.unknownLevel());
  map.forEachCell(Layer::Combined, [&](int ix, int iy, float v, bool known) {
    if (known && v < u && ix >= min_ix && iy >= min_iy && ix <= max_ix && iy <= max_iy)
      free[static_cast<size_t>(iy - min_iy + pad) * width + (ix - min_ix + pad)] = 1;
  });
  // Each direction's ray from a cell's centre, as offsets of the cells it
  // steps through (a cell at a time): the same from every place.
  std::vector<std::ptrdiff_t> rays(static_cast<size_t>(kDirections) * steps);
  for (int d = 0; d < kDirections; ++d) {
    const double a = (d + 0.5) * headingStep();
    for (int k = 1; k <= steps; ++k)
      rays[static_cast<size_t>(d) * steps + (k - 1)] =
          static_cast<std::ptrdiff_t>(std::floor(0.5 + k * std::sin(a))) * width +
          static_cast<std::ptrdiff_t>(std::floor(0.5 + k * std::cos(a)));
  }
  const int step = std::max(1, static_cast<int>(std::lround(spacing / res)));
  for (int iy = min_iy + step / 2; iy <= max_iy; iy += step) {
    for (int ix = min_ix + step / 2; ix <= max_ix; ix += step) {
      const uint8_t* at =
          &free[static_cast<size_t>(iy - min_iy + pad) * width + (ix - min_ix + pad)];
      if (!*at) continue;
      xs_.push_back(static_cast<float>((ix + 0.5) * res));
      ys_.push_back(static_cast<float>((iy + 0.5) * res));
      for (int d = 0; d < kDirections; ++d) {
        const std::ptrdiff_t* ray = &rays[static_cast<size_t>(d) * steps];
        int k = 0;  // cells along the ray before one that is not free
        while (k < steps && at[ray[k]]) ++k;
        const double r = std::min(max_range, (k + 1) * res);
        profiles_.push_back(static_cast<uint8_t>(std::lround(255.0 * r / max_range)));
      }
    }
  }
  xs_.shrink_to_fit();
  ys_.shrink_to_fit();
  profiles_.shrink_to_fit();
}

std::vector<PlaceIndex::Candidate> PlaceIndex::rank(const std::vector<WeightedPoint>& points,
                                                    int places, int headings) const {
  // The scan's profile: the median range of its points in each direction.
  std::vector<std::vector<float>> ranges(kDirections);
  for (const WeightedPoint& wp : points) {
    double a = std::atan2(wp.p.y, wp.p.x);
    if (a < 0) a += 2 * M_PI;
    const int b = std::min(kDirections - 1, static_cast<int>(a / headingStep()));
    ranges[static_cast<size_t>(b)].push_back(static_cast<float>(std::hypot(wp.p.x, wp.p.y)));
  }
  std::vector<int> seen, profile;
  for (int b = 0; b < kDirections; ++b) {
    std::vector<float>& r = ranges[static_cast<size_t>(b)];
    if (r.empty()) continue;
    std::nth_element(r.begin(), r.begin() + r.size() / 2, r.end());
    seen.push_back(b);
    profile.push_back(static_cast<int>(
        std::lround(255.0 * std::min<double>(r[r.size() / 2], max_range_) / max_range_)));
  }
  std::vector<Candidate> out;
  const size_t n = xs_.size();
  const size_t keep = std::min(n, static_cast<size_t>(std::max(0, places)));
  if (static_cast<int>(seen.size()) < kMinSeen || keep == 0) return out;
  const int clip = std::clamp(static_cast<int>(std::lround(255.0 * kClip / max_range_)), 1, 255);
  const double worst = static_cast<double>(clip) * seen.size();

  // The scan's profile dense (unseen directions masked out) and each place's
  // twice over, so that every rotation reads one contiguous run of bytes.
  std::vector<uint8_t> dense(kDirections, 0), mask(kDirections, 0);
  for (size_t k = 0; k < seen.size(); ++k) {
    dense[static_cast<size_t>(seen[k])] = static_cast<uint8_t>(profile[k]);
    mask[static_cast<size_t>(seen[k])] = 0xff;
  }
  const uint8_t clip8 = static_cast<uint8_t>(clip);
  std::vector<int> cost(kDirections);
  std::vector<uint8_t> twice(2 * kDirections);
  // The cost of every rotation s of place p (scan direction b against the
  // place's b + s, over the seen directions), a rotation's sum given up
  // beyond `limit` (it cannot rank).
  auto rotations = [&](size_t p, int limit) {
    const uint8_t* q = &profiles_[p * kDirections];
    std::copy(q, q + kDirections, twice.begin());
    std::copy(q, q + kDirections, twice.begin() + kDirections);
    for (int s = 0; s < kDirections; ++s) {
      const uint8_t* r = &twice[static_cast<size_t>(s)];
      int c = 0;
      for (int b0 = 0; b0 < kDirections && c <= limit; b0 += kBlock) {
        unsigned part = 0;
        for (int b = b0; b < b0 + kBlock; ++b) {
          const uint8_t a = dense[b], v = r[b];
          const uint8_t d = static_cast<uint8_t>(a > v ? a - v : v - a);
          part += static_cast<uint8_t>(std::min(d, clip8) & mask[b]);
        }
        c += static_cast<int>(part);
      }
      cost[static_cast<size_t>(s)] = c;
    }
  };
  // The h best rotations of the last rotations(), each at least
  // kHeadingSeparation directions from the ones before: into `shifts`.
  const int h = std::max(1, std::min(headings, kDirections / kHeadingSeparation));
  std::vector<int> shifts;
  auto pick = [&]() {
    shifts.clear();
    for (int k = 0; k < h; ++k) {
      int arg = -1;
      for (int s = 0; s < kDirections; ++s) {
        bool apart = true;
        for (const int t : shifts) {
          const int d = std::abs(t - s);
          apart = apart && std::min(d, kDirections - d) >= kHeadingSeparation;
        }
        if (apart && (arg < 0 || cost[static_cast<size_t>(s)] < cost[static_cast<size_t>(arg)]))
          arg = s;
      }
      if (arg < 0) break;
      shifts.push_back(arg);
    }
  };
  // Rank the places by their best rotation, keeping the `keep` best costs so
  // far (the worst on top: what a rotation must beat).
  std::vector<int> best(n, INT_MAX);
  std::priority_queue<int> ranked;
  for (size_t p = 0; p < n; ++p) {
    const int limit = ranked.size() < keep ? INT_MAX : ranked.top();
    rotations(p, limit);
    best[p] = *std::min_element(cost.begin(), cost.end());
    if (best[p] <= limit) {
      ranked.push(best[p]);
      if (ranked.size() > keep) ranked.pop();
    }
  }
  std::vector<size_t> rank(n);
  std::iota(rank.begin(), rank.end(), 0);
  std::partial_sort(rank.begin(), rank.begin() + keep, rank.end(),
                    [&](size_t a, size_t b) { return best[a] < best[b]; });
  // The kept places' rotations in full, and their best headings.
  for (size_t r = 0; r < keep; ++r) {
    const size_t p = rank[r];
    rotations(p, INT_MAX);
    pick();
    for (const int s : shifts)
      out.push_back(
          {Pose2D(xs_[p], ys_[p], s * headingStep()), 1.0 - cost[static_cast<size_t>(s)] / worst});
  }
  return out;
}

}  // namespace fuzzy_slam
