#include "fuzzy_slam/mapper.h"

#include "fuzzy_slam/parameter_table.h"
#include "fuzzy_slam/scan_deskew.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace fuzzy_slam {

void validate(const MapperOptions& o) {
  checkRanges(mapperParameters(), o);
  // What relates two parameters of one struct.
  validate(o.sensor);
  validate(o.registration.cuckoo);
  validate(o.loop_closure);
  validate(o.occupancy);
  validate(o.odometry_error);
  validate(o.quality);
  validate(o.relocalization);
  if (o.mode == MapperMode::Localization && o.reference != RegistrationReferenceKind::GlobalMap)
    throw std::invalid_argument(
        "parameter 'mapper/mode': localization registers against the map; it needs "
        "mapper/reference global_map");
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
// The re-acquisition's first search: the registration in kNear times its
// window. An optimum counts when it lies in the inner kInner of its window
// (as the loop detector's edge check): the wide window holds a bound there.
constexpr double kNear = 3.0, kInner = 0.8;
}  // namespace

Mapper::Mapper(MapperOptions options)
    : options_((validate(options), options)),
      builder_(ConfidenceModel(options_.sensor), options_.local_map),
      registration_(options_.registration),
      unmeasured_registration_(unmeasuredOptions(options_)),
      predictor_(options_.motion_model, options_.max_prediction_gap),
      grid_(options_.local_map.resolution, options_.unknown_level,
            hitPositionsFor(options_.registration)),
      previous_(options_.local_map.resolution, options_.unknown_level,
                hitPositionsFor(options_.registration)),
      stretch_(options_.odometry_error.stretch),
      quality_(options_.quality),
      graph_(options_.loop_closure, options_.registration, builder_, options_.unknown_level,
             options_.seed) {
  if (options_.mode == MapperMode::Localization) startLocalization();
}

void Mapper::reset() {
  grid_.clear();
  previous_.clear();
  trajectory_.clear();
  last_update_pose_.reset();
  update_distance_ = 0.0;
  integrated_ = failures_ = 0;
  restartTracking();
  odometry_so_far_.clear();
  motion_odom_.reset();
  dead_reckoned_ = 0;
  scan_count_ = 0;
  last_stamp_.reset();
  graph_.clear();
  kept_scans_.clear();
  map_is_kept_scans_ = true;
  finished_ = false;
  ++map_version_;
  relocalizer_.reset();  // it reads the map cleared above
  map_when_placed_ = false;
  localization_ = LocalizationState::Off;
  if (options_.mode == MapperMode::Localization) startLocalization();
}

void Mapper::restartTracking() {
  predictor_.reset();
  consecutive_failures_ = 0;
  since_placed_.clear();
  scans_since_placed_ = 0;
  stretch_.clear();
  last_placed_stamp_.reset();
  quality_.reset();
  dead_reckoning_ = false;
  dead_reckoned_since_ = 0;
  unregistered_in_a_row_ = 0;
}

namespace {
// A final map (finish, refreshMap) has every submap where the graph puts it,
// up to this much (m); rebuild_shift spares the live map the rebuilds.
constexpr double kFinalRebuildShift = 0.005;
}  // namespace

bool Mapper::finish() {
  if (!options_.loop_closure.enabled || graph_.submaps().empty() || trajectory_.empty())
    return false;
  if (finished_) return false;  // nothing mapped since the last finish()
  finished_ = true;
  const bool changed = graph_.finish(trajectory_.back().stamp);
  if (changed) applyGraph();
  refreshMap();
  return changed;
}

bool Mapper::refreshMap() {
  if (!options_.loop_closure.enabled) return false;
  markRefresh();
  return drawStale();
}

void Mapper::markRefresh() {
  if (!options_.loop_closure.enabled) return;
  const double final_shift = std::min(kFinalRebuildShift, options_.loop_closure.redraw_shift);
  if (graph_.staleness() > final_shift) graph_.markMoved(grid_, final_shift);
}

bool Mapper::drawStale() {
  if (!options_.loop_closure.enabled || !graph_.renderStale(grid_)) return false;
  ++map_version_;
  return true;
}

bool Mapper::drawStalePart(int part_tiles) {
  if (!options_.loop_closure.enabled || !graph_.renderStalePart(grid_, part_tiles)) return false;
  ++map_version_;
  return true;
}

void Mapper::applyGraph() {
  for (size_t i = 0; i < trajectory_.size(); ++i) {
    TrajectoryEntry& t = trajectory_[i];
    const Pose2D sensor = t.base_pose.between(t.laser_pose);
    t.base_pose = graph_.correctedBase(i);
    t.laser_pose = t.base_pose.compose(sensor);
  }
  // Draw the global map again when a submap moved enough to matter: at
  // once only around the robot (renderNear), the rest when needed.
  if (graph_.staleness() > options_.loop_closure.rebuild_shift)
    graph_.markMoved(grid_, options_.loop_closure.redraw_shift);
}

void Mapper::drawWhereRead(const std::vector<WeightedPoint>& points, const Pose2D& laser,
                           double window_xy, double window_theta) {
  if (!options_.loop_closure.enabled || !graph_.stale()) return;
  // ScanRegistration::footprint's box, two cells wider (its cell rounding).
  const double margin =
      std::max(registration_.options().margin, unmeasured_registration_.options().margin);
  Box box;
  box.add(laser.x, laser.y);
  double reach = 0.0;
  for (const WeightedPoint& wp : points) {
    const Point2D q = laser.transform(wp.p);
    box.add(q.x, q.y);
    reach = std::max(reach, std::hypot(wp.p.x, wp.p.y));
  }
  const double g = window_xy + reach * std::sin(std::min(window_theta, M_PI / 2)) + margin +
                   2 * grid_.resolution();
  box.x0 -= g, box.y0 -= g, box.x1 += g, box.y1 += g;
  if (graph_.renderNear(grid_, box)) ++map_version_;
}

void Mapper::drawWhereWritten(const LocalFuzzyMap& local) {
  if (!options_.loop_closure.enabled || !graph_.stale()) return;
  int x0, y0, x1, y1;
  if (!local.bounds(x0, y0, x1, y1)) return;
  Box writes;
  writes.add(x0 * grid_.resolution(), y0 * grid_.resolution());
  writes.add((x1 + 1) * grid_.resolution(), (y1 + 1) * grid_.resolution());
  if (graph_.renderNear(grid_, writes)) ++map_version_;
}

void Mapper::settle() {
  if (!options_.loop_closure.enabled) {
    if (map_is_kept_scans_) return;
    drawKeptScans();
    ++map_version_;
    return;
  }
  if (graph_.submaps().empty()) return;
  graph_.render(grid_);
  graph_.redrawOpenLayer();
  ++map_version_;
}

void Mapper::drawKeptScans() {
  grid_.clear();
  Scan decoded;
  drawScans(kept_scans_, builder_, grid_, decoded, scratch_);
  map_is_kept_scans_ = true;
}

size_t Mapper::keptScansBytes() const {
  size_t n = (kept_scans_.capacity() - kept_scans_.size()) * sizeof(CompactScan);
  for (const CompactScan& cs : kept_scans_) n += cs.memoryBytes();
  return n;
}

MapperTracking Mapper::tracking() const {
  MapperTracking t;
  t.last_stamp = last_stamp_;
  t.last_update_pose = last_update_pose_;
  t.update_distance = update_distance_;
  t.integrated = integrated_, t.failures = failures_;
  t.consecutive_failures = consecutive_failures_;
  t.since_placed = since_placed_;
  t.scans_since_placed = scans_since_placed_;
  t.odometry_so_far = odometry_so_far_;
  t.stretch = stretch_.placed();
  t.motion_odom = motion_odom_;
  t.last_placed_stamp = last_placed_stamp_;
  t.quality = quality_.state();
  t.dead_reckoning = dead_reckoning_;
  t.dead_reckoned_since = dead_reckoned_since_, t.dead_reckoned = dead_reckoned_;
  t.scan_count = scan_count_, t.map_version = map_version_;
  t.finished = finished_;
  t.predictor = predictor_.state();
  return t;
}

void Mapper::restore(MapperState s) {
  auto fail = [](const std::string& what) { throw std::invalid_argument(what); };
  const bool lc = options_.loop_closure.enabled;
  if (lc) {
    SubmapGraph::check(s.graph);
    if (s.graph.entry_submap.size() != s.trajectory.size())
      fail("the trajectory has " + std::to_string(s.trajectory.size()) +
           " entries but the submaps' path " + std::to_string(s.graph.entry_submap.size()));
    if (!s.scans.empty()) fail("scans of its own with loop closure on (the submaps keep them)");
  } else if (!s.graph.submaps.empty() || s.graph.graph.nodes().size() > 0) {
    fail("submaps with loop closure off");
  } else if (s.scans.size() != s.tracking.integrated) {
    fail(std::to_string(s.tracking.integrated) + " scans integrated but " +
         std::to_string(s.scans.size()) + " kept");
  }
  if (s.previous.resolution() != options_.local_map.resolution)
    fail("a previous scan's map of another resolution than local_map/resolution");
  if (s.tracking.integrated > s.trajectory.size())
    fail(std::to_string(s.tracking.integrated) + " scans integrated but a trajectory of " +
         std::to_string(s.trajectory.size()));
  if (s.tracking.scan_count < s.trajectory.size())
    fail("a trajectory of " + std::to_string(s.trajectory.size()) + " entries from " +
         std::to_string(s.tracking.scan_count) + " scans");
  if (!s.trajectory.empty() && !s.tracking.predictor.has_last)
    fail("a trajectory but no last pose to predict from");
  // Checked: from here on nothing throws but allocation.
  const MapperTracking& t = s.tracking;
  last_stamp_ = t.last_stamp;
  last_update_pose_ = t.last_update_pose;
  update_distance_ = t.update_distance;
  integrated_ = t.integrated, failures_ = t.failures;
  consecutive_failures_ = t.consecutive_failures;
  since_placed_ = t.since_placed;
  scans_since_placed_ = t.scans_since_placed;
  odometry_so_far_ = t.odometry_so_far;
  stretch_.restore(t.stretch);
  motion_odom_ = t.motion_odom;
  last_placed_stamp_ = t.last_placed_stamp;
  quality_.restore(t.quality);
  dead_reckoning_ = t.dead_reckoning;
  dead_reckoned_since_ = t.dead_reckoned_since, dead_reckoned_ = t.dead_reckoned;
  scan_count_ = t.scan_count;
  finished_ = t.finished;
  predictor_.restore(t.predictor);
  trajectory_ = std::move(s.trajectory);
  previous_ = std::move(s.previous);
  if (lc) {
    graph_.restore(std::move(s.graph), grid_);
  } else {
    graph_.clear();
    kept_scans_ = std::move(s.scans);
    drawKeptScans();
  }
  map_version_ = t.map_version + 1;
  // Localizing: the global search reads the map just restored.
  if (relocalizer_) startLocalization();
}

void Mapper::resumeAt(const Pose2D& base) {
  // The prediction of the next scan is `base` (no odometry or time to go by
  // yet); the next odometry reading starts the new log's motion.
  MotionPredictor::State p;
  p.has_last = true;
  p.last_estimate = base;
  p.last_stamp = 0.0;
  predictor_.restore(p);
  last_stamp_.reset();
  motion_odom_.reset();
  since_placed_.clear();
  scans_since_placed_ = 0;
  odometry_so_far_.clear();
  stretch_.clear();
  last_placed_stamp_.reset();
  consecutive_failures_ = 0;
  dead_reckoning_ = false;
  dead_reckoned_since_ = 0;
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

double Mapper::sweepTurnRate(const Scan& scan, const Pose2D& predicted,
                             const std::vector<TrajectoryEntry>& path) const {
  // The base's turn rate during the sweep: the predicted motion since the
  // last scan, or (no prediction) the motion between the last two scans.
  if (scan.time_increment == 0.0 || path.empty()) return 0.0;
  const TrajectoryEntry& last = path.back();
  double turn = normalizeAngleDiff(predicted.theta - last.base_pose.theta);
  double dt = scan.stamp - last.stamp;
  if (options_.motion_model == MotionModel::None) {
    if (path.size() < 2) return 0.0;
    const TrajectoryEntry& before = path[path.size() - 2];
    turn = normalizeAngleDiff(last.base_pose.theta - before.base_pose.theta);
    dt = last.stamp - before.stamp;
  }
  if (!(dt > 1e-4 && dt < 1.0)) return 0.0;  // a gap: no sensible rate
  return turn / dt;
}

void Mapper::trackMotion(const std::optional<Pose2D>& odom) {
  if (!odom) return;
  if (motion_odom_) {
    const Pose2D step = motion_odom_->between(*odom);
    since_placed_.add(step);
    odometry_so_far_.add(step);
  }
  motion_odom_ = odom;
}

RegistrationResult Mapper::reacquire(const std::vector<WeightedPoint>& points,
                                     const FuzzyGrid& reference, const Pose2D& predicted_laser,
                                     const DriftBound& bound, const ScanRegistration& near_reg,
                                     uint64_t seed) const {
  // First the registration in three times its window, with the loop
  // detector's search budget: the odometry is usually far better than its
  // bound. When that fails or its optimum lies at the window's edge, the
  // loop detector's wide search with its ambiguity check in a window that
  // holds the plausible error: a wide window admits lookalikes.
  const LoopClosureOptions& lc = options_.loop_closure;
  const RegistrationOptions& base = near_reg.options();
  RegistrationOptions w = base;
  w.cuckoo.max_evaluations = std::max(base.cuckoo.max_evaluations, lc.evaluations);
  w.cuckoo.nests = std::max(base.cuckoo.nests, lc.nests);
  w.window_xy = kNear * base.window_xy;
  w.window_theta = std::min(kNear * base.window_theta, 0.99 * M_PI);
  // A scan seen partly beyond the map registers on the part that overlaps.
  if (options_.beyond_map_overlap > 0)
    w.min_overlap = std::min(w.min_overlap, options_.beyond_map_overlap);
  RegistrationResult r = ScanRegistration(w).registerScan(points, reference, predicted_laser, seed);
  const Pose2D shift = predicted_laser.between(r.pose);
  const bool inside = std::abs(shift.x) <= kInner * w.window_xy &&
                      std::abs(shift.y) <= kInner * w.window_xy &&
                      std::abs(shift.theta) <= kInner * w.window_theta;
  if (r.ok && inside) return r;
  const LoopMatch m = confirm(points, reference, predicted_laser, bound, seed + 1);
  RegistrationResult out;
  out.ok = m.accepted;
  out.failure = m.accepted ? std::string() : "wide search: " + m.reason;
  out.pose = m.pose;
  out.score = m.score;
  out.overlap = r.overlap;  // at the prediction, as the registration counts it
  std::copy(m.cov, m.cov + 9, out.cov);
  out.evaluations = r.evaluations + m.evaluations;
  return out;
}

LoopMatch Mapper::confirm(const std::vector<WeightedPoint>& points, const FuzzyGrid& reference,
                          const Pose2D& predicted_laser, const DriftBound& bound,
                          uint64_t seed) const {
  // The loop detector's wide search with its ambiguity check, in its own
  // window or one that holds `bound` in its inner 80 % (it refuses an optimum
  // in the outer fifth).
  LoopClosureOptions wide = options_.loop_closure;
  wide.window_xy = std::max(wide.window_xy, bound.xy / kInner);
  wide.window_theta = std::min(std::max(wide.window_theta, bound.theta / kInner), 0.99 * M_PI);
  wide.min_overlap = options_.registration.min_overlap;
  return LoopDetector(wide, options_.registration).match(points, reference, predicted_laser, seed);
}

std::string Mapper::rejection(const Scan& scan) const {
  if (last_stamp_ && scan.stamp < *last_stamp_)
    return "scan time went backwards (" + std::to_string(scan.stamp) + " < " +
           std::to_string(*last_stamp_) + ")";
  if (scan.countValid() < options_.min_valid_readings)
    return "too few valid readings (" + std::to_string(scan.countValid()) + " < " +
           std::to_string(options_.min_valid_readings) + ")";
  return {};
}

Pose2D Mapper::registerScan(const Scan& scan, const std::vector<WeightedPoint>& points,
                            bool measured, const std::optional<Pose2D>& odom, uint64_t index,
                            MapperResult& res) {
  const Pose2D& predicted = res.predicted_base_pose;
  if (grid_.empty()) {
    res.status = MapperResult::Status::Initialized;
    return predicted;
  }
  Pose2D base = predicted;
  const FuzzyGrid& reference =
      options_.reference == RegistrationReferenceKind::PreviousScan ? previous_ : grid_;
  // Only measured motion (odometry) earns the small window; a velocity
  // model's guess, or none, searches the wide one (MapperOptions). An
  // optimum at the window's edge is kept as it is: searching again around
  // it finds false optima in corridors, refusing it loses runs (Decisions:
  // optimum at the window's edge).
  const Pose2D predicted_laser = predicted.compose(scan.sensor_pose);
  const uint64_t seed = options_.seed + index;
  const OdometryErrorModel& model = options_.odometry_error;
  // A gap: scans since the last placed one were rejected or failed, and
  // meanwhile the odometry may have drifted beyond the registration window
  // (unmeasured: the velocity prediction ran out). The scan is then
  // re-acquired by the wider searches, not written at a pose the small
  // window may have got wrong.
  const DriftBound drift = plausibleDrift(model, since_placed_);
  const bool gap = scans_since_placed_ > 0 &&
                   (measured ? drift.xy > options_.registration.window_xy ||
                                   drift.theta > options_.registration.window_theta
                             : last_placed_stamp_ &&
                                   scan.stamp - *last_placed_stamp_ > options_.max_prediction_gap);
  const ScanRegistration& reg = measured ? registration_ : unmeasured_registration_;
  // The wide searches (reacquire, confirm) read the footprint of their
  // wider windows: three times the registration's, the loop detector's, or
  // one holding `bound` in its inner 80 %.
  auto drawWideReads = [&](const DriftBound& bound) {
    const LoopClosureOptions& lc = options_.loop_closure;
    const RegistrationOptions& r = reg.options();
    drawWhereRead(points, predicted_laser,
                  std::max({bound.xy / kInner, lc.window_xy, kNear * r.window_xy}),
                  std::max({bound.theta / kInner, lc.window_theta, kNear * r.window_theta}));
  };
  if (gap) {
    const DriftBound window =
        measured ? plausibleCorrection(model, since_placed_)
                 : DriftBound{options_.loop_closure.window_xy, options_.loop_closure.window_theta};
    drawWideReads(window);
    res.registration = reacquire(points, reference, predicted_laser, window, reg, seed);
    res.reacquired = res.registration.ok;
    if (!res.registration.ok)
      res.registration.failure = "not re-acquired after a gap: " + res.registration.failure;
  } else {
    res.registration = reg.registerScan(points, reference, predicted_laser, seed);
    // The estimate against the odometry over the last stretch of path: a
    // registration that takes it further than the odometry can drift is
    // kept only when the loop detector's wide search with its ambiguity
    // check finds the same pose.
    const auto check =
        res.registration.ok && measured
            ? stretch_.check(odometry_so_far_,
                             res.registration.pose.compose(scan.sensor_pose.inverse()), *odom)
            : std::nullopt;
    const DriftBound allowed = check ? plausibleCorrection(model, check->motion) : DriftBound();
    if (check && !within(check->disagreement, allowed)) {
      res.implausible = true;
      drawWideReads(DriftBound());
      const LoopMatch m = confirm(points, reference, predicted_laser, DriftBound(), seed + 7919);
      res.registration.evaluations += m.evaluations;
      const LoopClosureOptions& lc = options_.loop_closure;
      const bool same = std::hypot(m.pose.x - res.registration.pose.x,
                                   m.pose.y - res.registration.pose.y) <= lc.ambiguity_distance &&
                        std::abs(normalizeAngleDiff(m.pose.theta - res.registration.pose.theta)) <=
                            lc.ambiguity_angle;
      if (!m.accepted || !same) {
        char buf[200];
        std::snprintf(buf, sizeof(buf),
                      "refused: %.3f m / %.2f deg off the odometry over %.1f m, more than its "
                      "plausible %.3f m / %.2f deg, and ",
                      check->disagreement.norm(), check->disagreement.theta * 180 / M_PI,
                      check->motion.path, allowed.xy, allowed.theta * 180 / M_PI);
        res.registration.ok = false;
        res.registration.failure =
            buf + (m.accepted ? std::string("the wide search found another pose") : m.reason);
        res.refused = true;
      }
    }
  }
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
    // Nothing of the map where the odometry puts the scan: the robot is
    // beyond it, and waiting only adds dead reckoning.
    const bool beyond = measured && res.registration.overlap < options_.beyond_map_overlap;
    if (beyond || (options_.max_consecutive_failures > 0 &&
                   consecutive_failures_ >= options_.max_consecutive_failures)) {
      res.reanchored = true;
      res.message += beyond ? "; beyond the map: written at the predicted pose"
                            : "; written at the predicted pose after " +
                                  std::to_string(consecutive_failures_) + " failures in a row";
      consecutive_failures_ = 0;
    }
  }
  RegistrationOutcome outcome;
  outcome.registered = res.status == MapperResult::Status::Registered;
  outcome.score = res.registration.score;
  outcome.implausible = res.implausible;
  outcome.refused = res.refused;
  outcome.reacquired = res.reacquired;
  outcome.reanchored = res.reanchored;
  quality_.record(outcome);
  // Tracking that fails falls back to the odometry, until it is good again.
  if (options_.odometry_fallback && measured) {
    // It ends once a whole window of registrations since it began is good.
    const QualityReport recent = quality_.recent();
    const bool starting = !dead_reckoning_ && recent.verdict == QualityVerdict::Failing;
    if (recent.verdict == QualityVerdict::Failing) {
      dead_reckoning_ = true;
      dead_reckoned_since_ = 0;
    }
    if (dead_reckoning_ && ++dead_reckoned_since_ >= options_.quality.window &&
        recent.verdict == QualityVerdict::Good)
      dead_reckoning_ = false;
    if (dead_reckoning_) {
      res.status = MapperResult::Status::DeadReckoned;
      ++dead_reckoned_;
      res.reanchored = false;
      consecutive_failures_ = 0;
      res.message = "tracking failing (" + recent.reason + "): placed by odometry; registration: " +
                    (res.registration.ok ? "ok" : res.registration.failure);
      base = predicted;
      // Falling back, the registrations of the last stretch are not trusted
      // either when they took the estimate further from the odometry than it
      // can drift: the pose is carried from the stretch's start by odometry.
      const auto check =
          starting ? stretch_.check(odometry_so_far_, predicted, *odom) : std::nullopt;
      if (check && !within(check->disagreement, plausibleCorrection(model, check->motion))) {
        base = *stretch_.carried(*odom);
        stretch_.clear();
        char buf[160];
        std::snprintf(buf, sizeof(buf),
                      "; the last %.1f m of registrations dropped (%.3f m / %.2f deg off the "
                      "odometry)",
                      check->motion.path, check->disagreement.norm(),
                      check->disagreement.theta * 180 / M_PI);
        res.message += buf;
      }
    }
  }
  return base;
}

bool Mapper::placeInGraph(Pose2D& base, double stamp, const MapperResult& res) {
  if (!options_.loop_closure.enabled) return false;
  if (!trajectory_.empty()) graph_.extendPath(trajectory_.back().base_pose, base);
  // A dead-reckoned pose (failed registration, odometry fallback) does not anchor a submap.
  if (!graph_.submapDue(res.status == MapperResult::Status::RegistrationFailed ||
                        res.status == MapperResult::Status::DeadReckoned))
    return false;
  if (graph_.startSubmap(base, stamp, trajectory_.size())) {
    // An optimization moved the map frame under the robot: carry the
    // mapper's other poses along.
    applyGraph();
    const Pose2D corrected = graph_.poseGraph().nodes()[graph_.current().node];
    const Pose2D delta = corrected.compose(base.inverse());
    if (last_update_pose_) last_update_pose_ = delta.compose(*last_update_pose_);
    if (delta.norm() > 0 || delta.theta != 0) stretch_.clear();  // the estimate jumped
    base = corrected;  // the scan's integration draws what it writes into first
  }
  return true;
}

bool Mapper::mapUpdateDue(const MapperResult& res, const Pose2D& base, bool new_submap) const {
  if (new_submap) return true;  // a submap starts with its anchor scan
  if (res.reanchored) return true;
  if (res.status == MapperResult::Status::RegistrationFailed) return false;
  if (!last_update_pose_) return true;
  const Pose2D d = last_update_pose_->between(base);
  return d.norm() >= std::max(options_.map_update_distance, update_distance_) ||
         std::abs(d.theta) >= options_.map_update_angle;
}

void Mapper::integrate(const Scan& scan, const std::vector<WeightedPoint>& points,
                       const MapperResult& res) {
  builder_.build(scan, res.laser_pose, scratch_);
  drawWhereWritten(scratch_);
  grid_.integrate(scratch_);
  if (options_.loop_closure.enabled) {
    graph_.addScan(scan, res.laser_pose, scratch_, points);
  } else {
    kept_scans_.emplace_back(scan, res.laser_pose);
    if (!kept_scans_.back().exact()) map_is_kept_scans_ = false;
  }
  last_update_pose_ = res.base_pose;
  if (options_.map_update_range_fraction > 0)
    update_distance_ = options_.map_update_range_fraction * medianRange(scan);
  ++integrated_;
  ++map_version_;
}

std::optional<uint64_t> Mapper::admitScan(Scan& scan, const std::optional<Pose2D>& odom,
                                          MapperResult& res) {
  applyRatedRange(scan, options_.sensor);
  res.message = rejection(scan);
  // A rejected scan is no registration, but the robot moved meanwhile.
  const bool backwards = last_stamp_ && scan.stamp < *last_stamp_;
  if (!backwards) trackMotion(odom);
  if (!res.message.empty()) {
    if (!backwards) ++scans_since_placed_;
    return std::nullopt;
  }
  last_stamp_ = scan.stamp;
  return scan_count_++;
}

MapperResult Mapper::addScan(const Scan& input, const std::optional<Pose2D>& odom) {
  if (relocalizer_) return localizeScan(input, odom);
  const auto t0 = std::chrono::steady_clock::now();
  MapperResult res;
  auto done = [&]() {
    res.processing_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return res;
  };
  Scan scan = input;
  finished_ = false;  // a scan after finish() reopens the last submap
  const std::optional<uint64_t> admitted = admitScan(scan, odom, res);
  if (!admitted) return done();
  const uint64_t index = *admitted;

  // Predict; one deskewed scan for both the registration points and the
  // local map: a map drawn from the raw scan disagrees with points that were
  // deskewed (Decisions: deskewing, in bench/RESULTS.md).
  res.predicted_base_pose = predictor_.predict(scan.stamp, odom);
  if (options_.deskew) deskewScan(scan, sweepTurnRate(scan, res.predicted_base_pose, trajectory_));
  const std::vector<WeightedPoint> points = builder_.hitPoints(scan);
  const bool measured = predictor_.model() == MotionModel::Odometry && odom;
  const RegistrationOptions &near = registration_.options(),
                            &far = unmeasured_registration_.options();
  drawWhereRead(points, res.predicted_base_pose.compose(scan.sensor_pose),
                std::max(near.window_xy, far.window_xy),
                std::max(near.window_theta, far.window_theta));
  Pose2D base = registerScan(scan, points, measured, odom, index, res);
  if (res.status != MapperResult::Status::RegistrationFailed || res.reanchored) {
    since_placed_.clear();
    scans_since_placed_ = 0;
    last_placed_stamp_ = scan.stamp;
  } else {
    ++scans_since_placed_;
  }
  if (options_.loop_closure.enabled && res.status == MapperResult::Status::Registered)
    graph_.addRegistration(res.registration.cov, base, scan.sensor_pose);
  const bool new_submap = placeInGraph(base, scan.stamp, res);
  res.base_pose = base;
  res.laser_pose = base.compose(scan.sensor_pose);
  res.map_updated = mapUpdateDue(res, base, new_submap);
  if (res.map_updated) integrate(scan, points, res);
  if (options_.reference == RegistrationReferenceKind::PreviousScan &&
      res.status != MapperResult::Status::RegistrationFailed) {
    if (!res.map_updated) builder_.build(scan, res.laser_pose, scratch_);
    previous_.clear();
    previous_.integrate(scratch_);
  }
  predictor_.update(scan.stamp, base, odom);
  if (odom && (res.status != MapperResult::Status::RegistrationFailed || res.reanchored))
    stretch_.add(odometry_so_far_, base, *odom);
  trajectory_.push_back({scan.stamp, res.laser_pose, base, res.registration.score});
  if (options_.loop_closure.enabled) graph_.addEntry(base);
  return done();
}

}  // namespace fuzzy_slam
