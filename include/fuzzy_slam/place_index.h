// PlaceIndex: the relocalizer's prefilter. Candidate places of a frozen map
// (its free cells on a coarse lattice) each carry a range profile, the
// distance to the first cell that is not free (eq. 7: below u) along
// `kDirections` directions, computed once. A scan's own profile (the median
// range of its points per direction, over the sector its sensor sees) is
// compared with every place's at every rotation (circular correlation of
// the profiles, clipped differences), which ranks the places and gives each
// its best headings. The branch and bound then searches only near the best
// ones (Relocalizer; Decisions: relocalization prefilter, in
// bench/RESULTS.md).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "fuzzy_slam/fuzzy_grid.h"
#include "fuzzy_slam/local_map_builder.h"
#include "fuzzy_slam/pose2d.h"

namespace fuzzy_slam {

class PlaceIndex {
 public:
  // Directions of a profile (its angular resolution: 2 pi / kDirections).
  static constexpr int kDirections = 96;

  // The places of `map` on a lattice `spacing` apart whose cell is free,
  // ranges clipped at `max_range`.
  PlaceIndex(const FuzzyGrid& map, double spacing, double max_range);

  // A place with one heading hypothesis: `pose` is the laser there turned
  // so that the scan's profile best matches the place's; `score` in [0, 1]
  // (1: every seen direction's range equal).
  struct Candidate {
    Pose2D pose;
    double score = 0.0;
  };
  // The `places` best places for the scan's points (sensor frame), each
  // with its `headings` best rotations at least a few directions apart,
  // best place first. Empty when the scan sees too few directions (or
  // `places` is 0).
  std::vector<Candidate> rank(const std::vector<WeightedPoint>& points, int places,
                              int headings) const;

  size_t size() const { return xs_.size(); }
  double headingStep() const { return 2 * M_PI / kDirections; }
  double spacing() const { return spacing_; }
  size_t bytes() const {
    return profiles_.capacity() + (xs_.capacity() + ys_.capacity()) * sizeof(float);
  }

 private:
  double spacing_, max_range_;
  std::vector<float> xs_, ys_;     // the places (map frame)
  std::vector<uint8_t> profiles_;  // kDirections a place, range / max_range in 1/255
};

}  // namespace fuzzy_slam
