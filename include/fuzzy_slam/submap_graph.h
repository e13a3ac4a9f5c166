// SubmapGraph: the global layer of loop closure. The path is cut into
// submaps, each anchored at a pose-graph node; a submap keeps its integrated
// scans (CompactScan) and, once closed, a compact matching layer for loop
// detection (MatchingLayer). A closed submap is matched against older ones
// (LoopDetector), accepted loops become edges, the graph is optimized, and
// the global fuzzy map is drawn again from the scans at the optimized poses:
// memory follows the scans and the area, not one full grid per submap.
//
// Frames: a submap's "grid frame" is the map frame as it was when the
// submap started (the mapper starts a submap after every optimization, so
// the open submap's grid frame is the map frame); an optimization moves the
// whole submap rigidly by `correction` (grid frame -> map frame).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <unordered_set>
#include <vector>

#include "fuzzy_slam/fuzzy_grid.h"
#include "fuzzy_slam/local_fuzzy_map.h"
#include "fuzzy_slam/local_map_builder.h"
#include "fuzzy_slam/loop_closure.h"
#include "fuzzy_slam/loop_consistency.h"
#include "fuzzy_slam/matching_accumulator.h"
#include "fuzzy_slam/pose_graph.h"
#include "fuzzy_slam/registration_spread.h"
#include "fuzzy_slam/scan.h"
#include "fuzzy_slam/scan_registration.h"
#include "fuzzy_slam/submap.h"

namespace fuzzy_slam {

// One loop candidate tried, accepted or not (for logs and pictures).
struct LoopCandidate {
  double stamp = 0.0;        // of the scan that finished the query submap
  size_t query_submap = 0;   // the finished submap
  size_t target_submap = 0;  // the older one it was matched against
  bool accepted = false;
  std::string reason;
  Pose2D predicted;  // query anchor in the target's grid frame, by the estimate
  LoopMatch match;
  // The loop edge it makes (accepted) or would have made: the query anchor in
  // the target anchor's frame, and the stamps of the two anchor scans (to
  // check edges against a reference trajectory).
  Pose2D edge;
  double query_anchor_stamp = 0.0, target_anchor_stamp = 0.0;
};

class SubmapGraph {
 public:
  // `builder` draws the scans (the mapper's own); `fine` is the mapper's
  // registration (loop matches are polished with it); `seed` seeds the loop
  // searches.
  SubmapGraph(const LoopClosureOptions& options, const RegistrationOptions& fine,
              const LocalMapBuilder& builder, double unknown_level, uint64_t seed);

  void clear();

  // The path, scan by scan: the base moved from `from` to `to` (map frame).
  void extendPath(const Pose2D& from, const Pose2D& to);
  // Whether the next scan starts a submap: the first one, or after
  // submap_distance of path or submap_angle of turning (never at a
  // dead-reckoned pose: a failed registration does not anchor a submap).
  bool submapDue(bool dead_reckoned) const;
  // Start a submap whose anchor is the base pose `base` of trajectory entry
  // `entry` (stamp `stamp`), closing the current one first (loop detection,
  // optimization). Returns whether the graph moved; the anchor is then
  // nodes()[current().node], the corrected base pose.
  bool startSubmap(const Pose2D& base, double stamp, size_t entry);
  // The base pose of trajectory entry `entry` (added in order, every placed
  // scan), and its pose now that the graph may have moved its submap.
  void addEntry(const Pose2D& base);
  // A scan registered (its laser pose's covariance `laser_cov`, the base at
  // `base`, the laser at `sensor` on it): the open submap's sequential edge
  // carries it (LoopClosureOptions::sequential_registration_weight). Called
  // before startSubmap for a scan that starts one: the edge ends at its pose.
  void addRegistration(const double laser_cov[9], const Pose2D& base, const Pose2D& sensor);
  Pose2D correctedBase(size_t entry) const;
  // A scan integrated into the map (deskewed, as drawn, with the laser at
  // `laser_pose` in the map frame, its local map `local` and hit points
  // `points` in the sensor frame): kept in the open submap.
  void addScan(const Scan& scan, const Pose2D& laser_pose, const LocalFuzzyMap& local,
               const std::vector<WeightedPoint>& points);
  // End of the input: the open submap is closed like the others (its loops,
  // the optimization), until the next addScan() reopens it. Returns whether
  // the graph moved.
  bool finish(double stamp);

  // How far the submaps now sit from where the map drawn with render() has
  // them: the largest shift plus rotation times the lever arm rebuild_radius.
  double staleness() const;
  // Draw `map` again: every submap's scans at the poses the graph gives
  // (the same integration as live, in the same order).
  void render(FuzzyGrid& map);
  // A rebuild in parts: the submaps whose scans moved more than `min_shift`
  // anywhere (their extent) since they were drawn are marked moved, and the
  // tiles of `map` they covered or cover now stale (their scans now drawn at
  // the new poses; the other submaps stay drawn where they were, also where
  // they reach a stale tile: a redraw touches only what moved);
  // renderNear() draws the stale part of the box `need` (m: what the next
  // registration reads or integration writes), the tiles of it no part drawn
  // since the mark holds and no more, so that no one scan draws much more
  // than it reads or writes; the rest stays stale until a scan needs it or
  // an output does (a later mark may make it stale again meanwhile);
  // renderStale() draws all of it (output: save, finish).
  // A part is drawn from every scan that reaches its stale
  // tiles and every moved submap's scan no part drawn since it moved holds,
  // in order: once all is drawn the map is the one render() gives with each
  // submap at the pose it is drawn at (Submap::rendered_correction, within
  // min_shift of the graph's). Return whether they drew.
  void markMoved(const FuzzyGrid& map, double min_shift);
  bool renderNear(FuzzyGrid& map, const Box& need);
  bool renderStale(FuzzyGrid& map);
  // renderStale() in parts, one per call: the stale part of one square of
  // part_tiles x part_tiles tiles (squares aligned on multiples of it, in
  // order of rows), so that an output can let scans in between. Each tile is
  // drawn once, from the same scans in the same order, so the map ends cell
  // for cell as renderStale() leaves it, also with scans mapped in between
  // (they draw what they need with renderNear). Returns whether it drew a
  // part (false: nothing is left, as after renderStale()).
  bool renderStalePart(FuzzyGrid& map, int part_tiles);
  bool stale() const { return pending_; }

  const std::vector<Submap>& submaps() const { return submaps_; }
  const Submap& current() const { return submaps_.back(); }
  const PoseGraph& poseGraph() const { return graph_; }
  const std::vector<LoopCandidate>& loopCandidates() const { return loop_log_; }
  // Candidates held until another loop agrees (LoopConsistency).
  const std::vector<LoopConsistency::Pending>& pendingLoops() const {
    return consistency_.pending();
  }
  size_t optimizations() const { return optimizations_; }
  size_t renders() const { return renders_; }
  // Scans drawn again by the renders (each a local map built and integrated).
  size_t scansRendered() const { return scans_rendered_; }
  // CPU seconds spent choosing and matching loop candidates (LoopDetector).
  double loopSearchSeconds() const { return loop_search_seconds_; }
  // Increments whenever the graph changes (a node, an edge, a candidate, an
  // optimization): publishers compare it instead of the graph itself.
  uint64_t version() const { return version_; }
  // Everything the graph keeps: scans, matching layers, the open submap's
  // accumulated layer and points, the pose graph, the loop log (with the
  // text of its reasons).
  size_t memoryBytes() const;

  // What a state file keeps of it (io/state_mapper.h): the parts above and
  // these; the rest is scratch space or is drawn again.
  const std::vector<WeightedPoint>& openPoints() const { return open_points_; }
  const RegistrationSpread& openSpread() const { return open_spread_; }
  const std::vector<Pose2D>& gridFrameBase() const { return grid_frame_base_; }
  const std::vector<size_t>& entrySubmap() const { return entry_submap_; }
  double pathLength() const { return path_length_; }
  double reach() const { return reach_; }
  struct State {
    std::vector<Submap> submaps;
    PoseGraph graph;
    std::vector<LoopCandidate> loop_log;
    std::vector<WeightedPoint> open_points;
    RegistrationSpread open_spread;
    std::vector<Pose2D> grid_frame_base;  // per trajectory entry
    std::vector<size_t> entry_submap;     // per trajectory entry
    double path_length = 0.0;
    size_t optimizations = 0, renders = 0;
    double loop_search_seconds = 0.0;
    double reach = 0.0;
    // Submaps whose matching layer restore() draws again from their scans
    // (as keepLayer made it from the same scans: a file need not hold it).
    std::vector<size_t> layers_to_draw;
    // The loop log entries held for another loop's agreement
    // (LoopConsistency), in the order they were held.
    std::vector<size_t> pending_loops;
  };
  // Throws std::invalid_argument naming what disagrees (a submap's node
  // beyond the graph, a loop candidate naming a submap that does not exist,
  // ...) before it changes anything; then takes `s`, draws `map` from the
  // submaps (render) and the open submap's layer from its scans
  // (redrawOpenLayer); renders() stays the saved count.
  static void check(const State& s);
  void restore(State s, FuzzyGrid& map);
  // The open submap's accumulated layer drawn again from its kept scans (as
  // restore() draws it), so that a running graph and one restored from it agree.
  void redrawOpenLayer();

 private:
  // Submap k's kept scans integrated into open_layer_ (its grid frame).
  void drawSubmap(size_t k);

 public:
 private:
  // The older submaps the closed submap `query` is matched against, nearest
  // first: anchors within search_radius, min_path_separation of path behind,
  // each as the submap that holds the matching layer standing for it
  // (Submap::layer_holder); at most max_candidates; each with its search
  // window, grown with the graph's uncertainty (chooseLoopTargets).
  std::vector<LoopTarget> selectLoopCandidates(size_t query) const;
  // Returns the loop log entries whose edges it added, in the order added
  // (candidates held pending by consistency_ add none until one agrees), and
  // in `ties` (one per edge, -1: none) which of them stand or fall together:
  // a candidate of a window cut at the largest (hold_beyond_window) and the
  // ones it agreed with.
  std::vector<size_t> detectLoops(size_t query, double stamp, std::vector<int>& ties);
  // Loop log entry `logged` as a candidate held for the consistency check.
  LoopConsistency::Pending pendingOf(size_t logged) const;
  // Close the open submap `query`: its matching layer, then detectLoops and,
  // when it accepted a loop, the optimization that refuses the new loop edges
  // the graph disagrees with (LoopClosureOptions::max_loop_chi2): true when
  // the graph changed.
  bool closeSubmap(size_t query, double stamp);
  // The closed submap's matching layer, made from its grid, unless older
  // layers cover it (LoopClosureOptions::layer_coverage).
  void keepLayer(size_t query);
  void applyGraph();
  // Draw the tiles of `map` in the tile range [tx0, tx1] x [ty0, ty1] (all
  // of them for nullptr) that are stale or not yet drawn.
  // Returns the scans it drew.
  struct TileRange {
    int tx0, ty0, tx1, ty1;
    Box box(double resolution) const;  // in metres
  };
  size_t renderRegion(FuzzyGrid& map, const TileRange* region);
  // Whether a part drawn since the last mark holds all of `b` (m).
  bool drawnSinceMark(const Box& b) const;
  // No part drawn since the last mark (parts_ and drawn_ cleared).
  void forgetParts();
  // The scans (submap, index) that drawing `region` (all for nullptr) needs,
  // in order: those that reach one of its stale tiles, and those of moved
  // submaps that reach it where no part drawn since they moved holds them.
  std::vector<std::pair<size_t, size_t>> scansToDraw(const TileRange* region,
                                                     double resolution) const;
  // The largest motion of a point of submap `s`'s extent between the
  // correction it is drawn with and the graph's (m).
  static double drawnOffset(const Submap& s);

  LoopClosureOptions options_;
  RegistrationOptions fine_;
  LocalMapBuilder builder_;
  uint64_t seed_;
  std::vector<Submap> submaps_;
  PoseGraph graph_;
  std::vector<LoopCandidate> loop_log_;
  // Candidates waiting for another loop to agree (their loop_log_ entries;
  // a state file lists them: State::pending_loops).
  LoopConsistency consistency_;
  // The open submap: what its matching layer is made from when it closes,
  // and its hit points in the anchor frame (the query of its loop detection).
  MatchingAccumulator open_layer_;
  std::vector<WeightedPoint> open_points_;
  // The registrations since the last anchor: the next sequential edge's.
  RegistrationSpread open_spread_;
  std::vector<Pose2D>
      grid_frame_base_;               // per trajectory entry: base pose in its submap's grid frame
  std::vector<size_t> entry_submap_;  // per trajectory entry: its submap
  double path_length_ = 0.0;
  size_t optimizations_ = 0, renders_ = 0, scans_rendered_ = 0;
  double loop_search_seconds_ = 0.0;
  // The rebuild in parts: tiles drawn with submaps where they no longer are
  // (FuzzyGrid::tileKey), whether moved submaps may still write into tiles
  // not drawn yet, and the farthest a scan's local map reaches from its
  // laser (m).
  std::unordered_set<int64_t> stale_;
  bool pending_ = false;
  double reach_ = 0.0;
  // Marks so far, and the parts drawn while something is stale, each with the
  // marks before it: a moved submap's scan is drawn again only where no part
  // drawn after its mark holds all of it there.
  size_t marks_ = 0;
  std::vector<std::pair<Box, size_t>> parts_;
  // The tiles of the parts drawn since the last mark (FuzzyGrid::tileKey).
  std::unordered_set<int64_t> drawn_;
  uint64_t version_ = 0;
  // Scratch space of the loop matches and the rendering; target_ holds the
  // layer of submap target_holder_ (SIZE_MAX: none), expanded once for the
  // candidates in a row that match against it.
  FuzzyGrid target_;
  size_t target_holder_ = SIZE_MAX;
  LocalFuzzyMap local_;
  Scan scan_;
};

}  // namespace fuzzy_slam
