// Loop closure: the pose graph leaves a consistent graph alone and discounts
// a wrong edge; a square loop driven with drifting odometry is closed; in a
// long featureless corridor no wrong loop is accepted.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>

#include "fuzzy_slam/mapper.h"
#include "fuzzy_slam/pose_graph.h"
#include "synthetic_world.h"

using namespace fuzzy_slam;
using namespace fuzzy_slam::testing;

namespace {

// Straight legs and in-place left turns: `legs` legs of `leg` m, 0.1 m and
// 10 deg per scan.
std::vector<Pose2D> squareRoute(Pose2D start, double leg, int legs, double tail) {
  std::vector<Pose2D> p{start};
  auto forward = [&](double d) {
    for (int i = 0; i < static_cast<int>(std::lround(d / 0.1)); ++i)
      p.push_back(p.back().compose({0.1, 0, 0}));
  };
  for (int l = 0; l < legs; ++l) {
    forward(leg);
    for (int i = 0; i < 9; ++i) p.push_back(p.back().compose({0, 0, 10.0 * M_PI / 180}));
  }
  forward(tail);
  return p;
}

// Odometry errors: length and turn scale, noise sigmas (m, rad), a turn bias
// per step (rad).
struct OdometryError {
  double length = 1.03, turn = 0.96, noise_xy = 0.002, noise_theta = 0.004, bias = 0.002;
};

// Runs the mapper along `truth` with odometry that is 3 % long, turns 4 %
// short and is noisy (or as `err` says), and returns it.
Mapper drive(const World& w, const std::vector<Pose2D>& truth, MapperOptions o,
             const OdometryError& err = OdometryError()) {
  Mapper m(o);
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0, 1);
  Pose2D odom;
  for (size_t i = 0; i < truth.size(); ++i) {
    if (i > 0) {
      const Pose2D d = truth[i - 1].between(truth[i]);
      odom = odom.compose(Pose2D(d.x * err.length + err.noise_xy * n(rng), err.noise_xy * n(rng),
                                 d.theta * err.turn + err.noise_theta * n(rng) + err.bias));
    }
    const MapperResult r = m.addScan(
        makeScan(w, truth[i], LaserSpec(), 0.01, static_cast<uint32_t>(i), 0.1 * i), odom);
    EXPECT_NE(r.status, MapperResult::Status::Rejected) << r.message;
  }
  return m;
}

// Every accepted loop edge against the truth of its two anchors.
double worstLoopError(const Mapper& m, const std::vector<Pose2D>& truth) {
  double worst = 0.0;
  for (const PoseGraphEdge& e : m.submapGraph().poseGraph().edges()) {
    if (e.kind != EdgeKind::Loop) continue;
    const Submap* a = nullptr;
    const Submap* b = nullptr;
    for (const Submap& s : m.submapGraph().submaps()) {
      if (s.node == e.from) a = &s;
      if (s.node == e.to) b = &s;
    }
    const Pose2D t = truth[a->first_scan].between(truth[b->first_scan]);
    worst = std::max(worst, std::hypot(t.x - e.measurement.x, t.y - e.measurement.y));
  }
  return worst;
}

MapperOptions loopOptions() {
  MapperOptions o;
  o.loop_closure.enabled = true;
  o.loop_closure.submap_distance = 3.0;
  return o;
}

// A square hall 4 m wide around a 6 m block, with pillars at random places
// beside the path so that places differ.
World pillaredHall() {
  World w;
  w.addBox(-2, -2, 12, 12);
  w.addBox(2, 2, 8, 8);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  for (int side = 0; side < 4; ++side)
    for (double s = 0.5; s < 10; s += 1.0 + u(rng)) {
      const double off = (u(rng) < 0.5 ? -1 : 1) * (1.0 + 0.6 * u(rng)), size = 0.15 + 0.2 * u(rng);
      const Pose2D frame = side == 0   ? Pose2D(0, 0, 0)
                           : side == 1 ? Pose2D(10, 0, M_PI / 2)
                           : side == 2 ? Pose2D(10, 10, M_PI)
                                       : Pose2D(0, 10, -M_PI / 2);
      const Point2D c = frame.transform({s, off});
      w.addBox(c.x - size, c.y - size, c.x + size, c.y + size);
    }
  return w;
}

}  // namespace

TEST(PoseGraph, ConsistentGraphIsLeftUnchanged) {
  PoseGraph g;
  const std::vector<Pose2D> truth = {{0, 0, 0}, {2, 0, M_PI / 2}, {2, 2, M_PI}, {0, 2, -M_PI / 2}};
  for (const auto& p : truth) g.addNode(p);
  for (size_t i = 0; i < truth.size(); ++i) {
    PoseGraphEdge e;
    e.from = i, e.to = (i + 1) % truth.size();
    e.measurement = truth[e.from].between(truth[e.to]);
    e.kind = e.to == 0 ? EdgeKind::Loop : EdgeKind::Sequential;
    e.information = Eigen::Vector3d(400, 400, 3000).asDiagonal();
    g.addEdge(e);
  }
  const PoseGraphReport rep = g.optimize();
  EXPECT_LT(rep.final_chi2, 1e-9);
  EXPECT_LT(rep.max_shift, 1e-6);
  for (size_t i = 0; i < truth.size(); ++i) {
    EXPECT_NEAR(g.nodes()[i].x, truth[i].x, 1e-6);
    EXPECT_NEAR(g.nodes()[i].y, truth[i].y, 1e-6);
    EXPECT_NEAR(normalizeAngle(g.nodes()[i].theta - truth[i].theta), 0.0, 1e-6);
  }
}

namespace {
// A drifted square, its sequential edges only: truth[i] as measurements,
// the estimate drifting 3 cm and 0.01 rad per step as nodes.
PoseGraph driftedSquare(std::vector<Pose2D>& truth) {
  PoseGraph g;
  truth.clear();
  for (int i = 0; i < 12; ++i)
    truth.push_back(Pose2D(i < 6 ? i : 11 - i, i < 6 ? 0 : 1, i < 6 ? 0 : M_PI));
  Pose2D est = truth[0];
  g.addNode(est);
  for (size_t i = 1; i < truth.size(); ++i) {
    PoseGraphEdge e;
    e.from = i - 1, e.to = i;
    e.measurement = truth[i - 1].between(truth[i]);
    est = est.compose(e.measurement).compose(Pose2D(0.03, 0.0, 0.01));  // drift
    g.addNode(est);
    e.information = Eigen::Vector3d(100, 100, 1000).asDiagonal();
    g.addEdge(e);
  }
  return g;
}

PoseGraphEdge loopEdge(const std::vector<Pose2D>& truth, size_t from, size_t to,
                       const Pose2D& error = Pose2D()) {
  PoseGraphEdge e;
  e.from = from, e.to = to, e.kind = EdgeKind::Loop;
  e.measurement = truth[from].between(truth[to]).compose(error);
  e.information = Eigen::Vector3d(1000, 1000, 10000).asDiagonal();
  return e;
}

// driftedSquare with two new loop edges from edge `first` on: a right one
// (0 -> 11) and a wrong one (2 -> 9, 0.5 m off, as the two wrong loops on
// intel over 20 seeds).
PoseGraph rightAndWrongLoops(std::vector<Pose2D>& truth, size_t& first) {
  PoseGraph g = driftedSquare(truth);
  first = g.edges().size();
  g.addEdge(loopEdge(truth, 0, 11));
  g.addEdge(loopEdge(truth, 2, 9, Pose2D(0.5, 0, 0)));
  return g;
}
}  // namespace

TEST(PoseGraph, RobustKernelDiscountsAWrongLoop) {
  // A drifted square closed by one right loop edge and one wrong one (1.5 m
  // off): the right one wins and the wrong one's weight collapses.
  std::vector<Pose2D> truth;
  PoseGraph g = driftedSquare(truth);
  g.addEdge(loopEdge(truth, 0, 11));
  g.addEdge(loopEdge(truth, 2, 9, Pose2D(1.5, 0, 0)));
  g.optimize();
  EXPECT_LT(std::hypot(g.nodes()[11].x - truth[11].x, g.nodes()[11].y - truth[11].y), 0.15);
  EXPECT_LT(g.edges().back().weight, 0.05);
  EXPECT_GT(g.edges()[g.edges().size() - 2].weight, 0.3);
}

TEST(PoseGraph, KeepsARightLoopThatClosesTheDrift) {
  // The drift (3 cm and 0.6 deg a step) puts the end far from where the loop
  // edge says (chi^2 above 100): a right loop bends the sequential edges
  // until it fits, so it is kept.
  std::vector<Pose2D> truth;
  PoseGraph g = driftedSquare(truth);
  const size_t first = g.edges().size();
  g.addEdge(loopEdge(truth, 0, 11));
  ASSERT_GT(g.chi2(g.edges().back()), 100.0);  // before the optimization
  const auto refused = g.optimizeRefusing(first, 9.0);
  EXPECT_TRUE(refused.empty());
  EXPECT_EQ(g.edges().size(), first + 1);
  EXPECT_LT(g.chi2(g.edges().back()), 9.0);
  EXPECT_LT(std::hypot(g.nodes()[11].x - truth[11].x, g.nodes()[11].y - truth[11].y), 0.1);
}

TEST(PoseGraph, RefusesALoopTheGraphDisagreesWith) {
  // A right loop and a wrong one added together: the wrong one is removed
  // and the graph is the one optimized without it.
  std::vector<Pose2D> truth;
  size_t first = 0;
  PoseGraph g = rightAndWrongLoops(truth, first);
  PoseGraph without = g;
  const auto refused = g.optimizeRefusing(first, 9.0);
  ASSERT_EQ(refused.size(), 1u);
  EXPECT_EQ(refused[0].index, first + 1);
  EXPECT_GT(refused[0].chi2, 9.0);
  ASSERT_EQ(g.edges().size(), first + 1);
  EXPECT_EQ(g.edges().back().from, 0u);
  // The same graph without the wrong edge, optimized from the same start.
  PoseGraph ref = driftedSquare(truth);
  ref.addEdge(loopEdge(truth, 0, 11));
  ref.optimize();
  for (size_t i = 0; i < truth.size(); ++i) {
    EXPECT_NEAR(g.nodes()[i].x, ref.nodes()[i].x, 1e-9);
    EXPECT_NEAR(g.nodes()[i].y, ref.nodes()[i].y, 1e-9);
  }
  // Without the check (max_chi2 0) the wrong edge stays and pulls.
  EXPECT_TRUE(without.optimizeRefusing(first, 0.0).empty());
  EXPECT_EQ(without.edges().size(), first + 2);
  EXPECT_GT(
      std::hypot(without.nodes()[9].x - ref.nodes()[9].x, without.nodes()[9].y - ref.nodes()[9].y),
      0.01);
}

TEST(PoseGraph, AnEdgeTiedToARefusedOneGoesWithIt) {
  // A right loop and a wrong one, and a third right one tied to the wrong
  // one (they stood together): the wrong one is refused, and the tied one
  // with it; untied, the third stays.
  std::vector<Pose2D> truth;
  size_t first = 0;
  PoseGraph g = rightAndWrongLoops(truth, first);
  g.addEdge(loopEdge(truth, 3, 8));
  PoseGraph untied = g;
  const auto refused = g.optimizeRefusing(first, 9.0, PoseGraphOptions(), {-1, 7, 7});
  ASSERT_EQ(refused.size(), 2u);
  EXPECT_EQ(refused[0].index, first + 1);
  EXPECT_FALSE(refused[0].tied);
  EXPECT_EQ(refused[1].index, first + 2);
  EXPECT_TRUE(refused[1].tied);
  ASSERT_EQ(g.edges().size(), first + 1);
  EXPECT_EQ(g.edges().back().from, 0u);
  // Untied, the third right one stays.
  const auto alone = untied.optimizeRefusing(first, 9.0);
  ASSERT_EQ(alone.size(), 1u);
  EXPECT_EQ(alone[0].index, first + 1);
  EXPECT_EQ(untied.edges().size(), first + 2);
}

TEST(PoseGraph, RefusingEveryNewLoopLeavesTheGraphAsItWas) {
  std::vector<Pose2D> truth;
  PoseGraph g = driftedSquare(truth);
  g.addEdge(loopEdge(truth, 0, 11));
  g.optimize();
  const std::vector<Pose2D> before = g.nodes();
  const size_t first = g.edges().size();
  g.addEdge(loopEdge(truth, 2, 9, Pose2D(0.5, 0, 0)));
  ASSERT_EQ(g.optimizeRefusing(first, 9.0).size(), 1u);
  EXPECT_EQ(g.edges().size(), first);
  for (size_t i = 0; i < before.size(); ++i) {
    EXPECT_EQ(g.nodes()[i].x, before[i].x);
    EXPECT_EQ(g.nodes()[i].y, before[i].y);
    EXPECT_EQ(g.nodes()[i].theta, before[i].theta);
  }
}

TEST(LoopClosure, ClosesASquareLoopWithDriftingOdometry) {
  // The robot drives once round and 4 m further.
  const World w = pillaredHall();
  const auto truth = squareRoute(Pose2D(0, 0, 0), 10.0, 4, 4.0);
  const Mapper on = drive(w, truth, loopOptions());
  ASSERT_GT(on.submapGraph().poseGraph().loopEdgeCount(), 0u);
  EXPECT_LT(worstLoopError(on, truth), 0.25);  // a wrong loop is > ambiguity_distance off
  const Pose2D end = on.trajectory().back().base_pose;
  const Pose2D ref = truth.front().between(truth.back());
  EXPECT_LT(std::hypot(end.x - ref.x, end.y - ref.y), 0.1);
  EXPECT_LT(std::abs(normalizeAngle(end.theta - ref.theta)), 2.0 * M_PI / 180);
  EXPECT_GT(on.submapGraph().optimizations(), 0u);
  // The global map is the union of the submaps: the rebuilt map still has
  // the walls where they are (registration against it keeps working).
  EXPECT_EQ(on.registrationFailures(), 0u);
}

TEST(LoopClosure, FinishClosesTheLastSubmap) {
  // Once round the hall, stopping just past the start: the last submap is
  // still open when the input ends, so only finish() looks for its loops.
  const World w = pillaredHall();
  const auto truth = squareRoute(Pose2D(0, 0, 0), 10.0, 4, 2.4);
  Mapper m = drive(w, truth, loopOptions());
  const size_t last = m.submapGraph().submaps().back().node;
  auto loopsIntoLast = [&]() {
    size_t n = 0;
    for (const PoseGraphEdge& e : m.submapGraph().poseGraph().edges())
      n += e.kind == EdgeKind::Loop && e.to == last;
    return n;
  };
  ASSERT_EQ(loopsIntoLast(), 0u);
  const size_t before = m.submapGraph().optimizations();
  EXPECT_TRUE(m.finish());
  EXPECT_GT(loopsIntoLast(), 0u);
  EXPECT_EQ(m.submapGraph().optimizations(), before + 1);
  EXPECT_LT(worstLoopError(m, truth), 0.25);
  const Pose2D end = m.trajectory().back().base_pose;
  const Pose2D ref = truth.front().between(truth.back());
  EXPECT_LT(std::hypot(end.x - ref.x, end.y - ref.y), 0.1);
  EXPECT_FALSE(m.finish()) << "a second finish has nothing left to close";
}

TEST(LoopClosure, RefreshMapBringsALaggingMapUpToDate) {
  // With live rebuilds off, the optimizations move the submaps but not the
  // map; refreshMap() rebuilds it once, and then there is nothing left.
  MapperOptions o = loopOptions();
  o.loop_closure.rebuild_shift = 1e9;
  Mapper m = drive(pillaredHall(), squareRoute(Pose2D(0, 0, 0), 10.0, 4, 4.0), o);
  ASSERT_GT(m.submapGraph().optimizations(), 0u);
  EXPECT_EQ(m.submapGraph().renders(), 0u);
  const uint64_t version = m.mapVersion();
  EXPECT_TRUE(m.refreshMap());
  EXPECT_EQ(m.submapGraph().renders(), 1u);
  EXPECT_GT(m.mapVersion(), version);
  EXPECT_FALSE(m.refreshMap());
  EXPECT_EQ(m.submapGraph().renders(), 1u);
}

TEST(LoopClosure, AcceptsNoWrongLoopInAFeaturelessCorridor) {
  // 30 m of straight corridor, 2 m wide; the robot goes down it and back.
  World w;
  w.addBox(-1, -1, 31, 1);
  std::vector<Pose2D> truth{Pose2D(0, 0, 0)};
  for (int i = 0; i < 290; ++i) truth.push_back(truth.back().compose({0.1, 0, 0}));
  for (int i = 0; i < 18; ++i) truth.push_back(truth.back().compose({0, 0, 10.0 * M_PI / 180}));
  for (int i = 0; i < 290; ++i) truth.push_back(truth.back().compose({0.1, 0, 0}));
  // Along a featureless corridor the registration cannot tell where it is
  // (aperture problem); a pull toward the odometry keeps the path.
  MapperOptions o = loopOptions();
  o.registration.prior_weight = 0.3;
  // Every candidate through the wide search and its ambiguity check (by
  // default one that continues an accepted loop is only verified nearby).
  o.loop_closure.track_neighbours = -1;
  const Mapper m = drive(w, truth, o);
  ASSERT_FALSE(m.submapGraph().loopCandidates().empty());
  size_t ambiguous = 0;
  double widest = 0.0;
  for (const auto& c : m.submapGraph().loopCandidates()) {
    ambiguous += c.reason.find("ambiguous") != std::string::npos;
    widest = std::max(widest, c.match.window.xy);
  }
  EXPECT_GT(ambiguous, 0u) << "the corridor's middle must be seen as ambiguous";
  // The windows grew with the path (metres along the corridor's lookalikes).
  EXPECT_GT(widest, 2.0 * o.loop_closure.window_xy);
  EXPECT_LT(worstLoopError(m, truth), 0.25);
}

namespace {
// The office mapped from three poses, and the points of a scan taken from
// `truth` (OfficeMatch::truth), for single loop matches.
struct OfficeMatch {
  OfficeMatch() {
    const World w = officeWorld();
    const LocalMapBuilder builder(ConfidenceModel(sensorProfile("urg04lx")), LocalMapOptions());
    for (const Pose2D& p : {Pose2D(0, 0, 0), Pose2D(0.5, 0.2, 0.5), Pose2D(-0.4, 0.3, -0.4)})
      grid.integrate(builder.build(makeScan(w, p, LaserSpec(), 0.01, 3), p));
    pts = builder.hitPoints(makeScan(w, truth, LaserSpec(), 0.01, 5));
  }
  FuzzyGrid grid{0.05};
  Pose2D truth{0.2, -0.1, 0.3};
  std::vector<WeightedPoint> pts;
};
}  // namespace

TEST(LoopDetector, RejectsAnOptimumAtTheEdgeOfTheWideWindow) {
  // The scan matched from a prediction that is off by a shift. Well inside
  // the 1 m window it is found and accepted; at 0.9 of the window it is found
  // but refused: an optimum there may be the flank of a better one beyond
  // the window.
  const OfficeMatch office;
  const FuzzyGrid& grid = office.grid;
  const Pose2D& truth = office.truth;
  const std::vector<WeightedPoint>& pts = office.pts;
  LoopClosureOptions refusing;
  refusing.hold_beyond_window = false;
  const LoopDetector detector{refusing, RegistrationOptions()};
  const LoopMatch inside = detector.match(pts, grid, truth.compose(Pose2D(-0.3, 0.2, 0.05)), 1);
  EXPECT_TRUE(inside.accepted) << inside.reason;
  // The same search in a window cut below the uncertainty it was grown for
  // is refused (without hold_beyond_window): a lookalike in it could not be
  // told from the place beyond.
  LoopWindow cut;
  cut.covers_uncertainty = false;
  const LoopMatch uncovered =
      detector.match(pts, grid, truth.compose(Pose2D(-0.3, 0.2, 0.05)), 1, cut);
  EXPECT_FALSE(uncovered.accepted);
  EXPECT_NE(uncovered.reason.find("beyond the largest window"), std::string::npos)
      << uncovered.reason;
  EXPECT_LT(std::hypot(inside.pose.x - truth.x, inside.pose.y - truth.y), 0.05);
  const LoopMatch edge = detector.match(pts, grid, truth.compose(Pose2D(-0.9, 0.0, 0.0)), 1);
  EXPECT_FALSE(edge.accepted);
  EXPECT_NE(edge.reason.find("edge of the search window"), std::string::npos) << edge.reason;
}

TEST(LoopDetector, SearchesAWindowCutAtTheLargestWhenItsLoopsAreHeld) {
  // With hold_beyond_window the cut window is searched like any other (the
  // loop consistency check then holds what it finds): the scan is found.
  const OfficeMatch office;
  LoopClosureOptions o;
  o.hold_beyond_window = true;
  const LoopDetector detector{o, RegistrationOptions()};
  LoopWindow cut;
  cut.covers_uncertainty = false;
  const LoopMatch m = detector.match(office.pts, office.grid,
                                     office.truth.compose(Pose2D(-0.3, 0.2, 0.05)), 1, cut);
  EXPECT_TRUE(m.accepted) << m.reason;
  EXPECT_FALSE(m.window.covers_uncertainty);
  EXPECT_LT(std::hypot(m.pose.x - office.truth.x, m.pose.y - office.truth.y), 0.05);
}

TEST(LoopDetector, RefusesEarlyWhereNoPoseComesNearTheBound) {
  // The office's scan (OfficeMatch) matched 6 m off the map: no pose of the
  // window puts its points on the grid. With early refusal the coarse search
  // stops after early_evaluations; without it the whole budget finds the
  // same nothing. A true match is found the same, bit for bit, with and
  // without it.
  const OfficeMatch office;
  const FuzzyGrid& grid = office.grid;
  const Pose2D& truth = office.truth;
  const std::vector<WeightedPoint>& pts = office.pts;
  LoopClosureOptions early, never;
  never.early_evaluations = 0;
  const LoopDetector with{early, RegistrationOptions()}, without{never, RegistrationOptions()};
  const Pose2D away = truth.compose(Pose2D(6.0, 0.0, 0.0));
  const LoopMatch cut = with.match(pts, grid, away, 1);
  EXPECT_FALSE(cut.accepted);
  EXPECT_NE(cut.reason.find("early_min_bound"), std::string::npos) << cut.reason;
  EXPECT_EQ(cut.evaluations, early.early_evaluations);
  const LoopMatch whole = without.match(pts, grid, away, 1);
  EXPECT_FALSE(whole.accepted);
  EXPECT_EQ(whole.evaluations, never.evaluations);
  const Pose2D near = truth.compose(Pose2D(-0.3, 0.2, 0.05));
  const LoopMatch a = with.match(pts, grid, near, 1), b = without.match(pts, grid, near, 1);
  EXPECT_TRUE(a.accepted) << a.reason;
  EXPECT_EQ(a.evaluations, b.evaluations);
  EXPECT_EQ(a.pose.x, b.pose.x);
  EXPECT_EQ(a.pose.y, b.pose.y);
  EXPECT_EQ(a.pose.theta, b.pose.theta);
  EXPECT_EQ(a.score, b.score);
}

namespace {
// A straight chain of `n` + 1 nodes 5 m apart with the sequential edges'
// error model.
PoseGraph straightChain(int n, const LoopClosureOptions& o) {
  PoseGraph g;
  for (int i = 0; i <= n; ++i) g.addNode(Pose2D(5.0 * i, 0, 0));
  for (int i = 1; i <= n; ++i) {
    PoseGraphEdge e;
    e.from = i - 1, e.to = i;
    e.measurement = Pose2D(5.0, 0, 0);
    e.information = sequentialInformation(e.measurement, o);
    g.addEdge(e);
  }
  return g;
}
}  // namespace

TEST(LoopWindow, GrowsWithThePathSinceTheLastLoop) {
  const LoopClosureOptions o;
  const double sigma_edge = o.sequential_sigma_xy + 5.0 * o.sequential_sigma_xy_per_m;
  PoseGraph g = straightChain(120, o);
  // Without a loop: the chain's sigma is the sum of its edges'.
  const auto u = chainUncertainty(g, 120);
  EXPECT_NEAR(u[0].xy, 120 * sigma_edge, 1e-9);
  EXPECT_NEAR(u[119].xy, sigma_edge, 1e-9);
  EXPECT_NEAR(u[120].xy, 0.0, 1e-12);
  // The window: the fixed one for a short chain, growing with it, capped.
  EXPECT_DOUBLE_EQ(loopWindow(u[118], o).xy, o.window_xy);
  EXPECT_DOUBLE_EQ(loopWindow(u[118], o).theta, o.window_theta);
  EXPECT_DOUBLE_EQ(loopWindow(u[0], o).xy, o.max_window_xy);
  double last = 0.0;
  for (int j = 120; j >= 0; --j) {
    const LoopWindow w = loopWindow(u[j], o);
    EXPECT_GE(w.xy, last);
    EXPECT_GE(w.theta, o.window_theta);
    EXPECT_LE(w.theta, o.max_window_theta);
    last = w.xy;
  }
  // 40 edges: window_sigmas times their summed sigmas, between the bounds.
  EXPECT_NEAR(loopWindow(u[80], o).xy, o.window_sigmas * 40 * sigma_edge, 1e-9);
  EXPECT_GT(loopWindow(u[80], o).xy, o.window_xy);
  EXPECT_LT(loopWindow(u[80], o).xy, o.max_window_xy);
  // Cut at the cap, a window no longer spans the uncertainty.
  EXPECT_TRUE(loopWindow(u[80], o).covers_uncertainty);
  ASSERT_GT(o.window_sigmas * u[0].xy, o.max_window_xy);
  EXPECT_FALSE(loopWindow(u[0], o).covers_uncertainty);

  // A loop accepted between node 60 and node 0 (a short loop edge): from a
  // query past it the window to node 0 grows with the path since node 60.
  PoseGraphEdge loop;
  loop.from = 0, loop.to = 60, loop.kind = EdgeKind::Loop;
  loop.measurement = Pose2D(300, 0, 0);
  const double cov[9] = {1e-4, 0, 0, 0, 1e-4, 0, 0, 0, 1e-5};
  loop.information = loopInformation(cov, o);
  g.addEdge(loop);
  const double sigma_loop = std::sqrt(1e-4 + o.loop_sigma_xy_min * o.loop_sigma_xy_min);
  last = 0.0;
  for (int q = 61; q <= 120; ++q) {
    const auto uq = chainUncertainty(g, q);
    EXPECT_NEAR(uq[0].xy, (q - 60) * sigma_edge + sigma_loop, 1e-6) << q;
    const LoopWindow w = loopWindow(uq[0], o);
    EXPECT_GE(w.xy, last);
    last = w.xy;
  }
  // 30 edges past the loop: a smaller window than the 90 edges without it.
  EXPECT_LT(loopWindow(chainUncertainty(g, 90)[0], o).xy,
            loopWindow(chainUncertainty(straightChain(120, o), 90)[0], o).xy);
}

TEST(LoopWindow, TheCandidateRadiusGrowsWithTheWindow) {
  // An older submap 6 m from the query's anchor by the estimate: beyond the
  // fixed search_radius, within it once the chain between them is long.
  const LoopClosureOptions o;
  ASSERT_LT(o.search_radius, 6.0);
  for (int n : {4, 100}) {
    PoseGraph g = straightChain(n, o);
    std::vector<SubmapPlace> places;
    for (int i = 0; i <= n; ++i)
      places.push_back({static_cast<size_t>(i), g.nodes()[i], 5.0 * i, 5.0 * i + 5.0, true});
    places.back().anchor = Pose2D(-6.0, 0, 0);  // back near the start
    const auto targets = chooseLoopTargets(places, n, g, o);
    if (n == 4) {
      EXPECT_TRUE(targets.empty());
    } else {
      ASSERT_FALSE(targets.empty());
      EXPECT_EQ(targets.front().submap, 0u);
      EXPECT_NEAR(targets.front().distance, 6.0, 1e-9);
      EXPECT_GT(targets.front().window.xy, 6.0 - o.search_radius + o.window_xy);
    }
  }
}

// Once round the pillared hall and 6 m on.
std::vector<Pose2D> hallRound() {
  return squareRoute(Pose2D(0, 0, 0), 10.0, 4, 6.0);
}

TEST(LoopClosure, ClosesALoopWithMetresOfDrift) {
  // The map follows the drifting odometry (registration confined to a
  // millimetre and a hundredth of a degree, no refinement), so after once
  // round the hall the estimate is metres from where the robot is: only a
  // window grown with the path since the start finds the loop. The error
  // model (sequential sigmas per metre) is this robot's: odometry alone, 3 %
  // long, turns 4 % short.
  const World w = pillaredHall();
  const auto truth = hallRound();
  MapperOptions o = loopOptions();
  o.registration.window_xy = 0.001;
  o.registration.window_theta = 0.0002;
  o.registration.refine_evaluations = 0;
  o.loop_closure.sequential_sigma_xy_per_m = 0.1;
  o.loop_closure.sequential_sigma_theta_per_m = 1.5 * M_PI / 180;
  // That sigma per metre already bounds this odometry's drift (3 % long and
  // the lever arm of turns 4 % short): one of it is the window.
  o.loop_closure.window_sigmas = 1.0;
  MapperOptions fixed = o;
  fixed.loop_closure.window_sigmas = 0.0;  // the fixed window_xy / window_theta
  MapperOptions dead = o;
  dead.loop_closure.enabled = false;
  OdometryError err;
  err.bias = 0.0, err.noise_xy = 0.001, err.noise_theta = 0.001;
  const Mapper drifting = drive(w, truth, dead, err);
  const Mapper off = drive(w, truth, fixed, err);
  const Mapper on = drive(w, truth, o, err);
  // The drift at the first return to the start.
  size_t back = 0;
  for (size_t i = truth.size() / 2; i < truth.size() && !back; ++i)
    if (std::hypot(truth[i].x, truth[i].y) < 0.5) back = i;
  ASSERT_GT(back, 0u);
  const Pose2D drifted = drifting.trajectory()[back].base_pose;
  EXPECT_GT(std::hypot(drifted.x - truth[back].x, drifted.y - truth[back].y), 1.5);
  // The grown window closes the loop, right; the fixed one leaves the drift.
  ASSERT_GT(on.submapGraph().poseGraph().loopEdgeCount(), 0u);
  EXPECT_LT(worstLoopError(on, truth), 0.25);
  double widest = 0.0;
  for (const auto& c : on.submapGraph().loopCandidates())
    if (c.accepted) widest = std::max(widest, c.match.window.xy);
  EXPECT_GT(widest, 1.5);
  const Pose2D end = on.trajectory().back().base_pose;
  const Pose2D ref = truth.front().between(truth.back());
  EXPECT_LT(std::hypot(end.x - ref.x, end.y - ref.y), 0.5);
  const Pose2D end_off = off.trajectory().back().base_pose;
  EXPECT_GT(std::hypot(end_off.x - ref.x, end_off.y - ref.y), 1.0);
}

TEST(LoopClosure, ALoopBeyondTheLargestWindowWaitsForASecondThatAgrees) {
  // Round the pillared hall with an error model far above this robot's
  // drift (as on a kilometre loop outdoors): 3 sigma of the chain at the
  // return is beyond the largest window, while the estimate is well inside
  // it. Without hold_beyond_window those candidates are refused unsearched;
  // with it each is searched in the largest window and held, and becomes an
  // edge only together with a later candidate that agrees with it.
  const auto truth = hallRound();
  MapperOptions o = loopOptions();
  o.loop_closure.sequential_sigma_xy_per_m = 0.1;
  o.loop_closure.max_window_xy = 3.0;
  o.loop_closure.hold_beyond_window = false;
  MapperOptions held = o;
  held.loop_closure.hold_beyond_window = true;
  const Mapper refused = drive(pillaredHall(), truth, o);
  const Mapper on = drive(pillaredHall(), truth, held);
  size_t beyond = 0;
  for (const auto& c : refused.submapGraph().loopCandidates())
    beyond += c.reason.find("uncertainty beyond the largest window") != std::string::npos;
  EXPECT_GT(beyond, 0u);
  EXPECT_EQ(refused.submapGraph().poseGraph().loopEdgeCount(), 0u);
  // No candidate of a cut window is an edge without one that agreed with it.
  size_t cut_accepted = 0;
  for (const auto& c : on.submapGraph().loopCandidates()) {
    if (!c.accepted || c.match.window.covers_uncertainty) continue;
    ++cut_accepted;
    EXPECT_NE(c.reason.find("agreed"), std::string::npos) << c.reason;
  }
  EXPECT_GT(cut_accepted, 0u);
  ASSERT_GT(on.submapGraph().poseGraph().loopEdgeCount(), 1u);
  EXPECT_LT(worstLoopError(on, truth), 0.25);
}

TEST(SequentialEdge, WithoutTheRegistrationsWeightItIsTheIsotropicEdge) {
  LoopClosureOptions o;
  const Pose2D d(3.0, 4.0, 0.2);
  Eigen::Matrix3d reg = Eigen::Matrix3d::Zero();
  reg(0, 0) = 0.5, reg(1, 1) = 1e-4, reg(2, 2) = 1e-3, reg(0, 1) = reg(1, 0) = 1e-3;
  const double sxy = o.sequential_sigma_xy + 5.0 * o.sequential_sigma_xy_per_m;
  const double st = o.sequential_sigma_theta + 5.0 * o.sequential_sigma_theta_per_m;
  ASSERT_EQ(o.sequential_registration_weight, 0.0);  // off by default
  const Eigen::Matrix3d info = sequentialInformation(d, o, reg);
  Eigen::Matrix3d expected = Eigen::Matrix3d::Zero();
  expected(0, 0) = expected(1, 1) = 1.0 / (sxy * sxy);
  expected(2, 2) = 1.0 / (st * st);
  EXPECT_TRUE(info == expected) << info;  // exactly
  EXPECT_TRUE(sequentialInformation(d, o) == expected);
  // Weighted: the covariance is the isotropic one plus weight times reg.
  o.sequential_registration_weight = 2.0;
  const Eigen::Matrix3d cov = sequentialInformation(d, o, reg).inverse();
  EXPECT_NEAR(cov(0, 0), sxy * sxy + 1.0, 1e-9);
  EXPECT_NEAR(cov(1, 1), sxy * sxy + 2e-4, 1e-9);
  EXPECT_NEAR(cov(0, 1), 2e-3, 1e-9);
  EXPECT_NEAR(cov(2, 2), st * st + 2e-3, 1e-9);
}

TEST(SequentialEdge, RegistrationSpreadIsInTheEndAnchorsFrame) {
  // Two scans uncertain along the map's x (a corridor along x); the anchor
  // heads along y, so in its frame the uncertainty is along its y.
  const double c1[9] = {0.04, 0, 0, 0, 1e-4, 0, 0, 0, 1e-6};
  const double c2[9] = {0.02, 0, 0, 0, 3e-4, 0, 0, 0, 3e-6};
  RegistrationSpread s;
  EXPECT_TRUE(s.covariance(RegistrationAccumulation::Sum, 0.0).isZero());
  s.add(c1, Pose2D(0, 0, 0), Pose2D());
  s.add(c2, Pose2D(1, 0, 0), Pose2D());
  const Eigen::Matrix3d sum = s.covariance(RegistrationAccumulation::Sum, M_PI / 2);
  EXPECT_NEAR(sum(1, 1), 0.06, 1e-12);
  EXPECT_NEAR(sum(0, 0), 4e-4, 1e-12);
  EXPECT_NEAR(sum(0, 1), 0.0, 1e-12);
  EXPECT_NEAR(sum(2, 2), 4e-6, 1e-15);
  EXPECT_NEAR(s.covariance(RegistrationAccumulation::Mean, M_PI / 2)(1, 1), 0.03, 1e-12);
  EXPECT_NEAR(s.covariance(RegistrationAccumulation::Last, M_PI / 2)(1, 1), 0.02, 1e-12);
  EXPECT_NEAR(s.covariance(RegistrationAccumulation::Last, 0.0)(0, 0), 0.02, 1e-12);
  // The base 0.2 m behind a laser with an uncertain heading: the heading's
  // variance reaches the base's position across the lever arm.
  RegistrationSpread lever;
  const double heading[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0.01};
  lever.add(heading, Pose2D(0, 0, 0), Pose2D(0.2, 0, 0));
  const Eigen::Matrix3d l = lever.covariance(RegistrationAccumulation::Last, 0.0);
  EXPECT_NEAR(l(1, 1), 0.04 * 0.01, 1e-12);
  EXPECT_NEAR(l(1, 2), -0.2 * 0.01, 1e-12);
  EXPECT_NEAR(l(0, 0), 0.0, 1e-12);
}

TEST(SequentialEdge, IsWeakerAlongAFeaturelessCorridorThanAcrossIt) {
  // 40 m of straight corridor, 2 m wide, its ends out of the laser's reach
  // from the middle: scan-to-map registration cannot tell how far along it
  // is, and with the registrations' weight the sequential edges say so.
  World w;
  w.addBox(-1, -1, 41, 1);
  std::vector<Pose2D> truth{Pose2D(0, 0, 0)};
  for (int i = 0; i < 350; ++i) truth.push_back(truth.back().compose({0.1, 0, 0}));
  // A pull toward the odometry keeps the path (as in the corridor above).
  MapperOptions o = loopOptions();
  o.registration.prior_weight = 0.3;
  OdometryError err;
  err.bias = 0.0;
  o.loop_closure.sequential_registration_weight = 10.0;
  const Mapper weighted = drive(w, truth, o, err);
  o.loop_closure.sequential_registration_weight = 0.0;
  const LoopClosureOptions iso = o.loop_closure;
  const Mapper isotropic = drive(w, truth, o, err);
  size_t middle = 0;
  for (const Mapper* m : {&weighted, &isotropic}) {
    const auto& edges = m->submapGraph().poseGraph().edges();
    const auto& nodes = m->submapGraph().poseGraph().nodes();
    ASSERT_GT(edges.size(), 8u);
    for (const PoseGraphEdge& e : edges) {
      ASSERT_EQ(e.kind, EdgeKind::Sequential);
      // The edges whose anchors see neither end of the corridor.
      const double x0 = nodes[e.from].x, x1 = nodes[e.to].x;
      if (std::min(x0, x1) < 12.0 || std::max(x0, x1) > 28.0) continue;
      if (m == &weighted) {
        ++middle;
        // The registrations' part of the covariance, along and across.
        const Eigen::Matrix3d reg =
            e.information.inverse() - sequentialInformation(e.measurement, iso).inverse();
        EXPECT_GT(reg(0, 0), 4.0 * reg(1, 1)) << "nodes " << e.from << "-" << e.to;
        EXPECT_GT(reg(1, 1), 0.0);
        EXPECT_GT(e.information(1, 1), 1.5 * e.information(0, 0))
            << "across vs along, nodes " << e.from << "-" << e.to;
      } else {
        EXPECT_EQ(e.information(0, 0), e.information(1, 1));
      }
    }
  }
  EXPECT_GE(middle, 3u);
}
