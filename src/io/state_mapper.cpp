#include "fuzzy_slam/io/state_mapper.h"

#include <cmath>
#include <stdexcept>

#include "fuzzy_slam/io/mapper_params.h"
#include "fuzzy_slam/io/state_options.h"
#include "fuzzy_slam/parameter_table.h"

namespace fuzzy_slam {
namespace io {
namespace {

// Values are stored as they are in memory (a pose's angle as kept, not
// normalized again): a resumed run continues from the same bits.
void put(StateWriter& w, const Pose2D& p) {
  w.f64(p.x), w.f64(p.y), w.f64(p.theta);
}
Pose2D getPose(StateReader& r) {
  Pose2D p;
  p.x = r.f64(), p.y = r.f64(), p.theta = r.f64();
  return p;
}
void put(StateWriter& w, const std::optional<Pose2D>& p) {
  w.u8(p ? 1 : 0);
  if (p) put(w, *p);
}
std::optional<Pose2D> getOptionalPose(StateReader& r) {
  if (!r.u8()) return std::nullopt;
  return getPose(r);
}
void put(StateWriter& w, const std::optional<double>& v) {
  w.u8(v ? 1 : 0);
  if (v) w.f64(*v);
}
std::optional<double> getOptionalReal(StateReader& r) {
  if (!r.u8()) return std::nullopt;
  return r.f64();
}
void put(StateWriter& w, const MotionSince& m) {
  w.f64(m.path), w.f64(m.turned);
}
MotionSince getMotion(StateReader& r) {
  MotionSince m;
  m.path = r.f64(), m.turned = r.f64();
  return m;
}
void put(StateWriter& w, const Box& b) {
  w.f64(b.x0), w.f64(b.y0), w.f64(b.x1), w.f64(b.y1);
}
Box getBox(StateReader& r) {
  Box b;
  b.x0 = r.f64(), b.y0 = r.f64(), b.x1 = r.f64(), b.y1 = r.f64();
  return b;
}
size_t getSize(StateReader& r) {
  return static_cast<size_t>(r.u64());
}
// An enum's value, checked against its number of values.
template <typename E>
E getEnum(StateReader& r, unsigned count, const char* what) {
  const unsigned v = r.u8();
  if (v >= count)
    throw std::invalid_argument(std::string("unknown ") + what + " " + std::to_string(v));
  return static_cast<E>(v);
}

void put(StateWriter& w, const QualityFigures& f) {
  for (size_t v :
       {f.registrations, f.failed, f.weak, f.implausible, f.refused, f.reacquired, f.reanchored})
    w.u64(v);
}
QualityFigures getFigures(StateReader& r) {
  QualityFigures f;
  for (size_t* v : {&f.registrations, &f.failed, &f.weak, &f.implausible, &f.refused, &f.reacquired,
                    &f.reanchored})
    *v = getSize(r);
  return f;
}

// --- tracking
StateSection trackingSection(const Mapper& mapper) {
  const MapperTracking t = mapper.tracking();
  StateWriter w;
  put(w, t.last_stamp);
  put(w, t.last_update_pose);
  w.f64(t.update_distance);
  w.u64(t.integrated), w.u64(t.failures), w.u64(t.consecutive_failures);
  put(w, t.since_placed);
  w.u64(t.scans_since_placed);
  put(w, t.odometry_so_far);
  w.u64(t.stretch.size());
  for (const OdometryStretch::Placed& p : t.stretch)
    put(w, p.so_far), put(w, p.estimate), put(w, p.odom);
  put(w, t.motion_odom);
  put(w, t.last_placed_stamp);
  w.u64(t.quality.window.size());
  for (const RegistrationOutcome& o : t.quality.window) {
    w.u8(static_cast<uint8_t>(o.registered | o.implausible << 1 | o.refused << 2 |
                              o.reacquired << 3 | o.reanchored << 4));
    w.f64(o.score);
  }
  put(w, t.quality.recent);
  put(w, t.quality.total);
  w.u8(static_cast<uint8_t>(t.quality.worst.verdict));
  w.str(t.quality.worst.reason);
  put(w, t.quality.worst.figures);
  w.f64(t.quality.worst_severity);
  w.u8(t.dead_reckoning ? 1 : 0);
  w.u64(t.dead_reckoned_since), w.u64(t.dead_reckoned);
  w.u64(t.scan_count), w.u64(t.map_version);
  w.u8(t.finished ? 1 : 0);
  const MotionPredictor::State& p = t.predictor;
  w.u8(p.has_last ? 1 : 0);
  w.f64(p.last_stamp);
  put(w, p.last_estimate);
  put(w, p.last_odom);
  put(w, p.velocity);
  w.f64(p.cmd_v), w.f64(p.cmd_w);
  return {"tracking", w.take()};
}

MapperTracking readTracking(const StateFile& file) {
  StateReader r(file, "tracking");
  MapperTracking t;
  t.last_stamp = getOptionalReal(r);
  t.last_update_pose = getOptionalPose(r);
  t.update_distance = r.f64();
  t.integrated = getSize(r), t.failures = getSize(r), t.consecutive_failures = getSize(r);
  t.since_placed = getMotion(r);
  t.scans_since_placed = getSize(r);
  t.odometry_so_far = getMotion(r);
  for (size_t n = r.count(64), i = 0; i < n; ++i) {
    OdometryStretch::Placed p;
    p.so_far = getMotion(r);
    p.estimate = getPose(r);
    p.odom = getPose(r);
    t.stretch.push_back(p);
  }
  t.motion_odom = getOptionalPose(r);
  t.last_placed_stamp = getOptionalReal(r);
  for (size_t n = r.count(9), i = 0; i < n; ++i) {
    const uint8_t f = r.u8();
    RegistrationOutcome o;
    o.registered = f & 1, o.implausible = f & 2, o.refused = f & 4;
    o.reacquired = f & 8, o.reanchored = f & 16;
    o.score = r.f64();
    t.quality.window.push_back(o);
  }
  t.quality.recent = getFigures(r);
  t.quality.total = getFigures(r);
  t.quality.worst.verdict = getEnum<QualityVerdict>(r, 3, "quality verdict");
  t.quality.worst.reason = r.str();
  t.quality.worst.figures = getFigures(r);
  t.quality.worst_severity = r.f64();
  t.dead_reckoning = r.u8() != 0;
  t.dead_reckoned_since = getSize(r), t.dead_reckoned = getSize(r);
  t.scan_count = r.u64(), t.map_version = r.u64();
  t.finished = r.u8() != 0;
  MotionPredictor::State& p = t.predictor;
  p.has_last = r.u8() != 0;
  p.last_stamp = r.f64();
  p.last_estimate = getPose(r);
  p.last_odom = getOptionalPose(r);
  p.velocity = getPose(r);
  p.cmd_v = r.f64(), p.cmd_w = r.f64();
  r.expectEnd();
  return t;
}

// --- trajectory
StateSection trajectorySection(const Mapper& mapper) {
  StateWriter w;
  w.u64(mapper.trajectory().size());
  for (const TrajectoryEntry& e : mapper.trajectory()) {
    w.f64(e.stamp);
    put(w, e.laser_pose);
    put(w, e.base_pose);
    w.f64(e.score);
  }
  return {"trajectory", w.take()};
}

std::vector<TrajectoryEntry> readTrajectory(const StateFile& file) {
  StateReader r(file, "trajectory");
  std::vector<TrajectoryEntry> out(r.count(64));
  for (TrajectoryEntry& e : out) {
    e.stamp = r.f64();
    e.laser_pose = getPose(r);
    e.base_pose = getPose(r);
    e.score = r.f64();
  }
  r.expectEnd();
  return out;
}

// --- pose graph
StateSection poseGraphSection(const PoseGraph& g) {
  StateWriter w;
  w.u64(g.nodes().size());
  for (const Pose2D& n : g.nodes()) put(w, n);
  w.u64(g.edges().size());
  for (const PoseGraphEdge& e : g.edges()) {
    w.u64(e.from), w.u64(e.to);
    put(w, e.measurement);
    for (int i = 0; i < 9; ++i) w.f64(e.information(i / 3, i % 3));
    w.u8(static_cast<uint8_t>(e.kind));
    w.f64(e.weight);
  }
  return {"pose_graph", w.take()};
}

PoseGraph readPoseGraph(const StateFile& file) {
  StateReader r(file, "pose_graph");
  PoseGraph g;
  for (size_t n = r.count(24), i = 0; i < n; ++i) g.addNode(getPose(r));
  for (size_t n = r.count(121), i = 0; i < n; ++i) {
    PoseGraphEdge e;
    e.from = getSize(r), e.to = getSize(r);
    e.measurement = getPose(r);
    for (int k = 0; k < 9; ++k) e.information(k / 3, k % 3) = r.f64();
    e.kind = getEnum<EdgeKind>(r, 2, "edge kind");
    e.weight = r.f64();
    if (e.from >= g.nodes().size() || e.to >= g.nodes().size())
      throw std::invalid_argument(
          "edge " + std::to_string(i) + " names node " + std::to_string(std::max(e.from, e.to)) +
          ", which does not exist (" + std::to_string(g.nodes().size()) + " nodes)");
    g.addEdge(e);
  }
  r.expectEnd();
  return g;
}

// --- a kept scan (CompactScan::Stored)
void put(StateWriter& w, const CompactScan& cs) {
  const CompactScan::Stored st = cs.stored();
  put(w, st.laser_pose);
  w.f64(st.angle_min), w.f64(st.angle_increment), w.f64(st.range_min), w.f64(st.range_max);
  w.u8(static_cast<uint8_t>(st.mm_per_step));
  w.u16s(st.ranges);
}
constexpr size_t kScanBytes = 24 + 32 + 1 + 8;  // the least a kept scan takes
CompactScan getScan(StateReader& r) {
  CompactScan::Stored st;
  st.laser_pose = getPose(r);
  st.angle_min = r.f64(), st.angle_increment = r.f64();
  st.range_min = r.f64(), st.range_max = r.f64();
  st.mm_per_step = r.u8();
  st.ranges = r.u16s();
  return CompactScan(std::move(st));
}

// --- submaps
StateSection submapsSection(const SubmapGraph& graph) {
  StateWriter w;
  w.u64(graph.submaps().size());
  for (const Submap& s : graph.submaps()) {
    w.u64(s.node);
    put(w, s.origin);
    put(w, s.correction);
    put(w, s.rendered_correction);
    w.u64(s.scans.size());
    for (const CompactScan& cs : s.scans) put(w, cs);
    for (const Box& b : s.footprints) put(w, b);
    put(w, s.extent);
    w.u8(s.layer.empty() ? 0 : 1);  // drawn again from the scans on load
    w.f64(s.layer_reach);
    w.u64(s.layer_holder);
    w.u64(s.first_scan);
    w.f64(s.first_stamp), w.f64(s.path_start), w.f64(s.path_end), w.f64(s.turned);
  }
  return {"submaps", w.take()};
}

std::vector<Submap> readSubmaps(const StateFile& file, std::vector<size_t>& layers_to_draw) {
  StateReader r(file, "submaps");
  std::vector<Submap> out(r.count(100));
  for (Submap& s : out) {
    s.node = getSize(r);
    s.origin = getPose(r);
    s.correction = getPose(r);
    s.rendered_correction = getPose(r);
    const size_t scans = r.count(kScanBytes);
    s.scans.reserve(scans);
    for (size_t i = 0; i < scans; ++i) s.scans.push_back(getScan(r));
    s.footprints.resize(scans);
    for (Box& b : s.footprints) b = getBox(r);
    s.extent = getBox(r);
    if (r.u8()) layers_to_draw.push_back(static_cast<size_t>(&s - out.data()));
    s.layer_reach = r.f64();
    s.layer_holder = getSize(r);
    s.first_scan = getSize(r);
    s.first_stamp = r.f64(), s.path_start = r.f64(), s.path_end = r.f64(), s.turned = r.f64();
  }
  r.expectEnd();
  return out;
}

// --- loops
void put(StateWriter& w, const LoopMatch& m) {
  w.u8(m.accepted ? 1 : 0);
  w.str(m.reason);
  put(w, m.pose);
  w.f64(m.score), w.f64(m.overlap), w.f64(m.second_score);
  put(w, m.second_pose);
  for (double c : m.cov) w.f64(c);
  w.i32(m.evaluations);
  w.f64(m.window.xy), w.f64(m.window.theta);
  w.u8(m.window.covers_uncertainty ? 1 : 0);
}
LoopMatch getMatch(StateReader& r) {
  LoopMatch m;
  m.accepted = r.u8() != 0;
  m.reason = r.str();
  m.pose = getPose(r);
  m.score = r.f64(), m.overlap = r.f64(), m.second_score = r.f64();
  m.second_pose = getPose(r);
  for (double& c : m.cov) c = r.f64();
  m.evaluations = r.i32();
  m.window.xy = r.f64(), m.window.theta = r.f64();
  m.window.covers_uncertainty = r.u8() != 0;
  return m;
}

StateSection loopsSection(const SubmapGraph& graph) {
  StateWriter w;
  w.u64(graph.loopCandidates().size());
  for (const LoopCandidate& c : graph.loopCandidates()) {
    w.f64(c.stamp);
    w.u64(c.query_submap), w.u64(c.target_submap);
    w.u8(c.accepted ? 1 : 0);
    w.str(c.reason);
    put(w, c.predicted);
    put(w, c.match);
    put(w, c.edge);
    w.f64(c.query_anchor_stamp), w.f64(c.target_anchor_stamp);
  }
  return {"loops", w.take()};
}

std::vector<LoopCandidate> readLoops(const StateFile& file) {
  StateReader r(file, "loops");
  std::vector<LoopCandidate> out(r.count(100));
  for (LoopCandidate& c : out) {
    c.stamp = r.f64();
    c.query_submap = getSize(r), c.target_submap = getSize(r);
    c.accepted = r.u8() != 0;
    c.reason = r.str();
    c.predicted = getPose(r);
    c.match = getMatch(r);
    c.edge = getPose(r);
    c.query_anchor_stamp = r.f64(), c.target_anchor_stamp = r.f64();
  }
  r.expectEnd();
  return out;
}

// The loop log entries held for agreement (LoopConsistency); a file
// without this section holds none.
StateSection pendingLoopsSection(const SubmapGraph& graph) {
  StateWriter w;
  w.u64(graph.pendingLoops().size());
  for (const LoopConsistency::Pending& p : graph.pendingLoops()) w.u64(p.id);
  return {"pending_loops", w.take()};
}

std::vector<size_t> readPendingLoops(const StateFile& file) {
  if (!file.has("pending_loops")) return {};
  StateReader r(file, "pending_loops");
  std::vector<size_t> out(r.count(8));
  for (size_t& k : out) k = getSize(r);
  r.expectEnd();
  return out;
}

// The open submap's registration covariances, its next sequential edge's
// (RegistrationSpread); a file without this section holds none.
StateSection openRegistrationSection(const SubmapGraph& graph) {
  StateWriter w;
  const RegistrationSpread& r = graph.openSpread();
  w.u64(r.count);
  for (int i = 0; i < 9; ++i) w.f64(r.sum(i / 3, i % 3));
  for (int i = 0; i < 9; ++i) w.f64(r.last(i / 3, i % 3));
  return {"open_registration", w.take()};
}

RegistrationSpread readOpenRegistration(const StateFile& file) {
  RegistrationSpread out;
  if (!file.has("open_registration")) return out;
  StateReader r(file, "open_registration");
  out.count = getSize(r);
  for (int i = 0; i < 9; ++i) out.sum(i / 3, i % 3) = r.f64();
  for (int i = 0; i < 9; ++i) out.last(i / 3, i % 3) = r.f64();
  r.expectEnd();
  return out;
}

// --- path
StateSection pathSection(const SubmapGraph& graph) {
  StateWriter w;
  w.u64(graph.gridFrameBase().size());
  for (size_t i = 0; i < graph.gridFrameBase().size(); ++i) {
    w.u64(graph.entrySubmap()[i]);
    put(w, graph.gridFrameBase()[i]);
  }
  w.u64(graph.openPoints().size());
  for (const WeightedPoint& p : graph.openPoints()) w.f64(p.p.x), w.f64(p.p.y), w.f32(p.w);
  w.f64(graph.pathLength());
  w.u64(graph.optimizations()), w.u64(graph.renders());
  w.f64(graph.loopSearchSeconds());
  w.f64(graph.reach());
  return {"path", w.take()};
}

void readPath(const StateFile& file, SubmapGraph::State& s) {
  StateReader r(file, "path");
  const size_t n = r.count(32);
  s.entry_submap.resize(n);
  s.grid_frame_base.resize(n);
  for (size_t i = 0; i < n; ++i) {
    s.entry_submap[i] = getSize(r);
    s.grid_frame_base[i] = getPose(r);
  }
  s.open_points.resize(r.count(20));
  for (WeightedPoint& p : s.open_points) p.p.x = r.f64(), p.p.y = r.f64(), p.w = r.f32();
  s.path_length = r.f64();
  s.optimizations = getSize(r), s.renders = getSize(r);
  s.loop_search_seconds = r.f64();
  s.reach = r.f64();
  r.expectEnd();
}

// --- the kept scans (loop closure off)
StateSection scansSection(const std::vector<CompactScan>& scans) {
  StateWriter w;
  w.u64(scans.size());
  for (const CompactScan& cs : scans) put(w, cs);
  return {"scans", w.take()};
}

std::vector<CompactScan> readScans(const StateFile& file) {
  StateReader r(file, "scans");
  std::vector<CompactScan> out;
  const size_t n = r.count(kScanBytes);
  out.reserve(n);
  for (size_t i = 0; i < n; ++i) out.push_back(getScan(r));
  r.expectEnd();
  return out;
}

// --- a fuzzy grid, cell by cell (every field of FuzzyGrid::Cell)
constexpr int kTileCells = FuzzyGrid::kTileSize * FuzzyGrid::kTileSize;
constexpr size_t kCellBytes = 9 * 4 + 2;

StateSection gridSection(const std::string& name, const FuzzyGrid& grid) {
  StateWriter w;
  w.u64(grid.tileCount());
  grid.forEachTile([&](int tx, int ty) {
    w.i32(tx), w.i32(ty);
    for (int k = 0; k < kTileCells; ++k) {
      const int ix = tx * FuzzyGrid::kTileSize + (k % FuzzyGrid::kTileSize);
      const int iy = ty * FuzzyGrid::kTileSize + (k / FuzzyGrid::kTileSize);
      const FuzzyGrid::Cell c = *grid.cell(ix, iy);
      for (float v : {c.occ_peak, c.space_peak, c.occ_evidence, c.space_evidence, c.occ_count,
                      c.occ_mean, c.hit_w, c.hit_x, c.hit_y})
        w.f32(v);
      w.u8(c.hits), w.u8(c.passes);
    }
  });
  return {name, w.take()};
}

void readGrid(const StateFile& file, const std::string& name, FuzzyGrid& grid) {
  StateReader r(file, name);
  for (size_t n = r.count(8 + kTileCells * kCellBytes), i = 0; i < n; ++i) {
    const int tx = r.i32(), ty = r.i32();
    if (grid.hasTile(tx, ty))
      throw std::invalid_argument("tile (" + std::to_string(tx) + ", " + std::to_string(ty) +
                                  ") twice");
    for (int k = 0; k < kTileCells; ++k) {
      FuzzyGrid::Cell c;
      for (float* v : {&c.occ_peak, &c.space_peak, &c.occ_evidence, &c.space_evidence, &c.occ_count,
                       &c.occ_mean, &c.hit_w, &c.hit_x, &c.hit_y})
        *v = r.f32();
      c.hits = r.u8(), c.passes = r.u8();
      grid.setCell(tx * FuzzyGrid::kTileSize + (k % FuzzyGrid::kTileSize),
                   ty * FuzzyGrid::kTileSize + (k / FuzzyGrid::kTileSize), c);
    }
  }
  r.expectEnd();
}

}  // namespace

std::vector<StateSection> mapperSections(const Mapper& mapper) {
  const SubmapGraph& graph = mapper.submapGraph();
  std::vector<StateSection> out;
  out.push_back(optionsSection(mapper.options()));
  out.push_back(trackingSection(mapper));
  out.push_back(trajectorySection(mapper));
  out.push_back(poseGraphSection(graph.poseGraph()));
  out.push_back(submapsSection(graph));
  out.push_back(loopsSection(graph));
  out.push_back(pendingLoopsSection(graph));
  out.push_back(openRegistrationSection(graph));
  out.push_back(pathSection(graph));
  // The map is drawn on load from the kept scans: the submaps' (loop
  // closure) or these.
  out.push_back(scansSection(mapper.keptScans()));
  out.push_back(gridSection("previous", mapper.previousScanMap()));
  return out;
}

void saveMapperState(const std::string& path, Mapper& mapper) {
  mapper.settle();
  writeStateFile(path, mapperSections(mapper));
}

std::unique_ptr<Mapper> mapperFromState(const StateFile& file, const MapperOptions* run) {
  MapperOptions options = optionsFromState(file);         // names the file itself
  if (run) options.relocalization = run->relocalization;  // the run's (runChooses)
  std::string section;
  try {
    MapperState s{MapperTracking(),
                  {},
                  SubmapGraph::State(),
                  {},
                  FuzzyGrid(options.local_map.resolution, options.unknown_level,
                            hitPositionsFor(options.registration))};
    section = "tracking";
    s.tracking = readTracking(file);
    section = "trajectory";
    s.trajectory = readTrajectory(file);
    section = "pose_graph";
    s.graph.graph = readPoseGraph(file);
    section = "submaps";
    s.graph.submaps = readSubmaps(file, s.graph.layers_to_draw);
    section = "loops";
    s.graph.loop_log = readLoops(file);
    section = "pending_loops";
    s.graph.pending_loops = readPendingLoops(file);
    section = "open_registration";
    s.graph.open_spread = readOpenRegistration(file);
    section = "path";
    readPath(file, s.graph);
    section = "scans";
    s.scans = readScans(file);
    section = "previous";
    readGrid(file, "previous", s.previous);
    section.clear();
    auto mapper = std::make_unique<Mapper>(options);
    mapper->restore(std::move(s));
    return mapper;
  } catch (const StateFileError&) {
    throw;
  } catch (const std::exception& e) {
    if (!section.empty())
      throw StateFileError(file.path + ": section '" + section + "': " + e.what());
    throw StateFileError(file.path + ": sections disagree: " + e.what());
  }
}

std::unique_ptr<Mapper> loadMapperState(const std::string& path, const MapperOptions* run) {
  return mapperFromState(readStateFile(path), run);
}

bool runChooses(const std::string& parameter) {
  return parameter == "mapper/mode" || parameter.rfind("relocalization/", 0) == 0;
}

void startFromState(Mapper& mapper, MapperMode mode, const std::optional<Pose2D>& start) {
  if (mode == MapperMode::Localization)
    mapper.startLocalization();
  else if (start)
    mapper.resumeAt(*start);
  else
    mapper.resumeByRelocalization();
}

std::vector<std::string> optionDifferences(const MapperOptions& saved,
                                           const MapperOptions& requested) {
  std::vector<std::string> out;
  for (const MapperParameter& p : mapperParameters()) {
    if (runChooses(p.name)) continue;
    const std::string a = paramText(p, saved), b = paramText(p, requested);
    if (a != b) out.push_back(p.name + ": " + a + " (state) vs " + b + " (requested)");
  }
  return out;
}

}  // namespace io
}  // namespace fuzzy_slam
