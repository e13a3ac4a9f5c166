// CompactScan: an integrated scan as a submap keeps it, so that the global
// map can be drawn again from it wherever the pose graph moves its submap (the
// same local map of eqs. 5-6, at the new pose). Ranges are kept in 16-bit
// steps of 1 mm (2 mm when the rated range exceeds 65 m): lossless for logs
// that record millimetres or centimetres; a reading keeps its kind (a hit, a
// no-return, invalid). The codes are packed (PackedRangeCodes) and unpack to
// the same codes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "fuzzy_slam/fuzzy_grid.h"
#include "fuzzy_slam/local_fuzzy_map.h"
#include "fuzzy_slam/local_map_builder.h"
#include "fuzzy_slam/packed_range_codes.h"
#include "fuzzy_slam/pose2d.h"
#include "fuzzy_slam/scan.h"

namespace fuzzy_slam {

class CompactScan {
 public:
  // `scan` as integrated (deskewed: a regular fan measured at one instant),
  // the laser at `laser_pose` (its submap's grid frame).
  CompactScan(const Scan& scan, const Pose2D& laser_pose);

  // The scan back, into `out` (its ranges' memory reused): the fan, the range
  // limits and the ranges; no stamp, mount or sweep timing.
  void decode(Scan& out) const;
  const Pose2D& laserPose() const { return laser_pose_; }
  // Whether decode() gives every valid reading back to the bit (a log in
  // millimetres or centimetres): a map drawn from it is the one drawn live.
  bool exact() const { return exact_; }
  size_t memoryBytes() const { return sizeof(*this) + ranges_.heapBytes(); }

  // What it keeps, for a state file; the constructor from it throws
  // std::invalid_argument on a step other than 1 or 2 mm.
  struct Stored {
    Pose2D laser_pose;
    double angle_min = 0, angle_increment = 0, range_min = 0, range_max = 0;
    int mm_per_step = 1;
    std::vector<uint16_t> ranges;
  };
  Stored stored() const {
    return {laser_pose_, angle_min_,   angle_increment_, range_min_,
            range_max_,  mm_per_step_, ranges_.codes()};
  }
  explicit CompactScan(Stored s);

 private:
  static constexpr uint16_t kInvalid = PackedRangeCodes::kInvalid,
                            kNoReturn = PackedRangeCodes::kNoReturn;
  // Whole millimetres over 1000: the float a reader makes of the logged
  // decimal (2.43 -> 2.43f, not 2430 * 0.001f).
  float metres(uint16_t code) const {
    return static_cast<float>(static_cast<double>(code) * mm_per_step_ / 1000.0);
  }
  Pose2D laser_pose_;
  double angle_min_, angle_increment_, range_min_, range_max_;
  int mm_per_step_;
  bool exact_ = true;
  PackedRangeCodes ranges_;
};

// Drawing a map again from kept scans, the one way for the submaps and for the
// mapper without loop closure: `scan`'s local map (eqs. 5-6) with its laser
// at `laser` (its kept pose, or that moved with its submap). `decoded` is
// scratch space; `clip` as LocalMapBuilder::build's.
void buildLocalMap(const CompactScan& scan, const Pose2D& laser, const LocalMapBuilder& builder,
                   Scan& decoded, LocalFuzzyMap& out, const TileMask* clip = nullptr);
// `scans` integrated into `grid` in order, each at its kept pose (eq. 7): the
// grid that integrating the same scans live made.
void drawScans(const std::vector<CompactScan>& scans, const LocalMapBuilder& builder,
               FuzzyGrid& grid, Scan& decoded, LocalFuzzyMap& local);

}  // namespace fuzzy_slam
