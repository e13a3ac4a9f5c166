// The global layer of loop closure on its own: a submap's compact scans and
// matching layer keep what rendering and loop matching read; the map drawn
// again from the kept scans is the live map; a robot driving the same rooms
// again adds scans, not matching layers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <optional>
#include <stdexcept>
#include <utility>

#include "fuzzy_slam/mapper.h"
#include "fuzzy_slam/matching_accumulator.h"
#include "fuzzy_slam/matching_layer.h"
#include "fuzzy_slam/submap_graph.h"
#include "synthetic_world.h"

using namespace fuzzy_slam;
using namespace fuzzy_slam::testing;

TEST(MatchingLayer, KeepsTheRegistrationLayerOfEverySeenCellIn8Bits) {
  const World w = officeWorld();
  const LocalMapBuilder builder(ConfidenceModel(sensorProfile("urg04lx")), LocalMapOptions());
  FuzzyGrid grid(0.05);
  for (const Pose2D& p : {Pose2D(0, 0, 0), Pose2D(0.5, 0.2, 0.5), Pose2D(-0.4, 0.3, -0.4)})
    grid.integrate(builder.build(makeScan(w, p, LaserSpec(), 0.01, 3), p));
  const MatchingLayer layer(grid, Layer::OccupiedMean);
  FuzzyGrid expanded(0.05);
  layer.expand(expanded);
  int x0, y0, x1, y1;
  ASSERT_TRUE(grid.bounds(x0, y0, x1, y1));
  size_t seen = 0, walls = 0;
  for (int iy = y0 - 2; iy <= y1 + 2; ++iy)
    for (int ix = x0 - 2; ix <= x1 + 2; ++ix) {
      const float v = grid.value(Layer::OccupiedMean, ix, iy);
      ASSERT_EQ(expanded.known(ix, iy), grid.known(ix, iy)) << ix << "," << iy;
      if (!grid.known(ix, iy)) {
        ASSERT_EQ(layer.value(ix, iy), -1.f);
        continue;
      }
      ++seen;
      walls += v > 0.5f;
      ASSERT_NEAR(layer.value(ix, iy), v, 0.5 / 254 + 1e-6);
      ASSERT_EQ(expanded.value(Layer::OccupiedMean, ix, iy), layer.value(ix, iy));
      ASSERT_EQ(expanded.value(Layer::OccupiedUnion, ix, iy), layer.value(ix, iy));
    }
  EXPECT_EQ(layer.seenCells(), seen);
  EXPECT_GT(walls, 100u);
  EXPECT_LT(static_cast<double>(layer.memoryBytes()) / seen, 2.0) << "bytes per seen cell";
}

TEST(MatchingAccumulator, GivesTheLayerAGridOfTheSameScansGives) {
  // The open submap accumulates only what its matching layer reads; the
  // layer it gives is, code for code, the one a full grid of the same scans
  // gives (both registration layers).
  const World w = officeWorld();
  const LocalMapBuilder builder(ConfidenceModel(sensorProfile("urg04lx")), LocalMapOptions());
  for (const Layer layer : {Layer::OccupiedMean, Layer::OccupiedUnion}) {
    FuzzyGrid grid(0.05);
    MatchingAccumulator open(layer);
    for (const Pose2D& p : {Pose2D(0, 0, 0), Pose2D(0.5, 0.2, 0.5), Pose2D(-0.4, 0.3, -0.4)}) {
      const LocalFuzzyMap local = builder.build(makeScan(w, p, LaserSpec(), 0.01, 3), p);
      grid.integrate(local);
      open.integrate(local);
    }
    const MatchingLayer from_grid(grid, layer), from_open(open);
    ASSERT_GT(from_grid.seenCells(), 1000u);
    EXPECT_EQ(from_open.seenCells(), from_grid.seenCells());
    size_t cells = 0;
    from_grid.forEachSeen([&](int ix, int iy) {
      ++cells;
      ASSERT_EQ(from_open.value(ix, iy), from_grid.value(ix, iy)) << ix << "," << iy;
    });
    EXPECT_EQ(cells, from_grid.seenCells());
    EXPECT_LT(open.memoryBytes(), grid.memoryBytes() / 2) << "a fraction of the grid's bytes";
  }
  EXPECT_THROW(MatchingAccumulator(Layer::Combined), std::invalid_argument);
}

namespace {
struct Drive {
  const World world = officeWorld();
  const LocalMapBuilder builder{ConfidenceModel(sensorProfile("urg04lx")), LocalMapOptions()};
  FuzzyGrid live{0.05};
  SubmapGraph graph;
  size_t moved = 0;
  explicit Drive(const LoopClosureOptions& lc)
      : graph(lc, RegistrationOptions(), builder, 0.3, 1) {}
  // The robot at `route` (the laser at the base), every scan integrated, as
  // the mapper drives the graph.
  void along(const std::vector<Pose2D>& route) {
    for (size_t i = 0; i < route.size(); ++i) {
      if (i > 0) graph.extendPath(route[i - 1], route[i]);
      if (graph.submapDue(false)) moved += graph.startSubmap(route[i], 0.1 * i, i);
      const Scan s = inMillimetres(makeScan(world, route[i], LaserSpec(), 0.01, i));
      LocalFuzzyMap local;
      builder.build(s, route[i], local);
      live.integrate(local);
      graph.addScan(s, route[i], local, builder.hitPoints(s));
      graph.addEntry(route[i]);
    }
  }
};
}  // namespace

TEST(SubmapGraph, DrawsTheLiveMapAgainFromItsScans) {
  LoopClosureOptions lc;
  lc.enabled = true;
  lc.submap_distance = 1.0;
  Drive d(lc);
  std::vector<Pose2D> route;
  for (int i = 0; i <= 45; ++i)
    route.push_back(Pose2D(-2.0 + 0.1 * i, 0.05 * std::sin(0.3 * i), 0.02 * i));
  d.along(route);
  ASSERT_GE(d.graph.submaps().size(), 4u);
  EXPECT_EQ(d.moved, 0u) << "no loop on a straight 4.5 m";
  EXPECT_EQ(d.graph.staleness(), 0.0);
  FuzzyGrid drawn(0.05);
  d.graph.render(drawn);
  EXPECT_EQ(d.graph.renders(), 1u);
  int x0, y0, x1, y1;
  ASSERT_TRUE(d.live.bounds(x0, y0, x1, y1));
  size_t cells = 0;
  for (int iy = y0 - 1; iy <= y1 + 1; ++iy)
    for (int ix = x0 - 1; ix <= x1 + 1; ++ix) {
      ASSERT_EQ(d.live.readings(ix, iy).hits, drawn.readings(ix, iy).hits) << ix << "," << iy;
      ASSERT_EQ(d.live.readings(ix, iy).passes, drawn.readings(ix, iy).passes) << ix << "," << iy;
      const auto a = d.live.cell(ix, iy), b = drawn.cell(ix, iy);
      ASSERT_EQ(a.has_value() && d.live.known(ix, iy), b.has_value() && drawn.known(ix, iy));
      if (!a || !b) continue;
      ++cells;
      ASSERT_EQ(a->occ_peak, b->occ_peak) << ix << "," << iy;
      ASSERT_EQ(a->space_peak, b->space_peak);
      ASSERT_EQ(a->occ_evidence, b->occ_evidence);
      ASSERT_EQ(a->space_evidence, b->space_evidence);
      ASSERT_EQ(a->occ_count, b->occ_count);
      ASSERT_EQ(a->occ_mean, b->occ_mean);
    }
  EXPECT_GT(cells, 10000u);
  // Each closed submap has a matching layer, or an older one stands for it.
  const auto& subs = d.graph.submaps();
  EXPECT_FALSE(subs.front().layer.empty());
  for (size_t k = 0; k + 1 < subs.size(); ++k) {
    EXPECT_LE(subs[k].layer_holder, k);
    EXPECT_FALSE(subs[subs[k].layer_holder].layer.empty()) << k;
    EXPECT_EQ(subs[k].layer.empty(), subs[k].layer_holder != k);
  }
  EXPECT_TRUE(d.graph.current().layer.empty());
}

TEST(SubmapGraph, VersionChangesWithTheGraph) {
  LoopClosureOptions lc;
  lc.enabled = true;
  lc.submap_distance = 0.5;
  Drive d(lc);
  const uint64_t v0 = d.graph.version();
  d.along({Pose2D(0, 0, 0), Pose2D(0.3, 0, 0)});
  const uint64_t v1 = d.graph.version();
  EXPECT_GT(v1, v0);
  d.along({Pose2D(0.35, 0, 0)});  // no new submap: the graph is as it was
  EXPECT_EQ(d.graph.version(), v1);
  d.graph.clear();
  EXPECT_GT(d.graph.version(), v1);
  EXPECT_TRUE(d.graph.submaps().empty());
}

namespace {
// Matching layers and the graph's memory after each of `laps` laps, driven
// by the mapper with loop closure.
struct LapMemory {
  std::vector<size_t> layers, bytes;
  std::vector<size_t> map_bytes;  // the global map and the graph: the map memory
};
LapMemory lapMemory(double layer_coverage, int laps) {
  MapperOptions o;
  o.loop_closure.enabled = true;
  o.loop_closure.submap_distance = 1.0;
  o.loop_closure.min_path_separation = 3.0;
  o.loop_closure.layer_coverage = layer_coverage;
  Mapper m(o);
  const World w = officeWorld();
  const std::vector<Pose2D> lap = officeLaps(1);
  // A SICK's fan (181 beams, 1 deg apart): kept scans as the logs' have them.
  LaserSpec sick;
  sick.beams = 181;
  sick.angle_min = -M_PI / 2;
  sick.increment = M_PI / 180;
  LapMemory out;
  Pose2D truth = lap.front(), odom;
  size_t i = 0;
  for (int l = 0; l < laps; ++l) {
    for (size_t k = 1; k < lap.size(); ++k) {
      const Pose2D step = lap[k - 1].between(lap[k]);
      truth = truth.compose(step);
      odom = odom.compose(step);
      m.addScan(makeScan(w, truth, sick, 0.005, static_cast<uint32_t>(i), 0.1 * i), odom);
      ++i;
    }
    size_t layers = 0;
    for (const Submap& s : m.submapGraph().submaps()) layers += !s.layer.empty();
    out.layers.push_back(layers);
    out.bytes.push_back(m.submapGraph().memoryBytes());
    out.map_bytes.push_back(m.map().memoryBytes() + m.submapGraph().memoryBytes());
  }
  return out;
}
}  // namespace

TEST(SubmapGraph, DrivingTheSameRoomsFiveTimesKeepsTheMapMemoryOfOne) {
  const LapMemory covered = lapMemory(LoopClosureOptions().layer_coverage, 5);
  const LapMemory every = lapMemory(1.0, 5);
  for (size_t l = 0; l < 5; ++l)
    std::printf(
        "lap %zu: %zu layers, graph %zu bytes, map memory %zu bytes (every submap a "
        "layer: %zu, %zu, %zu)\n",
        l + 1, covered.layers[l], covered.bytes[l], covered.map_bytes[l], every.layers[l],
        every.bytes[l], every.map_bytes[l]);
  // Later laps see what the first one saw: at most a layer or two more (the
  // first lap's end, and its submaps' edges).
  EXPECT_LE(covered.layers[4], covered.layers[0] + 2);
  EXPECT_GE(every.layers[4], 4 * every.layers[0]) << "the contrast: a layer per submap";
  // Memory follows the area: five laps within 1.3 times one lap.
  EXPECT_LT(covered.map_bytes[4], 1.3 * covered.map_bytes[0]);
  EXPECT_GT(every.map_bytes[4], 1.3 * every.map_bytes[0]) << "the contrast";
}

namespace {
// Every cell of `a` and `b` the same (known cells and all fields).
void expectSameMap(const FuzzyGrid& a, const FuzzyGrid& b) {
  int x0, y0, x1, y1;
  ASSERT_TRUE(a.bounds(x0, y0, x1, y1));
  int bx0, by0, bx1, by1;
  ASSERT_TRUE(b.bounds(bx0, by0, bx1, by1));
  EXPECT_EQ(x0, bx0);
  EXPECT_EQ(y0, by0);
  EXPECT_EQ(x1, bx1);
  EXPECT_EQ(y1, by1);
  for (int iy = y0 - 1; iy <= y1 + 1; ++iy)
    for (int ix = x0 - 1; ix <= x1 + 1; ++ix) {
      ASSERT_EQ(a.known(ix, iy), b.known(ix, iy)) << ix << "," << iy;
      // The ternary map's readings too (occupancy_rule.h).
      ASSERT_EQ(a.readings(ix, iy).hits, b.readings(ix, iy).hits) << ix << "," << iy;
      ASSERT_EQ(a.readings(ix, iy).passes, b.readings(ix, iy).passes) << ix << "," << iy;
      if (!a.known(ix, iy)) continue;
      const auto p = *a.cell(ix, iy), q = *b.cell(ix, iy);
      ASSERT_EQ(p.occ_peak, q.occ_peak) << ix << "," << iy;
      ASSERT_EQ(p.space_peak, q.space_peak);
      ASSERT_EQ(p.occ_evidence, q.occ_evidence);
      ASSERT_EQ(p.space_evidence, q.space_evidence);
      ASSERT_EQ(p.occ_count, q.occ_count);
      ASSERT_EQ(p.occ_mean, q.occ_mean);
    }
}

// `m`'s map is, cell for cell, every scan drawn at the optimized poses: the
// whole render into a grid of its own (render() only notes what it drew).
void expectEveryScanAtItsPose(const Mapper& m, const MapperOptions& o) {
  FuzzyGrid all(o.local_map.resolution, o.unknown_level);
  const_cast<SubmapGraph&>(m.submapGraph()).render(all);
  expectSameMap(m.map(), all);
}
}  // namespace

namespace {
// Loop closure on two laps of the office, with a reach well inside it (the
// map is drawn again in parts) and every move of the graph counted
// (rebuild_shift 0); submaps drawn again when they moved `redraw_shift`.
MapperOptions twoLapOptions(double redraw_shift) {
  MapperOptions o;
  o.loop_closure.enabled = true;
  o.loop_closure.submap_distance = 1.0;
  o.loop_closure.min_path_separation = 3.0;
  o.local_map.space_max_range = 2.0;
  o.loop_closure.rebuild_shift = 0.0;
  o.loop_closure.redraw_shift = redraw_shift;
  return o;
}
// The two laps with odometry drift, `after` called after each scan.
template <typename After>
void driveTwoLaps(Mapper& m, After&& after) {
  const World w = officeWorld();
  const std::vector<Pose2D> lap = officeLaps(2);
  Pose2D odom;
  for (size_t k = 0; k < lap.size(); ++k) {
    if (k > 0) odom = odom.compose(lap[k - 1].between(lap[k]).compose(Pose2D(0.002, 0, 0.002)));
    // In whole millimetres, as the kept scans (CompactScan) give them back.
    m.addScan(
        inMillimetres(makeScan(w, lap[k], LaserSpec(), 0.005, static_cast<uint32_t>(k), 0.1 * k)),
        odom);
    after();
  }
}

// The largest motion of a point of the submap's extent between the pose the
// map draws it at and the graph's.
double drawnOffset(const Submap& s) {
  double worst = 0.0;
  for (int k = 0; k < 4; ++k) {
    const Point2D c{k & 1 ? s.extent.x1 : s.extent.x0, k & 2 ? s.extent.y1 : s.extent.y0};
    const Point2D p = s.correction.transform(c), q = s.rendered_correction.transform(c);
    worst = std::max(worst, std::hypot(p.x - q.x, p.y - q.y));
  }
  return worst;
}

struct Laps {
  size_t optimizations = 0, scans_rendered = 0, submaps = 0;
  double worst_live = 0.0, worst_final = 0.0;  // drawnOffset over the submaps
};
Laps driveLaps(double redraw_shift) {
  Mapper m(twoLapOptions(redraw_shift));
  Laps out;
  driveTwoLaps(m, [&] {
    for (const Submap& s : m.submapGraph().submaps())
      out.worst_live = std::max(out.worst_live, drawnOffset(s));
  });
  m.refreshMap();
  for (const Submap& s : m.submapGraph().submaps())
    out.worst_final = std::max(out.worst_final, drawnOffset(s));
  out.optimizations = m.submapGraph().optimizations();
  out.scans_rendered = m.submapGraph().scansRendered();
  out.submaps = m.submapGraph().submaps().size();
  return out;
}
}  // namespace

TEST(SubmapGraph, ARebuildInPartsEndsAsTheWholeRender) {
  // A closed loop moves the submaps; the live map is drawn again around the
  // robot at once and the rest later: once all is drawn it is, cell for
  // cell, the map every scan gives at the optimized poses (redraw_shift 0:
  // every submap that moved is drawn again).
  const MapperOptions o = twoLapOptions(0.0);
  Mapper m(o);
  size_t partial = 0;
  driveTwoLaps(m, [&] { partial += m.submapGraph().stale(); });
  std::printf("%zu optimizations, %zu renders, %zu scans mapped with parts stale\n",
              m.submapGraph().optimizations(), m.submapGraph().renders(), partial);
  ASSERT_GT(m.submapGraph().optimizations(), 0u);
  EXPECT_GT(partial, 0u) << "some scans mapped while parts were stale";
  m.refreshMap();
  EXPECT_FALSE(m.submapGraph().stale());
  expectEveryScanAtItsPose(m, o);  // nothing is stale by now
}

TEST(SubmapGraph, DrawStaleLeavesNoPartWhereTheSubmapsWere) {
  // What a published map needs after a correction: drawStale() draws every
  // part the live rebuild left (away from the robot), so the map is, cell
  // for cell, every scan drawn at the optimized poses (redraw_shift 0).
  const MapperOptions o = twoLapOptions(0.0);
  Mapper m(o);
  size_t drawn = 0;
  driveTwoLaps(m, [&] {
    if (!m.submapGraph().stale()) return;
    const uint64_t version = m.mapVersion();
    EXPECT_TRUE(m.drawStale());
    EXPECT_FALSE(m.submapGraph().stale());
    EXPECT_GT(m.mapVersion(), version);
    ++drawn;
  });
  ASSERT_GT(drawn, 0u) << "no correction left a part stale";
  EXPECT_FALSE(m.drawStale());
  expectEveryScanAtItsPose(m, o);
}

TEST(SubmapGraph, ARedrawDrawsAgainOnlyTheSubmapsThatMoved) {
  // A submap whose scans moved less than redraw_shift everywhere stays drawn
  // where it was (no scan of it drawn again); one that moved more is drawn
  // where the graph puts it, and the final map has each within 5 mm.
  const Laps all = driveLaps(0.0), some = driveLaps(0.025);
  std::printf(
      "%zu submaps, %zu optimizations; scans drawn again: %zu at redraw_shift 0, %zu at "
      "0.025 m; worst offset live %.4f m, final %.4f m\n",
      some.submaps, some.optimizations, all.scans_rendered, some.scans_rendered, some.worst_live,
      some.worst_final);
  ASSERT_GT(all.optimizations, 0u);
  EXPECT_GT(all.scans_rendered, 0u);
  EXPECT_LT(some.scans_rendered, all.scans_rendered);
  EXPECT_EQ(all.worst_live, 0.0) << "redraw_shift 0: every submap drawn where the graph has it";
  EXPECT_LE(some.worst_live, 0.025 + 1e-12);
  EXPECT_GT(some.worst_live, 0.0) << "some submap moved and was left where it was drawn";
  EXPECT_LE(some.worst_final, 0.005 + 1e-12);
}

namespace {
// The two laps with what a loop correction left stale drawn after each scan
// by `draw` (the map, whether it is stale), the trajectory and map out.
template <typename Draw>
std::pair<std::vector<TrajectoryEntry>, size_t> lapsDrawnBy(Mapper& m, Draw&& draw) {
  size_t corrections = 0;
  driveTwoLaps(m, [&] {
    if (!m.submapGraph().stale()) return;
    ++corrections;
    draw(m);
  });
  while (m.drawStalePart(2)) {
  }
  return {m.trajectory(), corrections};
}
void expectSamePath(const std::vector<TrajectoryEntry>& a, const std::vector<TrajectoryEntry>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].base_pose.x, b[i].base_pose.x) << i;
    ASSERT_EQ(a[i].base_pose.y, b[i].base_pose.y) << i;
    ASSERT_EQ(a[i].base_pose.theta, b[i].base_pose.theta) << i;
  }
}
}  // namespace

TEST(SubmapGraph, ARebuildDrawnInSquaresIsTheRebuildDrawnAtOnce) {
  // What an output draws with pauses for scans between (drawStalePart, two
  // tiles a side: many parts) ends, cell for cell, as drawStale() at once:
  // drawn in a row after a correction, and with the next scans mapped
  // between the parts (one part per scan); the scans register on the same
  // map, so the trajectories are the same bit for bit.
  const MapperOptions o = twoLapOptions(0.0);
  Mapper whole(o), parts(o), between(o);
  const auto [whole_path, corrections] = lapsDrawnBy(whole, [](Mapper& m) { m.drawStale(); });
  size_t drawn_in_a_row = 0, drawn_between = 0;
  const auto parts_path = lapsDrawnBy(parts, [&](Mapper& m) {
                            while (m.drawStalePart(2)) ++drawn_in_a_row;
                            EXPECT_FALSE(m.submapGraph().stale());
                          }).first;
  size_t stale_while_mapping = 0;
  const auto between_path = lapsDrawnBy(between, [&](Mapper& m) {
                              drawn_between += m.drawStalePart(2);
                              stale_while_mapping += m.submapGraph().stale();
                            }).first;
  std::printf("%zu corrections; %zu parts in a row, %zu between scans (%zu scans mapped then)\n",
              corrections, drawn_in_a_row, drawn_between, stale_while_mapping);
  ASSERT_GT(corrections, 0u);
  EXPECT_GT(drawn_in_a_row, 2 * corrections) << "a correction drawn in several parts";
  EXPECT_GT(stale_while_mapping, 0u) << "scans mapped between the parts";
  for (const Mapper* m : {&parts, &between}) {
    EXPECT_FALSE(m->submapGraph().stale());
    EXPECT_EQ(m->map().tileCount(), whole.map().tileCount());
    expectSameMap(m->map(), whole.map());
  }
  expectSamePath(parts_path, whole_path);
  expectSamePath(between_path, whole_path);
  // And the map is every scan drawn at the optimized poses.
  expectEveryScanAtItsPose(between, o);
}

namespace {
// Whether `a` and `b` differ in a cell of FuzzyGrid tile (tx, ty).
bool tileDiffers(const FuzzyGrid& a, const FuzzyGrid& b, int tx, int ty) {
  const int n = FuzzyGrid::kTileSize;
  for (int iy = ty * n; iy < (ty + 1) * n; ++iy)
    for (int ix = tx * n; ix < (tx + 1) * n; ++ix) {
      if (a.known(ix, iy) != b.known(ix, iy)) return true;
      if (!a.known(ix, iy)) continue;
      const auto p = *a.cell(ix, iy), q = *b.cell(ix, iy);
      if (p.occ_peak != q.occ_peak || p.space_peak != q.space_peak ||
          p.occ_evidence != q.occ_evidence || p.space_evidence != q.space_evidence)
        return true;
    }
  return false;
}
// A box (m) inside tile (tx, ty), a cell off its borders.
Box insideTile(int tx, int ty, double res) {
  const int n = FuzzyGrid::kTileSize;
  Box b;
  b.add((tx * n + 1) * res, (ty * n + 1) * res);
  b.add(((tx + 1) * n - 1) * res, ((ty + 1) * n - 1) * res);
  return b;
}
}  // namespace

TEST(SubmapGraph, ALiveRebuildDrawsTheTilesAskedForAndNoMore) {
  // After a correction renderNear() draws the tiles of the box a scan needs
  // as the whole rebuild draws them, and no margin around them: a stale tile
  // two tiles away stays stale. A box that parts drawn since the correction
  // hold together is not drawn again. The mapping is the same bit for bit.
  const MapperOptions o = twoLapOptions(0.0);
  const double res = o.local_map.resolution;
  // The reference: all that is stale drawn after each scan; the map at the
  // first scan that leaves parts stale.
  Mapper whole(o);
  size_t scans = 0, first_stale = 0;
  std::optional<FuzzyGrid> drawn;
  driveTwoLaps(whole, [&] {
    ++scans;
    if (!drawn && whole.submapGraph().stale()) {
      first_stale = scans;
      whole.drawStale();
      drawn = whole.map().copy();
    }
    whole.drawStale();
  });
  ASSERT_TRUE(drawn) << "no correction left a part stale";
  Mapper live(o);
  bool checked = false;
  scans = 0;
  driveTwoLaps(live, [&] {
    if (++scans != first_stale) return;
    ASSERT_TRUE(live.submapGraph().stale());
    // A stale tile T, and the nearest stale tile U two or more tiles from it.
    std::vector<std::pair<int, int>> stale;
    live.map().forEachTile([&](int tx, int ty) {
      if (tileDiffers(live.map(), *drawn, tx, ty)) stale.emplace_back(tx, ty);
    });
    std::sort(stale.begin(), stale.end());
    std::optional<std::pair<std::pair<int, int>, std::pair<int, int>>> tu;
    int nearest = std::numeric_limits<int>::max();
    for (const auto& a : stale)
      for (const auto& b : stale) {
        const int d = std::max(std::abs(a.first - b.first), std::abs(a.second - b.second));
        if (d >= 2 && d < nearest) nearest = d, tu = {a, b};
      }
    std::printf("%zu stale tiles, T and U %d tiles apart\n", stale.size(), nearest);
    ASSERT_TRUE(tu) << "no two stale tiles apart";
    const auto [t, u] = *tu;
    auto& graph = const_cast<SubmapGraph&>(live.submapGraph());
    auto& map = const_cast<FuzzyGrid&>(live.map());
    EXPECT_TRUE(graph.renderNear(map, insideTile(t.first, t.second, res)));
    EXPECT_FALSE(tileDiffers(map, *drawn, t.first, t.second)) << "T drawn as the whole rebuild";
    EXPECT_TRUE(tileDiffers(map, *drawn, u.first, u.second)) << "U left stale: no margin";
    EXPECT_FALSE(graph.renderNear(map, insideTile(t.first, t.second, res))) << "T is drawn";
    // T and its right neighbour V, each drawn alone, hold a box over both.
    graph.renderNear(map, insideTile(t.first + 1, t.second, res));
    Box tv = insideTile(t.first, t.second, res);
    tv.add(insideTile(t.first + 1, t.second, res));
    EXPECT_FALSE(graph.renderNear(map, tv)) << "two parts hold T and V";
    EXPECT_FALSE(tileDiffers(map, *drawn, t.first + 1, t.second)) << "V drawn";
    checked = true;
  });
  ASSERT_TRUE(checked);
  live.refreshMap();
  whole.refreshMap();
  expectSamePath(live.trajectory(), whole.trajectory());
  expectSameMap(live.map(), whole.map());
}

TEST(FuzzyGrid, ACopyHoldsEveryCellOfTheOriginal) {
  // What an output converts away from the mapper (FuzzyGrid::copy).
  const MapperOptions o = twoLapOptions(0.0);
  Mapper m(o);
  driveTwoLaps(m, [] {});
  const FuzzyGrid c = m.map().copy();
  EXPECT_EQ(c.tileCount(), m.map().tileCount());
  EXPECT_EQ(c.resolution(), m.map().resolution());
  expectSameMap(c, m.map());
}
