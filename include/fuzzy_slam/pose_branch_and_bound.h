// PoseSearch: the exact search for where points lie in a grid, over a set of
// translations and headings: best-first branch and bound, bounded by
// sliding-window maxima of the registration layer at full resolution (as in
// Cartographer's fast correlative matcher: each level's bound covers exactly
// its node's translations; Decisions: relocalization search, in
// bench/RESULTS.md), the leaves scored as registration scores (MatchPyramid
// level 0). The best leaf is polished by the mapper's registration and
// judged by the loop checks (loop_closure.h: score, overlap), then the search
// goes on from the same open nodes for the best leaf far from it (no second
// optimum scoring nearly as well: ambiguity). One implementation serves the
// relocalizer (the whole map at every heading, spread over scans) and the
// loop detector (a window around the prediction).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "fuzzy_slam/fuzzy_grid.h"
#include "fuzzy_slam/local_map_builder.h"
#include "fuzzy_slam/loop_closure.h"
#include "fuzzy_slam/match_pyramid.h"
#include "fuzzy_slam/pose2d.h"
#include "fuzzy_slam/scan_registration.h"

namespace fuzzy_slam {

// One search's answer.
struct GlobalMatch {
  bool accepted = false;
  std::string reason;            // why not accepted, "accepted" otherwise
  Pose2D pose;                   // the points' frame in the grid's frame
  double score = 0.0;            // the polished registration's score
  double overlap = 0.0;          // fraction of points on known cells there
  double cov[9] = {0};           // the polished registration's covariance
  double second_score = 0.0;     // best grid score far from `pose` (ambiguity)
  double best_grid_score = 0.0;  // the grid score at `pose`, second_score's reference
  Pose2D second_pose;
  size_t bounds = 0;     // region scores computed (its cost, over all its scans)
  int evaluations = 0;   // the polish's score evaluations
  bool searched = true;  // false: found nothing to search (too few points)
};

// The translations a search tries, in cells of the grid (level 0) or of a
// level (a cell of level k: the translations [i, i + 1) 2^k cells).
struct TranslationMask {
  int i0 = 0, j0 = 0, width = 0, height = 0;
  std::vector<uint8_t> cells;
  bool at(int i, int j) const {
    i -= i0, j -= j0;
    return i >= 0 && j >= 0 && i < width && j < height && cells[static_cast<size_t>(j) * width + i];
  }
};
// The free cells of `map` in the box (the laser stands where the map saw
// free space: eq. 7 below u).
TranslationMask freeTranslations(const FuzzyGrid& map, int min_ix, int min_iy, int max_ix,
                                 int max_iy);
// Every translation within `xy` (m) of (x, y) in both axes.
TranslationMask windowTranslations(double x, double y, double xy, double resolution);
// Headings a step apart that moves the points' RMS range about a cell.
double headingStep(const std::vector<WeightedPoint>& points, double resolution);

// The branch and bound's levels over a box of a grid.
struct BoundLevels {
  // The box [min_ix, max_ix] x [min_iy, max_iy] of `map`'s `layer` (0 beyond
  // it), `top` levels above the grid, the translations `searched`.
  BoundLevels(const FuzzyGrid& map, int min_ix, int min_iy, int max_ix, int max_iy, int top,
              Layer layer, TranslationMask searched);
  size_t bytes() const;
  int top() const { return static_cast<int>(bounds.size()) - 1; }

  // Per level k >= 1, every cell a of the grid (offset by origin) holding the
  // largest layer value over cells [a, a + 2^k + 1] in x and y (ceil(255 v)):
  // what a bilinear read of a point moved by a translation in [0, 2^k) cells
  // can read (bounds[0] is empty: leaves are scored).
  int origin_i = 0, origin_j = 0, width = 0, height = 0;
  std::vector<std::vector<uint8_t>> bounds;
  std::vector<TranslationMask> free;  // free[k]: the translations searched, level k
  MatchPyramid pyramid;               // level 0 only: the leaves' scores
};

// One search, resumable: run() goes on where the last call stopped. Phase 1
// pushes the top level's nodes at every heading, then pops best first to the
// best leaf; it is polished and judged (loop thresholds); phase 2 goes on
// with the same open nodes (the ones below the ambiguity threshold dropped)
// for the best leaf far from it (the ambiguity check).
class PoseSearch {
 public:
  // `levels` and `map` must outlive the search; `points` (unit weights, at
  // least 10) in the frame searched for; `max_bounds` per phase before it
  // gives up; the reasons name the searched set `where` ("the map") and the
  // parameter `budget` of max_bounds.
  PoseSearch(const BoundLevels& levels, const FuzzyGrid& map, const LoopClosureOptions& loops,
             const RegistrationOptions& fine, size_t max_bounds, std::vector<WeightedPoint> points,
             std::vector<double> headings, uint64_t seed, std::string where, std::string budget);
  // Goes on until done (true) or `limit` more bounds were computed (0: no limit).
  bool run(size_t limit);
  const GlobalMatch& result() const { return m_; }
  // Refused for a second optimum.
  bool ambiguous() const { return ambiguous_; }
  size_t bytes() const { return open_.capacity() * sizeof(Node); }

 private:
  // A node: the translations [i, i + 1) x [j, j + 1) cells of its level at
  // one heading; leaves (level 0) carry their exact score, inner nodes their
  // bound. Cells relative to their level's mask (12 bytes a node: the open
  // nodes are the search's largest memory).
  struct Node {
    float bound;
    uint16_t di, dj;
    uint16_t heading;
    uint8_t level;
    bool operator<(const Node& o) const { return bound < o.bound; }
  };
  double floor() const { return loops_.min_overlap * loops_.min_score; }
  double cellSize(int level) const { return map_.resolution() * (1 << level); }
  int cellI(const Node& n) const { return lv_.free[n.level].i0 + n.di; }
  int cellJ(const Node& n) const { return lv_.free[n.level].j0 + n.dj; }
  Pose2D poseOf(const Node& n) const;
  double bound(int level, int heading, int i, int j) const;
  bool reaches(const Node& n) const;
  void push(int level, int heading, int i, int j);
  Node pop();
  void finish(const std::string& reason, bool accepted = false);
  void polish();

  const BoundLevels& lv_;
  const FuzzyGrid& map_;
  const LoopClosureOptions& loops_;
  const RegistrationOptions& fine_;
  const size_t max_bounds_;
  const int top_;
  uint64_t seed_;
  std::string where_, budget_;
  std::vector<WeightedPoint> sub_;
  MatchPyramid::Points pts_;
  std::vector<double> headings_;
  // Per heading, the points turned by it, in cells: x then y.
  std::vector<std::vector<float>> turned_;

  enum class Phase { Top, First, Second, Done } phase_ = Phase::Top;
  size_t cursor_ = 0;       // top nodes pushed so far (phase Top)
  std::vector<Node> open_;  // a max-heap on bound
  double threshold_ = 0.0;  // nodes below it are not pushed
  size_t give_up_ = 0;      // the bounds at which the phase gives up
  Node first_{};
  GlobalMatch m_;
  bool ambiguous_ = false;
};

}  // namespace fuzzy_slam
