// Mapper in localization (MapperOptions::mode): the map frozen, each scan
// tracked in it by the mapper's own registration, the robot placed by the
// relocalizer's global search at the start and whenever tracking is lost.
#include <chrono>
#include <cmath>
#include <cstdio>

#include "fuzzy_slam/mapper.h"
#include "fuzzy_slam/scan_deskew.h"

namespace fuzzy_slam {

std::string toString(LocalizationState s) {
  switch (s) {
    case LocalizationState::Localized:
      return "localized";
    case LocalizationState::Relocalizing:
      return "relocalizing";
    case LocalizationState::Lost:
      return "lost";
    default:
      return "off";
  }
}

void Mapper::startLocalization() {
  // The last submap's loops, and the map drawn where the graph puts it: what
  // is frozen is the finished map.
  finish();
  refreshMap();
  relocalizer_ = std::make_unique<Relocalizer>(
      grid_, options_.relocalization, options_.loop_closure, options_.registration,
      options_.odometry_error,
      DriftBound{options_.unmeasured_window_xy, options_.unmeasured_window_theta});
  restartTracking();
  motion_odom_.reset();
  odometry_so_far_.clear();
  last_stamp_.reset();
  localized_.clear();
  localization_ = grid_.empty() ? LocalizationState::Lost : LocalizationState::Relocalizing;
  localization_reason_ = grid_.empty() ? "no map to localize in" : "unknown pose";
}

void Mapper::resumeByRelocalization() {
  startLocalization();
  map_when_placed_ = relocalizer_ != nullptr && !grid_.empty();
}

MapperResult Mapper::localizeScan(const Scan& input, const std::optional<Pose2D>& odom) {
  const auto t0 = std::chrono::steady_clock::now();
  MapperResult res;
  auto done = [&]() {
    res.localization = localization_;
    res.processing_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return res;
  };
  Scan scan = input;
  const std::optional<uint64_t> admitted = admitScan(scan, odom, res);
  if (!admitted) return done();
  const uint64_t index = *admitted;
  const bool tracking = localization_ == LocalizationState::Localized;
  const bool measured = predictor_.model() == MotionModel::Odometry && odom;
  if (tracking) res.predicted_base_pose = predictor_.predict(scan.stamp, odom);
  if (options_.deskew && tracking)
    deskewScan(scan, sweepTurnRate(scan, res.predicted_base_pose, localized_));
  const std::vector<WeightedPoint> points = builder_.hitPoints(scan);

  Pose2D base = res.predicted_base_pose;
  bool placed = false;
  if (tracking) {
    // The mapper's tracking against the frozen map (gaps, implausible
    // corrections, the quality check); nothing is written.
    base = registerScan(scan, points, measured, odom, index, res);
    res.reanchored = false;
    placed = res.status == MapperResult::Status::Registered ||
             res.status == MapperResult::Status::DeadReckoned;
    unregistered_in_a_row_ =
        res.status == MapperResult::Status::Registered ? 0 : unregistered_in_a_row_ + 1;
    const QualityReport recent = quality_.recent();
    const bool failing = recent.verdict == QualityVerdict::Failing;
    const bool unregistered = options_.max_consecutive_failures > 0 &&
                              unregistered_in_a_row_ >= options_.max_consecutive_failures;
    const std::string elsewhere =
        failing || unregistered || res.status != MapperResult::Status::Registered
            ? std::string()
            : trackedElsewhere(points, base.compose(scan.sensor_pose), res.registration.score,
                               options_.seed + index);
    if (failing || unregistered || !elsewhere.empty()) {
      // A kidnapped robot, or one the map no longer explains: search globally.
      localization_ = LocalizationState::Relocalizing;
      localization_reason_ =
          failing        ? "tracking failing (" + recent.reason + ")"
          : unregistered ? std::to_string(unregistered_in_a_row_) + " scans in a row not registered"
                         : elsewhere;
      res.message = "lost: " + localization_reason_ + "; relocalizing";
      relocalizer_->reset();
      placed = false;
    }
  } else {
    const Relocalization r =
        relocalizer_->add(points, scan.sensor_pose, odom, options_.seed + index);
    res.registration.pose = r.match.pose;
    res.registration.score = r.match.score;
    res.registration.overlap = r.match.overlap;
    res.registration.evaluations = static_cast<int>(r.bounds);
    localization_reason_ = r.reason;
    if (r.placed) {
      restartTracking();
      tracking_score_ = r.match.score;
      scans_since_check_ = 0;
      base = r.laser_pose.compose(scan.sensor_pose.inverse());
      res.registration.ok = true;
      res.status = MapperResult::Status::Registered;
      res.relocalized = placed = true;
      res.message = r.reason;
      localization_ = LocalizationState::Localized;
    } else {
      res.registration.failure = r.reason;
      res.status = MapperResult::Status::RegistrationFailed;
      localization_ = r.lost ? LocalizationState::Lost : LocalizationState::Relocalizing;
      res.message = toString(localization_) + ": " + r.reason;
    }
  }
  if (placed) {
    since_placed_.clear();
    scans_since_placed_ = 0;
    last_placed_stamp_ = scan.stamp;
    predictor_.update(scan.stamp, base, odom);
    if (odom) stretch_.add(odometry_so_far_, base, *odom);
    localized_.push_back(
        {scan.stamp, base.compose(scan.sensor_pose), base, res.registration.score});
    if (map_when_placed_ && res.relocalized) {
      // Resuming: the next scan is mapped, predicted from this one's pose.
      relocalizer_.reset();
      map_when_placed_ = false;
      localization_ = LocalizationState::Off;
      res.message += "; mapping resumes here";
    }
  } else {
    ++scans_since_placed_;
  }
  res.base_pose = base;
  res.laser_pose = base.compose(scan.sensor_pose);
  return done();
}

std::string Mapper::trackedElsewhere(const std::vector<WeightedPoint>& points, const Pose2D& laser,
                                     double score, uint64_t seed) {
  const int every = options_.relocalization.check_every;
  if (every <= 0) return "";
  const LoopClosureOptions& lc = options_.loop_closure;
  const bool low = score < lc.ambiguity_ratio * tracking_score_;
  ++scans_since_check_;
  tracking_score_ += (score - tracking_score_) / every;
  if (!low || scans_since_check_ < static_cast<size_t>(every)) return "";
  // A look-alike place matches the walls, not what stands along them: the
  // global search finds the scan's unambiguous optimum elsewhere.
  scans_since_check_ = 0;
  const GlobalMatch g = relocalizer_->search(points, seed);
  const Pose2D moved = laser.between(g.pose);
  if (!g.accepted || g.score <= score ||
      within(moved, DriftBound{lc.ambiguity_distance, lc.ambiguity_angle}))
    return "";
  const double away = moved.norm(), turned = std::fabs(moved.theta);
  char buf[200];
  std::snprintf(buf, sizeof(buf),
                "the global search places the scan %.2f m / %.0f deg from the tracked pose "
                "(score %.2f there, %.2f tracked)",
                away, turned * 180 / M_PI, g.score, score);
  return buf;
}

}  // namespace fuzzy_slam
