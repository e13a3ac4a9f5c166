#include "fuzzy_slam/mapper.h"

#include "fuzzy_slam/parameter_table.h"
#include "fuzzy_slam/scan_deskew.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <stdexcept>

namespace fuzzy_slam {

void validate(const MapperOptions& o) {
  checkRanges(mapperParameters(), o);
  // What relates two parameters of one struct.
  validate(o.sensor);
  validate(o.registration.cuckoo);
  validate(o.loop_closure);
  validate(o.occupancy);
}

namespace {
// The registration of scans whose motion is not measured: the mapper's own,
// in the wide window (MapperOptions::unmeasured_window_*).
RegistrationOptions unmeasuredOptions(const MapperOptions& o) {
  RegistrationOptions r = o.registration;
  r.window_xy = o.unmeasured_window_xy;
  r.window_theta = o.unmeasured_window_theta;
  return r;
}
}  // namespace

Mapper::Mapper(MapperOptions options)
    : options_((validate(options), options)),
      builder_(ConfidenceModel(options_.sensor), options_.local_map),
      registration_(options_.registration),
      unmeasured_registration_(unmeasuredOptions(options_)),
      predictor_(options_.motion_model, options_.max_prediction_gap),
      grid_(options_.local_map.resolution, options_.unknown_level),
      previous_(options_.local_map.resolution, options_.unknown_level) {}

void Mapper::reset() {
  grid_.clear();
  previous_.clear();
  trajectory_.clear();
  predictor_.reset();
  last_update_pose_.reset();
  update_distance_ = 0.0;
  integrated_ = failures_ = consecutive_failures_ = 0;
  scan_count_ = 0;
  last_stamp_.reset();
  submaps_.clear();
  graph_.clear();
  loop_log_.clear();
  grid_frame_base_.clear();
  entry_submap_.clear();
  path_length_ = 0.0;
  optimizations_ = rebuilds_ = 0;
  loop_search_seconds_ = 0.0;
  finished_ = false;
  ++map_version_;
}

Pose2D Mapper::startSubmap(const Pose2D& base, double stamp) {
  const LoopClosureOptions& lc = options_.loop_closure;
  Pose2D corrected = base;
  const size_t node = graph_.addNode(base);
  if (!submaps_.empty()) {
    Submap& prev = submaps_.back();
    prev.path_end = path_length_;
    PoseGraphEdge e;
    e.from = prev.node;
    e.to = node;
    // The motion the scan-to-map poses give (Decisions: sequential edges, in
    // bench/RESULTS.md).
    e.measurement = prev.anchor().between(base);
    e.information = sequentialInformation(e.measurement, lc);
    graph_.addEdge(e);
    if (closeLoops(submaps_.size() - 1, stamp)) corrected = graph_.nodes()[node];
  }
  // The new submap's grid frame is the map frame as it is now.
  Submap s(options_.local_map.resolution, options_.unknown_level);
  s.node = node;
  s.origin = corrected;
  s.first_scan = trajectory_.size();
  s.path_start = s.path_end = path_length_;
  submaps_.push_back(std::move(s));
  return corrected;
}

namespace {
// A final map (finish, refreshMap) has every submap where the graph puts it,
// up to this much (m); rebuild_shift spares the live map the rebuilds.
constexpr double kFinalRebuildShift = 0.005;
}  // namespace

bool Mapper::finish() {
  if (!options_.loop_closure.enabled || submaps_.empty() || trajectory_.empty()) return false;
  if (finished_) return false;  // nothing mapped since the last finish()
  finished_ = true;
  Submap& last = submaps_.back();
  last.path_end = path_length_;
  const bool changed = closeLoops(submaps_.size() - 1, trajectory_.back().stamp);
  refreshMap();
  return changed;
}

bool Mapper::refreshMap() {
  if (!options_.loop_closure.enabled || staleness() <= kFinalRebuildShift) return false;
  rebuildMap();
  return true;
}

namespace {
// CPU seconds of this thread (the loop search's own cost, apart from the rest).
double threadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}
}  // namespace

bool Mapper::detectLoops(size_t query, double stamp) {
  const double cpu0 = threadCpuSeconds();
  const LoopClosureOptions& lc = options_.loop_closure;
  const Submap& q = submaps_[query];
  const Pose2D qa = q.anchor();
  std::vector<SubmapPlace> places;
  places.reserve(query + 1);
  for (size_t j = 0; j <= query; ++j) {
    const Submap& t = submaps_[j];
    places.push_back({t.node, t.anchor(), t.path_start, t.path_end, !t.grid.empty()});
  }
  const LoopDetector detector(lc, options_.registration);
  bool any = false;
  for (const LoopTarget& target : chooseLoopTargets(places, query, graph_, lc)) {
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
    if (lc.track_neighbours >= 0 && query > 0)
      for (const PoseGraphEdge& e : graph_.edges())
        if (e.kind == EdgeKind::Loop && e.to == submaps_[query - 1].node &&
            std::abs(static_cast<long>(e.from) - static_cast<long>(t.node)) <= lc.track_neighbours)
          tracked = true;
    const uint64_t seed = options_.seed * 1000003ULL + query * 1009ULL + j * 7ULL;
    c.match = tracked ? detector.track(q.points, t.grid, c.predicted, seed, target.window)
                      : detector.match(q.points, t.grid, c.predicted, seed, target.window);
    c.accepted = c.match.accepted;
    c.reason = c.match.reason;
    c.edge = t.origin.between(c.match.pose);
    c.query_anchor_stamp = trajectory_[q.first_scan].stamp;
    c.target_anchor_stamp = trajectory_[t.first_scan].stamp;
    if (c.accepted) {
      PoseGraphEdge e;
      e.from = t.node;
      e.to = q.node;
      e.measurement = c.edge;
      e.information = loopInformation(c.match.cov, lc);
      e.kind = EdgeKind::Loop;
      graph_.addEdge(e);
      any = true;
    }
    loop_log_.push_back(std::move(c));
  }
  loop_search_seconds_ += threadCpuSeconds() - cpu0;
  return any;
}

bool Mapper::closeLoops(size_t query, double stamp) {
  const size_t first_edge = graph_.edges().size(), first_logged = loop_log_.size();
  if (!detectLoops(query, stamp)) return false;
  const LoopClosureOptions& lc = options_.loop_closure;
  const auto refused = graph_.optimizeRefusing(first_edge, lc.max_loop_chi2, lc.graph);
  ++optimizations_;
  // The k-th edge detectLoops added is its k-th accepted candidate.
  std::vector<LoopCandidate*> added;
  for (size_t i = first_logged; i < loop_log_.size(); ++i)
    if (loop_log_[i].accepted) added.push_back(&loop_log_[i]);
  for (const auto& r : refused) {
    LoopCandidate& c = *added.at(r.index - first_edge);
    c.accepted = false;
    c.reason = "inconsistent with the pose graph: chi2 " + std::to_string(r.chi2) +
               " after the optimization, above max_loop_chi2";
  }
  if (refused.size() == added.size()) return false;  // the graph is as it was
  applyGraph();
  return true;
}

void Mapper::applyGraph() {
  const LoopClosureOptions& lc = options_.loop_closure;
  for (Submap& s : submaps_) s.correction = graph_.nodes()[s.node].compose(s.origin.inverse());
  for (size_t i = 0; i < trajectory_.size(); ++i) {
    TrajectoryEntry& t = trajectory_[i];
    const Pose2D sensor = t.base_pose.between(t.laser_pose);
    t.base_pose = submaps_[entry_submap_[i]].correction.compose(grid_frame_base_[i]);
    t.laser_pose = t.base_pose.compose(sensor);
  }
  // Rebuild the global map when a submap moved enough to matter.
  if (staleness() > lc.rebuild_shift) rebuildMap();
}

double Mapper::staleness() const {
  // How far the submaps now sit from where the global map has them: the
  // largest shift plus rotation times the lever arm rebuild_radius.
  const LoopClosureOptions& lc = options_.loop_closure;
  double worst = 0.0;
  for (const Submap& s : submaps_) {
    const Pose2D a = s.correction.compose(s.origin), b = s.fused_correction.compose(s.origin);
    worst =
        std::max(worst, std::hypot(a.x - b.x, a.y - b.y) +
                            lc.rebuild_radius * std::abs(normalizeAngleDiff(a.theta - b.theta)));
  }
  return worst;
}

void Mapper::rebuildMap() {
  // The union of the submaps placed by their corrections (fuzzy union:
  // peaks max, evidences add), the same map the scans would have made there.
  grid_.clear();
  for (Submap& s : submaps_) {
    grid_.fuse(s.grid, s.correction);
    s.fused_correction = s.correction;
  }
  ++rebuilds_;
  ++map_version_;
}

std::optional<Pose2D> Mapper::lastPose() const {
  if (trajectory_.empty()) return std::nullopt;
  return trajectory_.back().base_pose;
}

namespace {
// The median of a scan's valid ranges (0 when it has none).
double medianRange(const Scan& scan) {
  std::vector<float> r;
  r.reserve(scan.ranges.size());
  for (size_t k = 0; k < scan.ranges.size(); ++k)
    if (scan.isValid(k)) r.push_back(scan.ranges[k]);
  if (r.empty()) return 0.0;
  std::nth_element(r.begin(), r.begin() + r.size() / 2, r.end());
  return r[r.size() / 2];
}
}  // namespace

double Mapper::sweepTurnRate(const Scan& scan, const Pose2D& predicted) const {
  // The base's turn rate during the sweep: the predicted motion since the
  // last scan, or (no prediction) the motion between the last two scans.
  if (scan.time_increment == 0.0 || trajectory_.empty()) return 0.0;
  const TrajectoryEntry& last = trajectory_.back();
  double turn = normalizeAngleDiff(predicted.theta - last.base_pose.theta);
  double dt = scan.stamp - last.stamp;
  if (options_.motion_model == MotionModel::None) {
    if (trajectory_.size() < 2) return 0.0;
    const TrajectoryEntry& before = trajectory_[trajectory_.size() - 2];
    turn = normalizeAngleDiff(last.base_pose.theta - before.base_pose.theta);
    dt = last.stamp - before.stamp;
  }
  if (!(dt > 1e-4 && dt < 1.0)) return 0.0;  // a gap: no sensible rate
  return turn / dt;
}

MapperResult Mapper::addScan(const Scan& input, const std::optional<Pose2D>& odom) {
  const auto t0 = std::chrono::steady_clock::now();
  Scan scan = input;
  applyRatedRange(scan, options_.sensor);
  finished_ = false;  // a scan after finish() reopens the last submap
  MapperResult res;
  auto finish = [&]() {
    res.processing_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return res;
  };
  if (last_stamp_ && scan.stamp < *last_stamp_) {
    res.message = "scan time went backwards (" + std::to_string(scan.stamp) + " < " +
                  std::to_string(*last_stamp_) + ")";
    return finish();
  }
  if (scan.countValid() < options_.min_valid_readings) {
    res.message = "too few valid readings (" + std::to_string(scan.countValid()) + " < " +
                  std::to_string(options_.min_valid_readings) + ")";
    return finish();
  }
  last_stamp_ = scan.stamp;
  const uint64_t index = scan_count_++;

  const Pose2D predicted = predictor_.predict(scan.stamp, odom);
  res.predicted_base_pose = predicted;
  Pose2D base = predicted;
  // One deskewed scan for both the registration points and the local map:
  // a map drawn from the raw scan disagrees with points that were deskewed
  // (Decisions: deskewing, in bench/RESULTS.md).
  if (options_.deskew) deskewScan(scan, sweepTurnRate(scan, predicted));
  const std::vector<WeightedPoint> points = builder_.hitPoints(scan);

  if (grid_.empty()) {
    res.status = MapperResult::Status::Initialized;
  } else {
    const FuzzyGrid& reference =
        options_.reference == RegistrationReferenceKind::PreviousScan ? previous_ : grid_;
    // Only measured motion (odometry) earns the small window; a velocity
    // model's guess, or none, searches the wide one (MapperOptions). An
    // optimum at the window's edge is kept as it is: searching again around
    // it finds false optima in corridors, refusing it loses runs (Decisions:
    // optimum at the window's edge).
    const bool measured = predictor_.model() == MotionModel::Odometry && odom;
    const ScanRegistration& reg = measured ? registration_ : unmeasured_registration_;
    res.registration = reg.registerScan(points, reference, predicted.compose(scan.sensor_pose),
                                        options_.seed + index);
    // A registered scan takes the registration's pose as it is, not fused
    // with the odometry: the covariance's scale is not calibrated enough to
    // weigh the two (Decisions: no odometry fusion).
    if (res.registration.ok) {
      res.status = MapperResult::Status::Registered;
      base = res.registration.pose.compose(scan.sensor_pose.inverse());
      consecutive_failures_ = 0;
    } else {
      // Keep the prediction (dead reckoning) and leave the map alone: a wrong
      // pose must not be written into it, unless registration has failed for
      // so long that the robot must be somewhere the map does not cover.
      res.status = MapperResult::Status::RegistrationFailed;
      res.message = res.registration.failure;
      ++failures_;
      ++consecutive_failures_;
      if (options_.max_consecutive_failures > 0 &&
          consecutive_failures_ >= options_.max_consecutive_failures) {
        res.reanchored = true;
        res.message += "; written at the predicted pose after " +
                       std::to_string(consecutive_failures_) + " failures in a row";
        consecutive_failures_ = 0;
      }
    }
  }
  bool new_submap = false;
  if (options_.loop_closure.enabled) {
    if (!trajectory_.empty()) {
      const Pose2D d = trajectory_.back().base_pose.between(base);
      path_length_ += d.norm();
      submaps_.back().turned += std::abs(d.theta);
    }
    const LoopClosureOptions& lc = options_.loop_closure;
    // A dead-reckoned pose (failed registration) does not anchor a submap.
    new_submap =
        submaps_.empty() || (res.status != MapperResult::Status::RegistrationFailed &&
                             (path_length_ - submaps_.back().path_start >= lc.submap_distance ||
                              submaps_.back().turned >= lc.submap_angle));
    if (new_submap) {
      const Pose2D corrected = startSubmap(base, scan.stamp);
      // An optimization moved the map frame under the robot: carry the
      // mapper's other poses along.
      const Pose2D delta = corrected.compose(base.inverse());
      if (last_update_pose_) last_update_pose_ = delta.compose(*last_update_pose_);
      base = corrected;
    }
  }
  res.base_pose = base;
  res.laser_pose = base.compose(scan.sensor_pose);

  const bool update = [&]() {
    if (new_submap) return true;  // a submap starts with its anchor scan
    if (res.reanchored) return true;
    if (res.status == MapperResult::Status::RegistrationFailed) return false;
    if (!last_update_pose_) return true;
    const Pose2D d = last_update_pose_->between(base);
    return d.norm() >= std::max(options_.map_update_distance, update_distance_) ||
           std::abs(d.theta) >= options_.map_update_angle;
  }();
  if (update) {
    builder_.build(scan, res.laser_pose, scratch_);
    grid_.integrate(scratch_);
    if (options_.loop_closure.enabled) {
      // The current submap's grid frame is the map frame (a submap starts
      // after every optimization), so the same local map goes in.
      Submap& cur = submaps_.back();
      cur.grid.integrate(scratch_);
      ++cur.scans;
      const Pose2D rel = cur.origin.between(res.laser_pose);
      for (const WeightedPoint& wp : points) cur.points.push_back({rel.transform(wp.p), wp.w});
    }
    last_update_pose_ = base;
    if (options_.map_update_range_fraction > 0)
      update_distance_ = options_.map_update_range_fraction * medianRange(scan);
    ++integrated_;
    ++map_version_;
    res.map_updated = true;
  }
  if (options_.reference == RegistrationReferenceKind::PreviousScan &&
      res.status != MapperResult::Status::RegistrationFailed) {
    if (!update) builder_.build(scan, res.laser_pose, scratch_);
    previous_.clear();
    previous_.integrate(scratch_);
  }
  predictor_.update(scan.stamp, base, odom);
  trajectory_.push_back({scan.stamp, res.laser_pose, base, res.registration.score});
  if (options_.loop_closure.enabled) {
    grid_frame_base_.push_back(base);
    entry_submap_.push_back(submaps_.size() - 1);
  }
  return finish();
}

}  // namespace fuzzy_slam
