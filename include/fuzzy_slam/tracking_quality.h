// TrackingQuality: the mapper's self-check (issue 18). It watches the outcome
// of every registration and judges the last `window` of them: a high share of
// failed registrations or of weak ones (low fuzzy overlap score) means the run
// is going wrong (degraded, then failing), whatever the map looks like; a high
// share of corrections beyond what the odometry can drift (odometry_error.h)
// means scans and odometry disagree (degraded: one of them, or the laser
// mount, is wrong; scans that match unambiguously are kept). The Mapper keeps
// one; the offline runner writes its report into summary.json and stderr, the
// nodelet into /diagnostics.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <string>

namespace fuzzy_slam {

struct QualityOptions {
  size_t window = 100;       // registrations judged together (the last this many)
  size_t min_attempts = 20;  // fewer in the window: not judged yet (verdict good)
  double weak_score = 0.5;   // a registration scoring below this is weak
  // Shares of the window's registrations at which the verdict becomes
  // degraded (warn_*) or failing (fail_*). Defaults: Decisions: tracking
  // quality limits, in bench/RESULTS.md.
  double warn_failed = 0.1, fail_failed = 0.3;
  double warn_weak = 0.3, fail_weak = 0.6;
  double warn_implausible = 0.1;  // degraded at most
};
// Throws std::invalid_argument naming the bad field.
void validate(const QualityOptions& o);

enum class QualityVerdict { Good, Degraded, Failing };
std::string toString(QualityVerdict v);  // "good", "degraded", "failing"

// What the mapper did with one scan, as far as the quality check cares.
struct RegistrationOutcome {
  bool registered = false;  // false: the registration failed (or was refused)
  double score = 0.0;       // of the registration, when there was one
  // The registration corrected the odometry prediction by more than the
  // odometry can drift (measured motion only); `refused`: and was refused.
  bool implausible = false;
  bool refused = false;
  bool reacquired = false;  // placed by the wide search after a gap
  bool reanchored = false;  // a failed scan written at its predicted pose
};

// Counts over a set of registrations.
struct QualityFigures {
  size_t registrations = 0;  // attempts: registered + failed
  size_t failed = 0;
  size_t weak = 0;  // registered with a score below weak_score
  size_t implausible = 0;
  size_t refused = 0;  // implausible and ambiguous: not placed (part of failed)
  size_t reacquired = 0;
  size_t reanchored = 0;
  double failedShare() const { return share(failed); }
  double weakShare() const { return share(weak); }
  double implausibleShare() const { return share(implausible); }

 private:
  double share(size_t n) const {
    return registrations ? static_cast<double>(n) / static_cast<double>(registrations) : 0.0;
  }
};

struct QualityReport {
  QualityVerdict verdict = QualityVerdict::Good;
  std::string reason;  // what the verdict rests on, with the figures and limits
  QualityFigures figures;
};

class TrackingQuality {
 public:
  explicit TrackingQuality(QualityOptions options = QualityOptions());
  void record(const RegistrationOutcome& outcome);
  void reset();

  const QualityOptions& options() const { return options_; }
  // The whole run's counts.
  const QualityFigures& total() const { return total_; }
  // The last `window` registrations, judged.
  QualityReport recent() const { return judge(recent_); }
  // The worst window of the run so far (the run's verdict): a run that went
  // wrong for a while and recovered is still reported.
  const QualityReport& worst() const { return worst_; }

  // Its figures, for a state file.
  struct State {
    std::deque<RegistrationOutcome> window;
    QualityFigures recent, total;
    QualityReport worst;
    double worst_severity = -1.0;
  };
  State state() const { return {window_, recent_, total_, worst_, worst_severity_}; }
  void restore(State s) {
    window_ = std::move(s.window), recent_ = s.recent, total_ = s.total;
    worst_ = std::move(s.worst), worst_severity_ = s.worst_severity;
  }

 private:
  QualityReport judge(const QualityFigures& f) const;
  // How far past its limits a window is (the largest share over its fail
  // limit, twice the warn limit for implausible corrections); orders windows
  // of the same verdict.
  double severity(const QualityFigures& f) const;
  void count(QualityFigures& f, const RegistrationOutcome& o, int sign) const;

  QualityOptions options_;
  std::deque<RegistrationOutcome> window_;
  QualityFigures recent_, total_;
  QualityReport worst_;
  double worst_severity_ = -1.0;
};

}  // namespace fuzzy_slam
