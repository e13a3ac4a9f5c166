// The tracking-quality self-check and the odometry error model (issue 18
// item 6): verdicts from the shares of failed, weak and implausible
// registrations against their limits, the worst window kept, the drift bound
// and the estimate held against the odometry over a stretch of path.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "fuzzy_slam/odometry_error.h"
#include "fuzzy_slam/tracking_quality.h"

using namespace fuzzy_slam;

namespace {
RegistrationOutcome registered(double score) {
  RegistrationOutcome o;
  o.registered = true;
  o.score = score;
  return o;
}
RegistrationOutcome failed() {
  return RegistrationOutcome();
}
}  // namespace

TEST(TrackingQuality, GoodRunIsGood) {
  TrackingQuality q;
  for (int i = 0; i < 300; ++i) q.record(registered(0.8));
  EXPECT_EQ(q.recent().verdict, QualityVerdict::Good);
  EXPECT_EQ(q.worst().verdict, QualityVerdict::Good);
  EXPECT_EQ(q.total().registrations, 300u);
  EXPECT_EQ(q.recent().figures.registrations, 100u);  // the window
}

TEST(TrackingQuality, SharesAgainstLimitsGiveTheVerdict) {
  QualityOptions o;  // window 100, failed: warn 10 %, fail 30 %
  TrackingQuality q(o);
  for (int i = 0; i < 100; ++i) q.record(registered(0.8));
  // 15 of the last 100 fail: degraded, and the reason says by how much.
  for (int i = 0; i < 15; ++i) q.record(failed());
  QualityReport r = q.recent();
  EXPECT_EQ(r.verdict, QualityVerdict::Degraded);
  EXPECT_EQ(r.figures.failed, 15u);
  EXPECT_NE(r.reason.find("15 % failed (limit 10 %)"), std::string::npos) << r.reason;
  // 30 of 100: failing.
  for (int i = 0; i < 15; ++i) q.record(failed());
  EXPECT_EQ(q.recent().verdict, QualityVerdict::Failing);
  // A whole window of good registrations later the recent verdict is good
  // again, the run's (worst window) stays failing.
  for (int i = 0; i < 100; ++i) q.record(registered(0.8));
  EXPECT_EQ(q.recent().verdict, QualityVerdict::Good);
  EXPECT_EQ(q.worst().verdict, QualityVerdict::Failing);
  EXPECT_EQ(q.worst().figures.failed, 30u);
  EXPECT_EQ(q.total().failed, 30u);
  q.reset();
  EXPECT_EQ(q.worst().verdict, QualityVerdict::Good);
  EXPECT_EQ(q.total().registrations, 0u);
}

TEST(TrackingQuality, WeakScoresAndImplausibleCorrectionsCount) {
  TrackingQuality q;  // weak below 0.5: warn 30 %, fail 60 %; implausible: warn 10 %
  for (int i = 0; i < 100; ++i) q.record(registered(i < 35 ? 0.4 : 0.8));
  EXPECT_EQ(q.recent().verdict, QualityVerdict::Degraded);
  EXPECT_EQ(q.recent().figures.weak, 35u);
  // Scans that disagree with the odometry, however many, only warn: the
  // scans matched unambiguously, one of the two is wrong.
  TrackingQuality p;
  for (int i = 0; i < 100; ++i) {
    RegistrationOutcome o = registered(0.8);
    o.implausible = true;
    p.record(o);
  }
  EXPECT_EQ(p.recent().verdict, QualityVerdict::Degraded);
  EXPECT_NE(p.recent().reason.find("more than it can drift"), std::string::npos);
}

TEST(TrackingQuality, TooFewRegistrationsAreNotJudged) {
  TrackingQuality q;  // min_attempts 20
  for (int i = 0; i < 19; ++i) q.record(failed());
  EXPECT_EQ(q.recent().verdict, QualityVerdict::Good);
  EXPECT_NE(q.recent().reason.find("too few"), std::string::npos);
  q.record(failed());
  EXPECT_EQ(q.recent().verdict, QualityVerdict::Failing);
}

TEST(TrackingQuality, RejectsInvalidOptions) {
  QualityOptions o;
  o.warn_failed = 0.5;  // above fail_failed
  EXPECT_THROW(TrackingQuality{o}, std::invalid_argument);
  o = QualityOptions();
  o.min_attempts = o.window + 1;
  EXPECT_THROW(TrackingQuality{o}, std::invalid_argument);
  OdometryErrorModel m;
  m.stretch = 0;
  EXPECT_THROW(validate(m), std::invalid_argument);
}

TEST(OdometryError, DriftGrowsWithPathAndTurn) {
  OdometryErrorModel m;  // 0.1 m/m, 0.05 rad/rad, 1 deg/m, slack 0.1 m / 2.5 deg
  MotionSince s;
  EXPECT_EQ(plausibleDrift(m, s).xy, 0.0);
  for (int i = 0; i < 10; ++i) s.add(Pose2D(1.0, 0.0, M_PI / 10));
  EXPECT_NEAR(s.path, 10.0, 1e-9);
  EXPECT_NEAR(s.turned, M_PI, 1e-9);
  const DriftBound d = plausibleDrift(m, s);
  const double theta = 0.05 * M_PI + 10 * M_PI / 180;
  EXPECT_NEAR(d.theta, theta, 1e-9);
  // Position: per metre, plus the heading error's lever over the path.
  EXPECT_NEAR(d.xy, 0.1 * 10 + 0.5 * theta * 10, 1e-9);
  const DriftBound c = plausibleCorrection(m, s);
  EXPECT_NEAR(c.xy, d.xy + 0.1, 1e-9);
  EXPECT_NEAR(c.theta, d.theta + 2.5 * M_PI / 180, 1e-9);
  EXPECT_TRUE(within(Pose2D(0.5, 0.5, 0.1), c));
  EXPECT_FALSE(within(Pose2D(0.0, 0.0, 0.5), c));
}

TEST(OdometryError, StretchHoldsTheEstimateAgainstTheOdometry) {
  // Odometry: 0.5 m per scan straight ahead. The estimate agrees, then
  // drifts 5 cm sideways per scan.
  OdometryStretch stretch(5.0);
  MotionSince so_far;
  Pose2D odom, est;
  for (int i = 0; i < 30; ++i) {
    if (i > 0) {
      so_far.add(Pose2D(0.5, 0, 0));
      odom = odom.compose(Pose2D(0.5, 0, 0));
      est = est.compose(Pose2D(0.5, i >= 20 ? 0.05 : 0.0, 0));
    }
    const auto c = stretch.check(so_far, est, odom);
    if (i == 0) {
      EXPECT_FALSE(c);
    } else {
      ASSERT_TRUE(c);
      // The stretch starts at least 5 m back (10 scans) and not much more.
      EXPECT_GE(c->motion.path, std::min(5.0, 0.5 * i) - 1e-9);
      EXPECT_LE(c->motion.path, 5.5 + 1e-9);
      if (i < 20) {
        EXPECT_NEAR(c->disagreement.norm(), 0.0, 1e-9);
      }
    }
    stretch.add(so_far, est, odom);
  }
  // The last 10 scans each 5 cm off: 0.5 m sideways over the stretch.
  const auto c = stretch.check(so_far, est, odom);
  EXPECT_NEAR(std::abs(c->disagreement.y), 0.5, 0.06);
}
