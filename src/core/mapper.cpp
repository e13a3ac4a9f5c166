#include "fuzzy_slam/mapper.h"

#include "fuzzy_slam/parameter_table.h"
#include "fuzzy_slam/scan_deskew.h"

#include <algorithm>
#include <chrono>
#include <cmath>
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
      grid_(options_.local_map.resolution, options_.unknown_level,
            hitPositionsFor(options_.registration)),
      previous_(options_.local_map.resolution, options_.unknown_level,
                hitPositionsFor(options_.registration)),
      graph_(options_.loop_closure, options_.registration, builder_, options_.unknown_level,
             options_.seed) {}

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
  graph_.clear();
  finished_ = false;
  ++map_version_;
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
  if (graph_.staleness() > kFinalRebuildShift) graph_.markMoved(grid_);
  if (!graph_.renderStale(grid_)) return false;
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
  if (graph_.staleness() > options_.loop_closure.rebuild_shift) graph_.markMoved(grid_);
}

void Mapper::renderNear(const Pose2D& laser) {
  if (options_.loop_closure.enabled && graph_.renderNear(grid_, {laser.x, laser.y})) ++map_version_;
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
                            bool measured, uint64_t index, MapperResult& res) {
  const Pose2D& predicted = res.predicted_base_pose;
  if (grid_.empty()) {
    res.status = MapperResult::Status::Initialized;
    return predicted;
  }
  const FuzzyGrid& reference =
      options_.reference == RegistrationReferenceKind::PreviousScan ? previous_ : grid_;
  // Only measured motion (odometry) earns the small window; a velocity
  // model's guess, or none, searches the wide one (MapperOptions). An
  // optimum at the window's edge is kept as it is: searching again around
  // it finds false optima in corridors, refusing it loses runs (Decisions:
  // optimum at the window's edge).
  const ScanRegistration& reg = measured ? registration_ : unmeasured_registration_;
  res.registration = reg.registerScan(points, reference, predicted.compose(scan.sensor_pose),
                                      options_.seed + index);
  // A registered scan takes the registration's pose as it is, not fused
  // with the odometry: the covariance's scale is not calibrated enough to
  // weigh the two (Decisions: no odometry fusion).
  if (res.registration.ok) {
    res.status = MapperResult::Status::Registered;
    consecutive_failures_ = 0;
    return res.registration.pose.compose(scan.sensor_pose.inverse());
  }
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
  return predicted;
}

bool Mapper::placeInGraph(Pose2D& base, const Pose2D& sensor, double stamp,
                          const MapperResult& res) {
  if (!options_.loop_closure.enabled) return false;
  if (!trajectory_.empty()) graph_.extendPath(trajectory_.back().base_pose, base);
  if (!graph_.submapDue(res.status == MapperResult::Status::RegistrationFailed)) return false;
  if (graph_.startSubmap(base, stamp, trajectory_.size())) {
    // An optimization moved the map frame under the robot: carry the
    // mapper's other poses along.
    applyGraph();
    const Pose2D corrected = graph_.poseGraph().nodes()[graph_.current().node];
    const Pose2D delta = corrected.compose(base.inverse());
    if (last_update_pose_) last_update_pose_ = delta.compose(*last_update_pose_);
    base = corrected;
    renderNear(base.compose(sensor));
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
  grid_.integrate(scratch_);
  if (options_.loop_closure.enabled) graph_.addScan(scan, res.laser_pose, scratch_, points);
  last_update_pose_ = res.base_pose;
  if (options_.map_update_range_fraction > 0)
    update_distance_ = options_.map_update_range_fraction * medianRange(scan);
  ++integrated_;
  ++map_version_;
}

MapperResult Mapper::addScan(const Scan& input, const std::optional<Pose2D>& odom) {
  const auto t0 = std::chrono::steady_clock::now();
  MapperResult res;
  auto done = [&]() {
    res.processing_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return res;
  };
  Scan scan = input;
  applyRatedRange(scan, options_.sensor);
  finished_ = false;  // a scan after finish() reopens the last submap
  res.message = rejection(scan);
  if (!res.message.empty()) return done();
  last_stamp_ = scan.stamp;
  const uint64_t index = scan_count_++;

  // Predict; one deskewed scan for both the registration points and the
  // local map: a map drawn from the raw scan disagrees with points that were
  // deskewed (Decisions: deskewing, in bench/RESULTS.md).
  res.predicted_base_pose = predictor_.predict(scan.stamp, odom);
  if (options_.deskew) deskewScan(scan, sweepTurnRate(scan, res.predicted_base_pose));
  const std::vector<WeightedPoint> points = builder_.hitPoints(scan);
  const bool measured = predictor_.model() == MotionModel::Odometry && odom;
  renderNear(res.predicted_base_pose.compose(scan.sensor_pose));
  Pose2D base = registerScan(scan, points, measured, index, res);
  const bool new_submap = placeInGraph(base, scan.sensor_pose, scan.stamp, res);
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
  trajectory_.push_back({scan.stamp, res.laser_pose, base, res.registration.score});
  if (options_.loop_closure.enabled) graph_.addEntry(base);
  return done();
}

}  // namespace fuzzy_slam
