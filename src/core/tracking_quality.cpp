#include "fuzzy_slam/tracking_quality.h"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

#include "fuzzy_slam/parameter_table.h"

namespace fuzzy_slam {

void validate(const QualityOptions& o) {
  checkRanges(qualityParameters(), o);
  // What relates two of them.
  auto notAbove = [](const char* name, double v, const char* other, double w) {
    if (v > w)
      throwParameterError(
          name, parameterNumber(v) + " is above " + other + " (" + parameterNumber(w) + ")");
  };
  notAbove("quality/min_registrations", double(o.min_attempts), "quality/window", double(o.window));
  notAbove("quality/warn_failed", o.warn_failed, "quality/fail_failed", o.fail_failed);
  notAbove("quality/warn_weak", o.warn_weak, "quality/fail_weak", o.fail_weak);
}

std::string toString(QualityVerdict v) {
  switch (v) {
    case QualityVerdict::Good:
      return "good";
    case QualityVerdict::Degraded:
      return "degraded";
    case QualityVerdict::Failing:
      return "failing";
  }
  return "?";
}

TrackingQuality::TrackingQuality(QualityOptions options) : options_(options) {
  validate(options_);
  reset();
}

void TrackingQuality::reset() {
  window_.clear();
  recent_ = total_ = QualityFigures();
  worst_ = judge(recent_);
  worst_severity_ = -1.0;
}

void TrackingQuality::count(QualityFigures& f, const RegistrationOutcome& o, int sign) const {
  auto add = [sign](size_t& n, bool yes) {
    if (yes) n = static_cast<size_t>(static_cast<long long>(n) + sign);
  };
  add(f.registrations, true);
  add(f.failed, !o.registered);
  add(f.weak, o.registered && o.score < options_.weak_score);
  add(f.implausible, o.implausible);
  add(f.refused, o.refused);
  add(f.reacquired, o.reacquired);
  add(f.reanchored, o.reanchored);
}

void TrackingQuality::record(const RegistrationOutcome& o) {
  count(total_, o, +1);
  count(recent_, o, +1);
  window_.push_back(o);
  if (window_.size() > options_.window) {
    count(recent_, window_.front(), -1);
    window_.pop_front();
  }
  if (recent_.registrations < options_.min_attempts) return;
  const double s = severity(recent_);
  const QualityReport now = judge(recent_);
  if (now.verdict > worst_.verdict || (now.verdict == worst_.verdict && s > worst_severity_)) {
    worst_ = now;
    worst_severity_ = s;
  }
}

double TrackingQuality::severity(const QualityFigures& f) const {
  return std::max({f.failedShare() / options_.fail_failed, f.weakShare() / options_.fail_weak,
                   f.implausibleShare() / (2 * options_.warn_implausible)});
}

QualityReport TrackingQuality::judge(const QualityFigures& f) const {
  QualityReport r;
  r.figures = f;
  char buf[160];
  if (f.registrations < options_.min_attempts) {
    std::snprintf(buf, sizeof(buf), "%zu registrations, too few to judge (%zu needed)",
                  f.registrations, options_.min_attempts);
    r.reason = buf;
    return r;
  }
  struct Check {
    double share, warn, fail;
    const char* what;
  };
  const Check checks[] = {
      {f.failedShare(), options_.warn_failed, options_.fail_failed, "failed"},
      {f.weakShare(), options_.warn_weak, options_.fail_weak, "scored below weak_score"},
      {f.implausibleShare(), options_.warn_implausible, 2.0,  // never failing
       "corrected the odometry by more than it can drift (check the odometry and the laser "
       "mount)"},
  };
  std::string over;
  for (const Check& c : checks) {
    const QualityVerdict v = c.share >= c.fail   ? QualityVerdict::Failing
                             : c.share >= c.warn ? QualityVerdict::Degraded
                                                 : QualityVerdict::Good;
    if (v == QualityVerdict::Good) continue;
    r.verdict = std::max(r.verdict, v);
    std::snprintf(buf, sizeof(buf), "%.0f %% %s (limit %.0f %%)", 100 * c.share, c.what,
                  100 * (v == QualityVerdict::Failing ? c.fail : c.warn));
    over += (over.empty() ? "" : ", ") + std::string(buf);
  }
  std::snprintf(buf, sizeof(buf), "of %zu registrations: ", f.registrations);
  if (over.empty()) {
    std::snprintf(
        buf, sizeof(buf), "of %zu registrations %.0f %% failed, %.0f %% weak, %.0f %% implausible",
        f.registrations, 100 * f.failedShare(), 100 * f.weakShare(), 100 * f.implausibleShare());
    r.reason = buf;
  } else {
    r.reason = buf + over;
  }
  return r;
}

}  // namespace fuzzy_slam
