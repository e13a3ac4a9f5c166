#include "fuzzy_slam/submap_graph.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <ctime>
#include <limits>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <utility>

#include "fuzzy_slam/tile_mask.h"

namespace fuzzy_slam {

SubmapGraph::SubmapGraph(const LoopClosureOptions& options, const RegistrationOptions& fine,
                         const LocalMapBuilder& builder, double unknown_level, uint64_t seed)
    : options_(options),
      fine_(fine),
      builder_(builder),
      seed_(seed),
      consistency_(options),
      open_layer_(fine.match_layer),
      target_(builder.options().resolution, unknown_level) {}

void SubmapGraph::clear() {
  target_holder_ = SIZE_MAX;
  submaps_.clear();
  graph_.clear();
  loop_log_.clear();
  consistency_.clear();
  open_layer_.clear();
  open_points_.clear();
  open_spread_.clear();
  grid_frame_base_.clear();
  entry_submap_.clear();
  path_length_ = 0.0;
  optimizations_ = renders_ = scans_rendered_ = 0;
  stale_.clear();
  pending_ = false;
  reach_ = 0.0;
  marks_ = 0;
  forgetParts();
  ++version_;
}

void SubmapGraph::extendPath(const Pose2D& from, const Pose2D& to) {
  const Pose2D d = from.between(to);
  path_length_ += d.norm();
  if (!submaps_.empty()) submaps_.back().turned += std::abs(d.theta);
}

bool SubmapGraph::submapDue(bool dead_reckoned) const {
  if (submaps_.empty()) return true;
  const Submap& s = submaps_.back();
  return !dead_reckoned && (path_length_ - s.path_start >= options_.submap_distance ||
                            s.turned >= options_.submap_angle);
}

bool SubmapGraph::startSubmap(const Pose2D& base, double stamp, size_t entry) {
  const size_t node = graph_.addNode(base);
  bool moved = false;
  Pose2D anchor = base;
  if (!submaps_.empty()) {
    Submap& prev = submaps_.back();
    prev.path_end = path_length_;
    PoseGraphEdge e;
    e.from = prev.node;
    e.to = node;
    // The motion the scan-to-map poses give (Decisions: sequential edges, in
    // bench/RESULTS.md).
    e.measurement = prev.anchor().between(base);
    e.information = sequentialInformation(
        e.measurement, options_,
        open_spread_.covariance(options_.sequential_registration_accumulation, base.theta));
    graph_.addEdge(e);
    moved = closeSubmap(submaps_.size() - 1, stamp);
    if (moved) anchor = graph_.nodes()[node];
  }
  // The new submap's grid frame is the map frame as it is now.
  Submap s;
  s.node = node;
  s.origin = anchor;
  s.first_scan = entry;
  s.first_stamp = stamp;
  s.path_start = s.path_end = path_length_;
  submaps_.push_back(std::move(s));
  open_layer_.clear();
  open_points_.clear();
  open_spread_.clear();
  ++version_;
  return moved;
}

void SubmapGraph::addEntry(const Pose2D& base) {
  grid_frame_base_.push_back(base);
  entry_submap_.push_back(submaps_.size() - 1);
}

void SubmapGraph::addRegistration(const double laser_cov[9], const Pose2D& base,
                                  const Pose2D& sensor) {
  open_spread_.add(laser_cov, base, sensor);
}

Pose2D SubmapGraph::correctedBase(size_t entry) const {
  return submaps_[entry_submap_[entry]].correction.compose(grid_frame_base_[entry]);
}

void SubmapGraph::addScan(const Scan& scan, const Pose2D& laser_pose, const LocalFuzzyMap& local,
                          const std::vector<WeightedPoint>& points) {
  // The open submap's grid frame is the map frame: the local map goes in as
  // it is.
  Submap& cur = submaps_.back();
  cur.scans.emplace_back(scan, laser_pose);
  // Where the scan writes: its local map's tiles.
  Box foot;
  const double lt = LocalFuzzyMap::kTileSize * local.resolution;
  local.forEachTile([&](int tx, int ty, const LocalCell*) {
    foot.add(tx * lt, ty * lt);
    foot.add((tx + 1) * lt, (ty + 1) * lt);
  });
  cur.footprints.push_back(foot);
  cur.extent.add(foot);
  if (!foot.empty())
    reach_ = std::max({reach_, std::abs(foot.x0 - laser_pose.x), std::abs(foot.x1 - laser_pose.x),
                       std::abs(foot.y0 - laser_pose.y), std::abs(foot.y1 - laser_pose.y)});
  open_layer_.integrate(local);
  const Pose2D rel = cur.origin.between(laser_pose);
  for (const WeightedPoint& wp : points) open_points_.push_back({rel.transform(wp.p), wp.w});
}

bool SubmapGraph::finish(double stamp) {
  if (submaps_.empty()) return false;
  submaps_.back().path_end = path_length_;
  return closeSubmap(submaps_.size() - 1, stamp);
}

std::vector<LoopTarget> SubmapGraph::selectLoopCandidates(size_t query) const {
  std::vector<SubmapPlace> places;
  places.reserve(query + 1);
  for (size_t j = 0; j <= query; ++j) {
    const Submap& t = submaps_[j];
    places.push_back(
        {t.node, t.anchor(), t.path_start, t.path_end, !t.layer.empty(), t.layer_holder});
  }
  return chooseLoopTargets(places, query, graph_, options_);
}

namespace {
// CPU seconds of this thread (the loop search's own cost, apart from the rest).
double threadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}
}  // namespace

namespace {
// The reason a held candidate's log entry carries while it waits.
const char kPending[] = "pending: ";
}  // namespace

LoopConsistency::Pending SubmapGraph::pendingOf(size_t logged) const {
  const LoopCandidate& c = loop_log_[logged];
  LoopConsistency::Pending p;
  p.id = logged;
  p.query_submap = c.query_submap;
  p.loop.query_node = submaps_[c.query_submap].node;
  p.loop.target_node = submaps_[c.target_submap].node;
  p.loop.edge = c.edge;
  p.loop.cov = loopInformation(c.match.cov, options_).inverse();
  return p;
}

std::vector<size_t> SubmapGraph::detectLoops(size_t query, double stamp, std::vector<int>& ties) {
  const Submap& q = submaps_[query];
  const Pose2D qa = q.anchor();
  const double cpu0 = threadCpuSeconds();
  // The wide search lets the weak band through (consistency_ holds it); a
  // tracked loop, accepted without the ambiguity check, needs min_score.
  LoopClosureOptions weak = options_;
  weak.min_score = loopScoreFloor(options_);
  const LoopDetector detector(weak, fine_), tracker(options_, fine_);
  for (const size_t k : consistency_.expire(query))
    loop_log_[k].reason = "expired: no other loop agreed with it within consistency_submaps";
  std::vector<size_t> added;  // log entries, in the order their edges were added
  auto addEdge = [&](size_t logged) {
    const LoopCandidate& c = loop_log_[logged];
    PoseGraphEdge e;
    e.from = submaps_[c.target_submap].node;
    e.to = submaps_[c.query_submap].node;
    e.measurement = c.edge;
    e.information = loopInformation(c.match.cov, options_);
    e.kind = EdgeKind::Loop;
    graph_.addEdge(e);
    added.push_back(logged);
    ties.push_back(-1);
  };
  for (const LoopTarget& target : selectLoopCandidates(query)) {
    const size_t j = target.submap;
    const Submap& t = submaps_[j];
    LoopCandidate c;
    c.stamp = stamp;
    c.query_submap = query;
    c.target_submap = j;
    c.predicted = t.correction.inverse().compose(qa);
    // Node k is submap k: a loop edge from near j into the previous submap
    // means the estimate is already consistent here.
    bool tracked = false;
    if (options_.track_neighbours >= 0 && query > 0)
      for (const PoseGraphEdge& e : graph_.edges())
        if (e.kind == EdgeKind::Loop && e.to == submaps_[query - 1].node &&
            std::abs(static_cast<long>(e.from) - static_cast<long>(t.node)) <=
                options_.track_neighbours)
          tracked = true;
    // Next to the target of a pending loop: searched where that loop puts
    // this submap (through the graph's chain from its query), in the fixed
    // window and with the ambiguity check (a corridor's lookalike tracked
    // there would agree with it), so that the two can agree.
    bool confirming = false, from_cut = false;
    if (!tracked && options_.track_neighbours >= 0)
      for (const LoopConsistency::Pending& p : consistency_.pending())
        if (std::abs(static_cast<long>(p.loop.target_node) - static_cast<long>(t.node)) <=
            options_.track_neighbours) {
          const std::vector<Pose2D>& n = graph_.nodes();
          const Pose2D via = n[p.loop.target_node]
                                 .compose(p.loop.edge)
                                 .compose(n[p.loop.query_node].between(n[q.node]));
          c.predicted = t.correction.inverse().compose(via);
          confirming = true;
          // Put where a loop of a cut window says, it is no surer than that loop.
          from_cut = !loop_log_[p.id].match.window.covers_uncertainty;
          break;
        }
    const uint64_t seed = seed_ * 1000003ULL + query * 1009ULL + j * 7ULL;
    if (target_holder_ != j) t.layer.expand(target_), target_holder_ = j;
    c.match = tracked ? tracker.track(open_points_, target_, c.predicted, seed, target.window)
              : confirming
                  ? detector.match(open_points_, target_, c.predicted, seed)
                  : detector.match(open_points_, target_, c.predicted, seed, target.window);
    if (from_cut) c.match.window.covers_uncertainty = false;
    c.accepted = c.match.accepted;
    c.reason = c.match.reason;
    c.edge = t.origin.between(c.match.pose);
    c.query_anchor_stamp = q.first_stamp;
    c.target_anchor_stamp = t.first_stamp;
    const size_t logged = loop_log_.size();
    loop_log_.push_back(std::move(c));
    ++version_;
    if (!loop_log_[logged].accepted) continue;
    // Pairwise consistency: the pending candidates this one agrees with are
    // accepted with it; one that must wait and finds none is held.
    const LoopConsistency::Pending mine = pendingOf(logged);
    const std::vector<size_t> agreeing = consistency_.takeAgreeing(graph_, mine.loop);
    LoopCandidate& lc = loop_log_[logged];
    if (agreeing.empty() && consistency_.mustWait(lc.match, lc.predicted)) {
      lc.accepted = false;
      lc.reason = std::string(kPending) +
                  (lc.match.score < options_.min_score   ? "weak score"
                   : !lc.match.window.covers_uncertainty ? "uncertainty beyond the largest window"
                                                         : "large correction") +
                  ", waits for another loop to agree";
      consistency_.hold(mine);
      continue;
    }
    addEdge(logged);
    for (const size_t k : agreeing) {
      loop_log_[k].accepted = true;
      loop_log_[k].reason = "accepted (agreed with the loop of submap " + std::to_string(query) +
                            " to submap " + std::to_string(j) + ")";
      addEdge(k);
    }
    if (agreeing.empty()) continue;
    loop_log_[logged].reason += " (agreed with a pending loop)";
    // A loop of a cut window stands only with the loops it agreed with.
    bool cut = !loop_log_[logged].match.window.covers_uncertainty;
    for (const size_t k : agreeing) cut = cut || !loop_log_[k].match.window.covers_uncertainty;
    if (cut)
      std::fill(ties.end() - static_cast<std::ptrdiff_t>(agreeing.size() + 1), ties.end(),
                static_cast<int>(logged));
  }
  loop_search_seconds_ += threadCpuSeconds() - cpu0;
  return added;
}

void SubmapGraph::keepLayer(size_t query) {
  if (target_holder_ == query) target_holder_ = SIZE_MAX;  // its layer is made again
  Submap& q = submaps_[query];
  q.layer_holder = query;
  MatchingLayer layer(open_layer_);
  const double tile = FuzzyGrid::kTileSize * builder_.options().resolution;
  auto centre = [&](int tx, int ty) { return Point2D{(tx + 0.5) * tile, (ty + 0.5) * tile}; };
  double reach = 0.0;
  layer.forEachTile([&](int tx, int ty, size_t) {
    const Point2D c = centre(tx, ty);
    reach = std::max(reach, std::hypot(c.x - q.origin.x, c.y - q.origin.y));
  });
  // The tiles of q's grid frame that older layers cover where the graph now
  // puts them (a tile counts where its centre lands), each with the newest
  // submap that covers it: the least drift between it and q (Decisions:
  // matching layers).
  std::unordered_map<int64_t, size_t> covered;
  auto key = [](int64_t tx, int64_t ty) { return (tx << 32) ^ static_cast<uint32_t>(ty); };
  const Pose2D qa = q.anchor();
  for (size_t j = 0; j < query && options_.layer_coverage < 1.0; ++j) {
    const Submap& t = submaps_[j];
    if (t.layer.empty()) continue;
    const Pose2D ta = t.anchor();
    if (std::hypot(ta.x - qa.x, ta.y - qa.y) > reach + t.layer_reach + tile) continue;
    const Pose2D to_q = q.correction.inverse().compose(t.correction);
    t.layer.forEachTile([&](int tx, int ty, size_t) {
      const Point2D c = to_q.transform(centre(tx, ty));
      covered[key(static_cast<int64_t>(std::floor(c.x / tile)),
                  static_cast<int64_t>(std::floor(c.y / tile)))] = j;
    });
  }
  size_t seen = 0, in = 0;
  std::unordered_map<size_t, size_t> by_holder;  // seen cells each older layer covers
  layer.forEachTile([&](int tx, int ty, size_t n) {
    seen += n;
    auto it = covered.find(key(tx, ty));
    if (it == covered.end()) return;
    in += n;
    by_holder[it->second] += n;
  });
  if (options_.layer_coverage < 1.0 && seen > 0 &&
      static_cast<double>(in) >= options_.layer_coverage * static_cast<double>(seen)) {
    // The older layer that covers most of it stands for it.
    size_t best = 0;
    for (const auto& [j, n] : by_holder)
      if (n > best || (n == best && j < q.layer_holder)) best = n, q.layer_holder = j;
    q.layer = MatchingLayer();
    q.layer_reach = 0.0;
    return;
  }
  q.layer = std::move(layer);
  q.layer_reach = reach;
}

bool SubmapGraph::closeSubmap(size_t query, double stamp) {
  // Its scans are all in: no room is kept for more.
  submaps_[query].scans.shrink_to_fit();
  submaps_[query].footprints.shrink_to_fit();
  keepLayer(query);
  const size_t first_edge = graph_.edges().size();
  // The k-th edge detectLoops added is the candidate of its k-th entry.
  std::vector<int> ties;
  const std::vector<size_t> added = detectLoops(query, stamp, ties);
  if (added.empty()) return false;
  const auto refused =
      graph_.optimizeRefusing(first_edge, options_.max_loop_chi2, options_.graph, ties);
  ++optimizations_;
  ++version_;
  for (const auto& r : refused) {
    LoopCandidate& c = loop_log_[added.at(r.index - first_edge)];
    c.accepted = false;
    c.reason = r.tied ? "refused with the loop it agreed with (inconsistent with the pose graph)"
                      : "inconsistent with the pose graph: chi2 " + std::to_string(r.chi2) +
                            " after the optimization, above max_loop_chi2";
  }
  if (refused.size() == added.size()) return false;  // the graph is as it was
  applyGraph();
  return true;
}

void SubmapGraph::applyGraph() {
  for (Submap& s : submaps_) s.correction = graph_.nodes()[s.node].compose(s.origin.inverse());
}

double SubmapGraph::staleness() const {
  double worst = 0.0;
  for (const Submap& s : submaps_) {
    const Pose2D a = s.correction.compose(s.origin), b = s.rendered_correction.compose(s.origin);
    worst = std::max(worst,
                     std::hypot(a.x - b.x, a.y - b.y) +
                         options_.rebuild_radius * std::abs(normalizeAngleDiff(a.theta - b.theta)));
  }
  return worst;
}

void SubmapGraph::render(FuzzyGrid& map) {
  map.clear();
  stale_.clear();
  for (Submap& s : submaps_) s.rendered_correction = s.correction, s.redraw = true;
  forgetParts();
  renderRegion(map, nullptr);
  for (Submap& s : submaps_) s.redraw = false;
  forgetParts();
  pending_ = false;
}

double SubmapGraph::drawnOffset(const Submap& s) {
  const Pose2D& a = s.correction;
  const Pose2D& b = s.rendered_correction;
  if (a.x == b.x && a.y == b.y && a.theta == b.theta) return 0.0;
  // A rigid motion's displacement is affine in the point: largest at a corner.
  Box e = s.extent;
  if (e.empty()) e.add(s.origin.x, s.origin.y);
  double worst = 0.0;
  for (int k = 0; k < 4; ++k) {
    const Point2D c{k & 1 ? e.x1 : e.x0, k & 2 ? e.y1 : e.y0};
    const Point2D p = a.transform(c), q = b.transform(c);
    worst = std::max(worst, std::hypot(p.x - q.x, p.y - q.y));
  }
  return worst;
}

void SubmapGraph::markMoved(const FuzzyGrid& map, double min_shift) {
  std::vector<Box> boxes;  // where moved submaps were drawn and are now
  Box all;
  ++marks_;
  drawn_.clear();  // a tile drawn before the mark may need drawing again
  for (Submap& s : submaps_) {
    if (drawnOffset(s) <= min_shift) continue;
    for (const Pose2D& c : {s.rendered_correction, s.correction}) {
      boxes.push_back(s.extent.moved(c));
      all.add(boxes.back());
    }
    s.rendered_correction = s.correction;
    s.redraw = true;
    s.redraw_mark = marks_;
  }
  if (boxes.empty()) return;
  const double tile = FuzzyGrid::kTileSize * map.resolution();
  map.forEachTile([&](int tx, int ty) {
    Box t;
    t.add(tx * tile, ty * tile);
    t.add((tx + 1) * tile, (ty + 1) * tile);
    if (!all.intersects(t)) return;
    for (const Box& b : boxes)
      if (b.intersects(t)) {
        stale_.insert(FuzzyGrid::tileKey(tx, ty));
        return;
      }
  });
  pending_ = true;
}

void SubmapGraph::forgetParts() {
  parts_.clear();
  drawn_.clear();
}

bool SubmapGraph::drawnSinceMark(const Box& b) const {
  for (const auto& [part, mark] : parts_)
    if (mark == marks_ && part.contains(b)) return true;
  return false;
}

bool SubmapGraph::renderNear(FuzzyGrid& map, const Box& need) {
  if (!pending_ || need.empty()) return false;
  // The tiles of `need` no part drawn since the mark holds (such a tile
  // holds every scan that reaches it), no more: what lies around is drawn
  // when a scan needs it, so no scan draws much beyond what it reads or
  // writes (a margin or all at once made the scan after a big correction
  // draw most of the map).
  const double tile = FuzzyGrid::kTileSize * map.resolution();
  auto tileOf = [tile](double v) { return static_cast<int>(std::floor(v / tile)); };
  TileRange left{std::numeric_limits<int>::max(), std::numeric_limits<int>::max(),
                 std::numeric_limits<int>::min(), std::numeric_limits<int>::min()};
  for (int ty = tileOf(need.y0); ty <= tileOf(need.y1); ++ty)
    for (int tx = tileOf(need.x0); tx <= tileOf(need.x1); ++tx)
      if (!drawn_.count(FuzzyGrid::tileKey(tx, ty)))
        left = {std::min(left.tx0, tx), std::min(left.ty0, ty), std::max(left.tx1, tx),
                std::max(left.ty1, ty)};
  if (left.tx0 > left.tx1) return false;
  renderRegion(map, &left);
  return true;
}

bool SubmapGraph::renderStale(FuzzyGrid& map) {
  if (!pending_) return false;
  renderRegion(map, nullptr);
  for (Submap& s : submaps_) s.redraw = false;
  forgetParts();
  pending_ = false;
  return true;
}

bool SubmapGraph::renderStalePart(FuzzyGrid& map, int part_tiles) {
  if (!pending_) return false;
  const int n = std::max(1, part_tiles);
  const double tile = FuzzyGrid::kTileSize * map.resolution();
  auto square = [n](int t) { return t >= 0 ? t / n : -((-t - 1) / n) - 1; };  // floor(t / n)
  auto range = [n](int sx, int sy) {
    return TileRange{sx * n, sy * n, sx * n + n - 1, sy * n + n - 1};
  };
  // The squares with stale tiles first (the lowest (row, column) of them),
  // then those a moved submap's scans reach (tiles they make where the map
  // had none), in (row, column) order.
  if (!stale_.empty()) {
    std::pair<int, int> first{std::numeric_limits<int>::max(), std::numeric_limits<int>::max()};
    for (const int64_t k : stale_) {
      const int tx = static_cast<int>(k >> 32), ty = static_cast<int32_t>(k & 0xffffffff);
      first = std::min(first, {square(ty), square(tx)});
    }
    const auto [sy, sx] = first;
    const TileRange r = range(sx, sy);
    renderRegion(map, &r);
    return true;
  }
  std::set<std::pair<int, int>> reached;
  for (const Submap& s : submaps_) {
    if (!s.redraw || s.extent.empty()) continue;
    const Box e = s.extent.moved(s.rendered_correction);
    const int sx0 = square(static_cast<int>(std::floor(e.x0 / tile)));
    const int sx1 = square(static_cast<int>(std::floor(e.x1 / tile)));
    const int sy0 = square(static_cast<int>(std::floor(e.y0 / tile)));
    const int sy1 = square(static_cast<int>(std::floor(e.y1 / tile)));
    for (int sy = sy0; sy <= sy1; ++sy)
      for (int sx = sx0; sx <= sx1; ++sx) reached.emplace(sy, sx);
  }
  for (const auto& [sy, sx] : reached) {
    const TileRange r = range(sx, sy);
    // Drawn since the last mark: nothing of it is left (and it is not drawn twice).
    if (drawnSinceMark(r.box(map.resolution())) || scansToDraw(&r, map.resolution()).empty())
      continue;
    renderRegion(map, &r);
    return true;
  }
  // Every square drawn: what renderStale() would still draw writes nothing.
  for (Submap& s : submaps_) s.redraw = false;
  forgetParts();
  pending_ = false;
  return false;
}

Box SubmapGraph::TileRange::box(double resolution) const {
  const double tile = FuzzyGrid::kTileSize * resolution;
  Box b;
  b.add(tx0 * tile, ty0 * tile);
  b.add((tx1 + 1) * tile, (ty1 + 1) * tile);
  return b;
}

namespace {
// Tiles marked in a box of tiles, counted by a summed-area table: whether a
// box (m) touches one costs four reads.
class TileCounts {
 public:
  TileCounts(const std::vector<std::pair<int, int>>& tiles, double tile) : tile_(tile) {
    if (tiles.empty()) return;
    tx0_ = ty0_ = std::numeric_limits<int>::max();
    int tx1 = std::numeric_limits<int>::min(), ty1 = tx1;
    for (const auto& [tx, ty] : tiles)
      tx0_ = std::min(tx0_, tx), ty0_ = std::min(ty0_, ty), tx1 = std::max(tx1, tx),
      ty1 = std::max(ty1, ty);
    w_ = tx1 - tx0_ + 1, h_ = ty1 - ty0_ + 1;
    sum_.assign(static_cast<size_t>(w_ + 1) * (h_ + 1), 0);
    for (const auto& [tx, ty] : tiles) at(tx - tx0_ + 1, ty - ty0_ + 1) = 1;
    for (int y = 1; y <= h_; ++y)
      for (int x = 1; x <= w_; ++x) at(x, y) += at(x - 1, y) + at(x, y - 1) - at(x - 1, y - 1);
  }
  bool touches(const Box& b) const {
    if (sum_.empty() || b.empty()) return false;
    const int x0 = std::max(0, static_cast<int>(std::floor(b.x0 / tile_)) - tx0_);
    const int y0 = std::max(0, static_cast<int>(std::floor(b.y0 / tile_)) - ty0_);
    const int x1 = std::min(w_ - 1, static_cast<int>(std::floor(b.x1 / tile_)) - tx0_);
    const int y1 = std::min(h_ - 1, static_cast<int>(std::floor(b.y1 / tile_)) - ty0_);
    if (x0 > x1 || y0 > y1) return false;
    return get(x1 + 1, y1 + 1) - get(x0, y1 + 1) - get(x1 + 1, y0) + get(x0, y0) > 0;
  }

 private:
  int32_t& at(int x, int y) { return sum_[static_cast<size_t>(y) * (w_ + 1) + x]; }
  int32_t get(int x, int y) const { return sum_[static_cast<size_t>(y) * (w_ + 1) + x]; }
  double tile_;
  int tx0_ = 0, ty0_ = 0, w_ = 0, h_ = 0;
  std::vector<int32_t> sum_;
};

bool insideRange(int tx, int ty, int tx0, int ty0, int tx1, int ty1) {
  return tx >= tx0 && tx <= tx1 && ty >= ty0 && ty <= ty1;
}
}  // namespace

std::vector<std::pair<size_t, size_t>> SubmapGraph::scansToDraw(const TileRange* region,
                                                                double resolution) const {
  std::vector<std::pair<int, int>> stale;
  for (const int64_t k : stale_) {
    const int tx = static_cast<int>(k >> 32), ty = static_cast<int32_t>(k & 0xffffffff);
    if (!region || insideRange(tx, ty, region->tx0, region->ty0, region->tx1, region->ty1))
      stale.emplace_back(tx, ty);
  }
  const TileCounts counts(stale, FuzzyGrid::kTileSize * resolution);
  const Box area = region ? region->box(resolution) : Box();
  // Whether a part drawn after mark `mark` holds all of `foot` in `area`.
  auto drawnSince = [&](const Box& foot, size_t mark) {
    Box clip = foot;
    if (region)
      clip.x0 = std::max(clip.x0, area.x0), clip.y0 = std::max(clip.y0, area.y0),
      clip.x1 = std::min(clip.x1, area.x1), clip.y1 = std::min(clip.y1, area.y1);
    for (const auto& [part, before] : parts_)
      if (before >= mark && part.contains(clip)) return true;
    return false;
  };
  std::vector<std::pair<size_t, size_t>> out;
  for (size_t i = 0; i < submaps_.size(); ++i) {
    const Submap& s = submaps_[i];
    const Box extent = s.extent.moved(s.rendered_correction);
    if (region && !extent.intersects(area)) continue;
    if (!s.redraw && !counts.touches(extent)) continue;
    for (size_t k = 0; k < s.scans.size(); ++k) {
      const Box foot = s.footprints[k].moved(s.rendered_correction);
      if (region && !foot.intersects(area)) continue;
      // Stale tiles need every scan that reaches them; a moved submap's
      // scan also the tiles it did not reach where it was drawn.
      if (!counts.touches(foot) && (!s.redraw || drawnSince(foot, s.redraw_mark))) continue;
      out.emplace_back(i, k);
    }
  }
  return out;
}

size_t SubmapGraph::renderRegion(FuzzyGrid& map, const TileRange* region) {
  auto inside = [&](int tx, int ty) {
    return !region || insideRange(tx, ty, region->tx0, region->ty0, region->tx1, region->ty1);
  };
  // The scans it needs, chosen while the stale tiles there are still marked.
  const std::vector<std::pair<size_t, size_t>> todo = scansToDraw(region, map.resolution());
  // The stale tiles there go; every tile left is drawn right (fresh) and
  // gets no writes.
  std::vector<int64_t> gone;
  for (const int64_t k : stale_)
    if (inside(static_cast<int>(k >> 32), static_cast<int32_t>(k & 0xffffffff))) gone.push_back(k);
  map.eraseTiles(gone);
  for (const int64_t k : gone) stale_.erase(k);
  // The tiles there are (of a region, those in it: it writes nowhere else).
  std::vector<std::pair<int, int>> drawn;
  drawn.reserve(region ? 0 : map.tileCount());
  map.forEachTile([&](int tx, int ty) {
    if (inside(tx, ty)) drawn.emplace_back(tx, ty);
  });
  std::unordered_set<int64_t> fresh;
  fresh.reserve(drawn.size());
  for (const auto& [tx, ty] : drawn) fresh.insert(FuzzyGrid::tileKey(tx, ty));
  auto write = [&](int tx, int ty) {
    return inside(tx, ty) && !fresh.count(FuzzyGrid::tileKey(tx, ty));
  };
  // The scans' local maps are clipped to the tiles it writes: of the region,
  // those not drawn; of all of the map, those not drawn in the box of the
  // scans' footprints and a tile (where they reach: the footprints hold the
  // cells as drawn live, moved rigidly with a cell's rounding). An empty
  // map takes every write: nothing to clip.
  std::optional<TileMask> clip;
  if (region || !fresh.empty()) {
    TileRange box{0, 0, -1, -1};
    if (region) {
      box = *region;
    } else {
      Box feet;
      for (const auto& [i, k] : todo)
        feet.add(submaps_[i].footprints[k].moved(submaps_[i].rendered_correction));
      const double tile = FuzzyGrid::kTileSize * map.resolution();
      if (!feet.empty())
        box = {static_cast<int>(std::floor(feet.x0 / tile)) - 1,
               static_cast<int>(std::floor(feet.y0 / tile)) - 1,
               static_cast<int>(std::floor(feet.x1 / tile)) + 1,
               static_cast<int>(std::floor(feet.y1 / tile)) + 1};
    }
    clip.emplace(FuzzyGrid::kTileBits, box.tx0, box.ty0, box.tx1, box.ty1, drawn);
  }
  for (const auto& [i, k] : todo) {
    const Submap& s = submaps_[i];
    buildLocalMap(s.scans[k], s.rendered_correction.compose(s.scans[k].laserPose()), builder_,
                  scan_, local_, clip ? &*clip : nullptr);
    map.integrate(local_, write);
  }
  if (region) {
    parts_.emplace_back(region->box(map.resolution()), marks_);
    for (int ty = region->ty0; ty <= region->ty1; ++ty)
      for (int tx = region->tx0; tx <= region->tx1; ++tx) drawn_.insert(FuzzyGrid::tileKey(tx, ty));
  }
  ++renders_;
  scans_rendered_ += todo.size();
  return todo.size();
}

void SubmapGraph::check(const State& s) {
  auto fail = [](const std::string& what) { throw std::invalid_argument(what); };
  const size_t nodes = s.graph.nodes().size(), n = s.submaps.size();
  for (size_t k = 0; k < n; ++k) {
    const Submap& m = s.submaps[k];
    const std::string name = "submap " + std::to_string(k);
    if (m.node >= nodes)
      fail(name + " is anchored at node " + std::to_string(m.node) + " of a pose graph of " +
           std::to_string(nodes) + " nodes");
    if (m.layer_holder > k)
      fail(name + "'s matching layer is held by the newer submap " +
           std::to_string(m.layer_holder));
    if (m.footprints.size() != m.scans.size())
      fail(name + " has " + std::to_string(m.scans.size()) + " scans but " +
           std::to_string(m.footprints.size()) + " footprints");
  }
  for (size_t i = 0; i < s.loop_log.size(); ++i) {
    const LoopCandidate& c = s.loop_log[i];
    if (c.query_submap >= n || c.target_submap >= n)
      fail("loop candidate " + std::to_string(i) + " names submap " +
           std::to_string(std::max(c.query_submap, c.target_submap)) + " of " + std::to_string(n));
  }
  if (s.grid_frame_base.size() != s.entry_submap.size())
    fail("the path has " + std::to_string(s.grid_frame_base.size()) + " poses but " +
         std::to_string(s.entry_submap.size()) + " submap indices");
  for (size_t i = 0; i < s.entry_submap.size(); ++i)
    if (s.entry_submap[i] >= n || (i > 0 && s.entry_submap[i] < s.entry_submap[i - 1]))
      fail("trajectory entry " + std::to_string(i) + " is in submap " +
           std::to_string(s.entry_submap[i]) + " (" + std::to_string(n) +
           " submaps, in order of the path)");
  if (n > 0 && s.entry_submap.empty()) fail("submaps but no path");
  for (const size_t k : s.pending_loops)
    if (k >= s.loop_log.size() || s.loop_log[k].accepted)
      fail("loop candidate " + std::to_string(k) + " is held for agreement but " +
           (k >= s.loop_log.size() ? "the log has " + std::to_string(s.loop_log.size()) + " entries"
                                   : "was accepted"));
  for (const size_t k : s.layers_to_draw)
    if (k >= n || s.submaps[k].layer_holder != k)
      fail("a matching layer to draw for submap " + std::to_string(k) +
           (k >= n ? ", which does not exist" : ", whose layer another submap holds"));
}

void SubmapGraph::restore(State s, FuzzyGrid& map) {
  check(s);
  target_holder_ = SIZE_MAX;
  submaps_ = std::move(s.submaps);
  graph_ = std::move(s.graph);
  loop_log_ = std::move(s.loop_log);
  consistency_.clear();
  for (const size_t k : s.pending_loops) consistency_.hold(pendingOf(k));
  open_points_ = std::move(s.open_points);
  open_spread_ = s.open_spread;
  grid_frame_base_ = std::move(s.grid_frame_base);
  entry_submap_ = std::move(s.entry_submap);
  path_length_ = s.path_length;
  optimizations_ = s.optimizations, renders_ = s.renders;
  loop_search_seconds_ = s.loop_search_seconds;
  reach_ = s.reach;
  stale_.clear();
  pending_ = false;
  marks_ = 0;
  forgetParts();
  for (Submap& m : submaps_) m.redraw_mark = 0;
  ++version_;
  render(map);
  renders_ = s.renders;
  for (const size_t k : s.layers_to_draw) {
    drawSubmap(k);
    submaps_[k].layer = MatchingLayer(open_layer_);
  }
  redrawOpenLayer();
}

void SubmapGraph::drawSubmap(size_t k) {
  open_layer_.clear();
  // The scans at their poses as integrated (grid frame).
  for (const CompactScan& cs : submaps_[k].scans) {
    buildLocalMap(cs, cs.laserPose(), builder_, scan_, local_);
    open_layer_.integrate(local_);
  }
}

void SubmapGraph::redrawOpenLayer() {
  if (submaps_.empty())
    open_layer_.clear();
  else
    drawSubmap(submaps_.size() - 1);  // clears it first
}

size_t SubmapGraph::memoryBytes() const {
  size_t n = sizeof(*this) + open_layer_.memoryBytes() + target_.memoryBytes() +
             open_points_.capacity() * sizeof(WeightedPoint) +
             submaps_.capacity() * sizeof(Submap) + graph_.nodes().capacity() * sizeof(Pose2D) +
             graph_.edges().capacity() * sizeof(PoseGraphEdge) +
             loop_log_.capacity() * sizeof(LoopCandidate) +
             grid_frame_base_.capacity() * sizeof(Pose2D) +
             entry_submap_.capacity() * sizeof(size_t);
  for (const auto* tiles : {&stale_, &drawn_})
    n += tiles->size() * (sizeof(int64_t) + 2 * sizeof(void*)) +
         tiles->bucket_count() * sizeof(void*);
  // The reasons' text beyond what a string holds in place.
  const size_t in_place = std::string().capacity();
  auto text = [&](const std::string& t) { return t.capacity() > in_place ? t.capacity() + 1 : 0; };
  for (const LoopCandidate& c : loop_log_) n += text(c.reason) + text(c.match.reason);
  for (const Submap& s : submaps_) {
    n += s.layer.memoryBytes() - sizeof(MatchingLayer) + s.footprints.capacity() * sizeof(Box);
    for (const CompactScan& cs : s.scans) n += cs.memoryBytes();
    n += (s.scans.capacity() - s.scans.size()) * sizeof(CompactScan);
  }
  return n;
}

}  // namespace fuzzy_slam
