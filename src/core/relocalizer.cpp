#include "fuzzy_slam/relocalizer.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <stdexcept>

#include "fuzzy_slam/parameter_table.h"

namespace fuzzy_slam {

void validate(const RelocalizationOptions& o) {
  checkRanges(relocalizationParameters(), o);
}

Relocalizer::Relocalizer(const FuzzyGrid& map, const RelocalizationOptions& options,
                         const LoopClosureOptions& loops, const RegistrationOptions& fine,
                         const OdometryErrorModel& odometry, const DriftBound& unmeasured)
    : map_(map),
      options_((validate(options), options)),
      loops_(loops),
      fine_(fine),
      odometry_(odometry),
      unmeasured_(unmeasured) {
  // The polish judges its own score, as the loop detector's (loop_closure.h).
  fine_.min_score = 0.0;
  fine_.min_overlap = 0.0;
  fine_.crop_tolerance = 0.0;
  has_map_ = map_.bounds(min_ix_, min_iy_, max_ix_, max_iy_);
  if (has_map_ && std::max(max_ix_ - min_ix_, max_iy_ - min_iy_) >= 65535)
    throw std::invalid_argument("relocalization: the map is wider than 65535 cells");
}

Relocalizer::~Relocalizer() = default;

const BoundLevels& Relocalizer::levels() {
  if (!levels_)
    levels_ = std::make_unique<BoundLevels>(
        map_, min_ix_, min_iy_, max_ix_, max_iy_, options_.pyramid_levels, fine_.match_layer,
        freeTranslations(map_, min_ix_, min_iy_, max_ix_, max_iy_));
  return *levels_;
}

std::unique_ptr<PoseSearch> Relocalizer::start(const std::vector<WeightedPoint>& points,
                                               uint64_t seed) {
  std::vector<WeightedPoint> sub =
      uniformSubsample(points, static_cast<size_t>(options_.max_points));
  for (WeightedPoint& wp : sub) wp.w = 1.f;  // as registration counts them
  // Every heading, a step apart that moves the points about a cell.
  const int n = static_cast<int>(std::ceil(2 * M_PI / headingStep(sub, map_.resolution())));
  std::vector<double> headings(static_cast<size_t>(n));
  for (int h = 0; h < n; ++h) headings[static_cast<size_t>(h)] = -M_PI + 2 * M_PI * h / n;
  return std::make_unique<PoseSearch>(
      levels(), map_, loops_, fine_, static_cast<size_t>(options_.max_bounds), std::move(sub),
      std::move(headings), seed, "the map", "relocalization/max_bounds");
}

size_t Relocalizer::memoryBytes() const {
  return (levels_ ? levels_->bytes() : 0) + (search_ ? search_->bytes() : 0);
}

void Relocalizer::reset() {
  hypothesis_.reset();
  hypothesis_odom_.reset();
  agreeing_ = 0;
  motion_.clear();
  scans_ = 0;
  search_.reset();
  lost_ = outside_ = false;
  levels_.reset();
}

GlobalMatch Relocalizer::search(const std::vector<WeightedPoint>& points, uint64_t seed) {
  if (!has_map_) {
    GlobalMatch m;
    m.reason = "no map to relocalize in";
    return m;
  }
  const std::unique_ptr<PoseSearch> s = start(points, seed);
  s->run(0);
  return s->result();
}

Relocalization Relocalizer::verify(const std::vector<WeightedPoint>& points,
                                   const Pose2D& sensor_pose, const std::optional<Pose2D>& odom,
                                   uint64_t seed) {
  // The hypothesis moved by the odometry since its scan: this scan must be
  // found there by the loop detector's search with its ambiguity check (a
  // window of at least loop_closure/window_*, holding the agreement
  // tolerance plus what the odometry can drift in its inner 80 %, as
  // Mapper::confirm).
  Relocalization out;
  const std::optional<Pose2D> step = odom && hypothesis_odom_
                                         ? std::optional<Pose2D>(hypothesis_odom_->between(*odom))
                                         : std::nullopt;
  DriftBound allowed{options_.agreement_xy, options_.agreement_theta};
  const DriftBound drift =
      step ? plausibleDrift(odometry_, motion_) : DriftBound{unmeasured_.xy, unmeasured_.theta};
  allowed.xy += drift.xy, allowed.theta += drift.theta;
  const Pose2D predicted = step ? hypothesis_->compose(*step) : *hypothesis_;
  constexpr double kInner = 0.8;
  LoopClosureOptions wide = loops_;
  wide.window_xy = std::max(wide.window_xy, allowed.xy / kInner);
  wide.window_theta = std::min(std::max(wide.window_theta, allowed.theta / kInner), 0.99 * M_PI);
  const LoopMatch r =
      LoopDetector(wide, fine_).match(points, map_, predicted.compose(sensor_pose), seed);
  const Pose2D base = r.pose.compose(sensor_pose.inverse());
  out.match.pose = r.pose, out.match.score = r.score, out.match.overlap = r.overlap;
  out.match.second_score = r.second_score, out.match.second_pose = r.second_pose;
  if (r.accepted && within(predicted.between(base), allowed)) {
    hypothesis_ = base;
    hypothesis_odom_ = odom;
    motion_.clear();
    ++agreeing_;
    return countAgreement(out, r.pose, "relocalized: " + std::to_string(agreeing_) + " scans agree",
                          "");
  }
  char buf[200];
  std::snprintf(buf, sizeof(buf),
                "the global optimum's next scan does not agree (%s; %.2f m / %.1f deg off "
                "the odometry); searching again",
                r.reason.c_str(), predicted.between(base).norm(),
                predicted.between(base).theta * 180 / M_PI);
  out.reason = buf;
  hypothesis_.reset();
  agreeing_ = 0;
  return out;
}

Relocalization Relocalizer::add(const std::vector<WeightedPoint>& points, const Pose2D& sensor_pose,
                                const std::optional<Pose2D>& odom, uint64_t seed) {
  if (odom && last_odom_) {
    const Pose2D d = last_odom_->between(*odom);
    motion_.add(d);
    search_motion_.add(d);
  }
  last_odom_ = odom;
  ++scans_;
  Relocalization out;
  if (hypothesis_) {
    out = verify(points, sensor_pose, odom, seed);
    if (out.agreeing > 0) return out;
  }
  if (!search_) {
    // A new global search starts on every search_every-th scan.
    if ((scans_ - 1) % static_cast<size_t>(options_.search_every) != 0) {
      if (out.reason.empty()) out.reason = "waiting for the next global search";
      out.lost = lost_;
      return out;
    }
    if (!has_map_) {
      out.reason = "no map to relocalize in";
      out.lost = lost_ = true;
      return out;
    }
    search_ = start(points, seed);
    search_odom_ = odom;
    search_sensor_ = sensor_pose;
    search_motion_.clear();
    search_scan_ = scans_;
  }
  // Without odometry nothing carries a searched scan's optimum to a later
  // scan: the search runs on its scan alone.
  const size_t before = search_->result().bounds;
  const int per_scan = outside_ ? options_.lost_bounds_per_scan : options_.bounds_per_scan;
  const bool done = search_->run(search_odom_ ? static_cast<size_t>(per_scan) : 0);
  out.bounds = search_->result().bounds - before;
  if (!done) {
    out.reason = "global search under way (" + std::to_string(scans_ - search_scan_ + 1) +
                 " scans, " + std::to_string(search_->result().bounds) + " bounds so far)";
    out.lost = lost_;
    return out;
  }
  out.match = search_->result();
  lost_ = !out.match.accepted;
  outside_ = lost_ && !search_->ambiguous();
  search_.reset();
  if (!out.match.accepted) {
    out.reason = out.match.reason;
    out.lost = true;
    return out;
  }
  // The optimum is the searched scan's; a later scan verifies it, moved by
  // the odometry since.
  hypothesis_ = out.match.pose.compose(search_sensor_.inverse());
  hypothesis_odom_ = search_odom_;
  motion_ = search_motion_;
  agreeing_ = 1;
  if (search_scan_ != scans_) {
    const GlobalMatch found = out.match;
    const size_t bounds = out.bounds;
    out = verify(points, sensor_pose, odom, seed);
    out.bounds = bounds;
    if (out.agreeing == 0) out.reason = "global optimum found; " + out.reason;
    if (!out.placed) out.match = found;
    return out;
  }
  return countAgreement(out, out.match.pose, "relocalized by one scan", "global optimum found; ");
}

Relocalization& Relocalizer::countAgreement(Relocalization& out, const Pose2D& laser,
                                            const std::string& placed_reason,
                                            const std::string& prefix) {
  out.agreeing = agreeing_;
  if (agreeing_ >= options_.agreeing_scans) {
    out.placed = true;
    out.laser_pose = laser;
    out.reason = placed_reason;
    reset();
    return out;
  }
  out.reason = prefix + std::to_string(agreeing_) + " of " +
               std::to_string(options_.agreeing_scans) + " scans agree";
  return out;
}

}  // namespace fuzzy_slam
