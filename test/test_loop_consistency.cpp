// Loop consistency: two loops that agree are taken together, a loop that
// contradicts the held one leaves it held, a held loop expires, and whether
// a loop must wait follows its score, its window and its correction.
#include <gtest/gtest.h>

#include <cmath>

#include "fuzzy_slam/loop_consistency.h"

using namespace fuzzy_slam;

namespace {

// A square of four 5 m legs driven once and 5 m on: node k every 5 m, so the
// nodes 4 and 5 come back to the nodes 0 and 1. The graph's estimate has the
// nodes from 2 on `drift` m off in x and y (the error of the long way round,
// between the targets and the queries); sequential edges as measured.
struct Square {
  std::vector<Pose2D> truth;
  PoseGraph graph;
  explicit Square(double drift) {
    Pose2D p;
    for (int k = 0; k < 6; ++k) {
      truth.push_back(p);
      p = p.compose({5.0, 0.0, k < 3 ? M_PI / 2 : 0.0});
    }
    // The corner after the third leg turns back onto the first leg.
    truth[4] = {0.0, 0.0, 0.0}, truth[5] = {5.0, 0.0, 0.0};
    LoopClosureOptions o;
    for (size_t k = 0; k < truth.size(); ++k) {
      const Pose2D& t = truth[k];
      const double off = k >= 2 ? drift : 0.0;
      graph.addNode({t.x + off, t.y + off, t.theta});
    }
    for (size_t k = 1; k < truth.size(); ++k) {
      PoseGraphEdge e;
      e.from = k - 1, e.to = k;
      e.measurement = graph.nodes()[k - 1].between(graph.nodes()[k]);
      e.information = sequentialInformation(e.measurement, o);
      graph.addEdge(e);
    }
  }
  // The loop from `target` to `query` as the truth has it, moved by `error`.
  LoopHypothesis loop(size_t query, size_t target, Pose2D error = {}) const {
    LoopHypothesis h;
    h.query_node = query, h.target_node = target;
    h.edge = truth[target].between(truth[query]).compose(error);
    h.cov = Eigen::Matrix3d::Identity() * 0.03 * 0.03;
    h.cov(2, 2) = std::pow(0.5 * M_PI / 180, 2);
    return h;
  }
};

LoopMatch matchAt(double score, const Pose2D& pose, double window_xy) {
  LoopMatch m;
  m.accepted = true;
  m.score = score;
  m.pose = pose;
  m.window.xy = window_xy;
  return m;
}

}  // namespace

TEST(LoopConsistency, TwoRightLoopsAgreeWhateverTheDrift) {
  // Both loops see the same drift, so their cycle closes even where the
  // drift is far beyond the loops' sigmas.
  for (const double drift : {0.0, 0.5}) {
    const Square sq(drift);
    const double chi2 = cycleChi2(sq.graph, sq.loop(4, 0), sq.loop(5, 1));
    EXPECT_LT(chi2, 1.0) << "drift " << drift;
    LoopClosureOptions o;
    LoopConsistency c(o);
    c.hold({7, 4, sq.loop(4, 0)});
    EXPECT_EQ(c.takeAgreeing(sq.graph, sq.loop(5, 1)), std::vector<size_t>{7});
    EXPECT_TRUE(c.pending().empty());
  }
}

TEST(LoopConsistency, ALoopThatContradictsTheHeldOneLeavesItWaiting) {
  const Square sq(0.5);
  LoopClosureOptions o;
  LoopConsistency c(o);
  c.hold({7, 4, sq.loop(4, 0)});
  // A lookalike 1 m along the corridor: the cycle is 1 m open.
  const LoopHypothesis wrong = sq.loop(5, 1, {1.0, 0.0, 0.0});
  EXPECT_GT(cycleChi2(sq.graph, sq.loop(4, 0), wrong), o.consistency_chi2);
  EXPECT_TRUE(c.takeAgreeing(sq.graph, wrong).empty());
  ASSERT_EQ(c.pending().size(), 1u);
  EXPECT_EQ(c.pending()[0].id, 7u);
  // A loop of the same query submap to another target is no second opinion,
  // though its cycle closes.
  EXPECT_LT(cycleChi2(sq.graph, sq.loop(4, 0), sq.loop(4, 1)), 1.0);
  EXPECT_TRUE(c.takeAgreeing(sq.graph, sq.loop(4, 1)).empty());
  EXPECT_EQ(c.takeAgreeing(sq.graph, sq.loop(5, 1)), std::vector<size_t>{7});
}

TEST(LoopConsistency, AHeldLoopExpiresAfterConsistencySubmaps) {
  const Square sq(0.0);
  LoopClosureOptions o;
  o.consistency_submaps = 3;
  LoopConsistency c(o);
  c.hold({7, 4, sq.loop(4, 0)});
  c.hold({9, 5, sq.loop(5, 1)});
  EXPECT_TRUE(c.expire(7).empty());
  EXPECT_EQ(c.expire(8), std::vector<size_t>{7});
  ASSERT_EQ(c.pending().size(), 1u);
  EXPECT_EQ(c.pending()[0].id, 9u);
  EXPECT_EQ(c.expire(9), std::vector<size_t>{9});
  EXPECT_TRUE(c.pending().empty());
}

TEST(LoopConsistency, AWeakScoreOrALargeCorrectionMustWait) {
  LoopClosureOptions o;
  o.min_score = 0.6;
  o.hold_correction = 0.0;
  const Pose2D predicted(1.0, 2.0, 0.1);
  const Pose2D far = predicted.compose({1.2, 0.0, 0.0});
  EXPECT_TRUE(LoopConsistency(o).mustWait(matchAt(0.5, predicted, 2.0), predicted));
  EXPECT_FALSE(LoopConsistency(o).mustWait(matchAt(0.7, far, 2.0), predicted));
  o.hold_correction = 0.5;  // 1 m of the 2 m half-width
  EXPECT_TRUE(LoopConsistency(o).mustWait(matchAt(0.7, far, 2.0), predicted));
  EXPECT_FALSE(LoopConsistency(o).mustWait(matchAt(0.7, far, 3.0), predicted));
}

TEST(LoopConsistency, AWindowCutAtTheLargestMustWaitWhenHeldBeyondIt) {
  // A strong match, no larger correction than its neighbours: only the cut
  // window (the chain's uncertainty beyond max_window_xy) makes it wait, and
  // only with hold_beyond_window (without, the detector refuses it unsearched).
  LoopClosureOptions o;
  o.hold_beyond_window = false;
  const Pose2D predicted(1.0, 2.0, 0.1);
  LoopMatch cut = matchAt(0.8, predicted.compose({2.0, 0.0, 0.0}), o.max_window_xy);
  cut.window.covers_uncertainty = false;
  LoopMatch covered = cut;
  covered.window.covers_uncertainty = true;
  EXPECT_FALSE(LoopConsistency(o).mustWait(cut, predicted));
  o.hold_beyond_window = true;
  EXPECT_TRUE(LoopConsistency(o).mustWait(cut, predicted));
  EXPECT_FALSE(LoopConsistency(o).mustWait(covered, predicted));
}
