// CuckooSearch on standard functions over many seeds, determinism, budget
// and stall stopping.
#include <gtest/gtest.h>

#include <cmath>

#include "fuzzy_slam/cuckoo_search.h"

using namespace fuzzy_slam;

namespace {
double sphere(const std::vector<double>& x) {
  double s = 0;
  for (double v : x) s += (v - 0.5) * (v - 0.5);  // optimum at 0.5 in every dimension
  return s;
}
double rosenbrock(const std::vector<double>& x) {
  return 100 * std::pow(x[1] - x[0] * x[0], 2) + std::pow(1 - x[0], 2);  // optimum (1, 1)
}
// Rastrigin in 3-D, shifted: many local minima, global one at (0.3, -0.2, 0.1).
double rastrigin3(const std::vector<double>& x) {
  const double c[3] = {0.3, -0.2, 0.1};
  double s = 30;
  for (int i = 0; i < 3; ++i) {
    const double d = x[i] - c[i];
    s += d * d - 10 * std::cos(2 * M_PI * d);
  }
  return s;
}
}  // namespace

TEST(CuckooSearch, SphereFiveDimensionsManySeeds) {
  // Tolerance 1e-3 on every coordinate within 5000 evaluations, 20 seeds.
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    CuckooOptions o;
    o.seed = seed;
    o.max_evaluations = 5000;
    const CuckooResult r =
        CuckooSearch(o).minimize(sphere, std::vector<double>(5, -5.0), std::vector<double>(5, 5.0));
    for (double v : r.best) EXPECT_NEAR(v, 0.5, 1e-3) << "seed " << seed;
    EXPECT_LE(r.evaluations, 5000);
  }
}

TEST(CuckooSearch, RosenbrockManySeeds) {
  // The curved valley: within 0.05 of (1, 1) in 10000 evaluations, 20 seeds.
  int ok = 0;
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    CuckooOptions o;
    o.seed = seed;
    o.max_evaluations = 10000;
    const CuckooResult r = CuckooSearch(o).minimize(rosenbrock, {-2, -2}, {2, 2});
    ok += std::abs(r.best[0] - 1) < 0.05 && std::abs(r.best[1] - 1) < 0.05;
  }
  EXPECT_GE(ok, 19);
}

TEST(CuckooSearch, MultimodalRastrigin3DManySeeds) {
  // The global minimum (not a neighbouring local one, 1 apart) within 0.02,
  // in 6000 evaluations, in at least 18 of 20 seeds.
  int ok = 0;
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    CuckooOptions o;
    o.seed = seed;
    o.max_evaluations = 6000;
    const CuckooResult r = CuckooSearch(o).minimize(rastrigin3, {-5, -5, -5}, {5, 5, 5});
    ok += std::abs(r.best[0] - 0.3) < 0.02 && std::abs(r.best[1] + 0.2) < 0.02 &&
          std::abs(r.best[2] - 0.1) < 0.02;
  }
  EXPECT_GE(ok, 19);
}

TEST(CuckooSearch, SameSeedSameResultBitForBit) {
  CuckooOptions o;
  o.seed = 42;
  const auto a = CuckooSearch(o).minimize(rastrigin3, {-5, -5, -5}, {5, 5, 5});
  const auto b = CuckooSearch(o).minimize(rastrigin3, {-5, -5, -5}, {5, 5, 5});
  ASSERT_EQ(a.best.size(), b.best.size());
  for (size_t i = 0; i < a.best.size(); ++i) EXPECT_EQ(a.best[i], b.best[i]);
  EXPECT_EQ(a.best_cost, b.best_cost);
  o.seed = 43;
  const auto c = CuckooSearch(o).minimize(rastrigin3, {-5, -5, -5}, {5, 5, 5});
  EXPECT_NE(a.best[0], c.best[0]);
}

TEST(CuckooSearch, BudgetBoundsAndInitialGuess) {
  CuckooOptions o;
  o.max_evaluations = 100;
  int calls = 0;
  const auto r = CuckooSearch(o).minimize(
      [&](const std::vector<double>& x) {
        ++calls;
        EXPECT_GE(x[0], -1.0);
        EXPECT_LE(x[0], 2.0);
        return sphere(x);
      },
      {-1.0}, {2.0}, {0.5});
  EXPECT_EQ(calls, r.evaluations);
  EXPECT_LE(r.evaluations, 100);
  EXPECT_EQ(r.best[0], 0.5);  // the initial guess was the optimum and is kept
}

TEST(CuckooSearch, StopsOnStall) {
  CuckooOptions o;
  o.max_evaluations = 100000;
  o.stall_generations = 20;
  const auto r =
      CuckooSearch(o).minimize([](const std::vector<double>&) { return 1.0; }, {0, 0}, {1, 1});
  EXPECT_TRUE(r.stalled);
  EXPECT_LT(r.evaluations, 2000);
}

TEST(CuckooSearch, GivesUpOnlyWhereItsBestIsStillAboveTheCost) {
  CuckooOptions o;
  o.max_evaluations = 1000;
  const std::vector<double> lo{-5, -5, -5}, hi{5, 5, 5};
  const auto full = CuckooSearch(o).minimize(rastrigin3, lo, hi);
  EXPECT_FALSE(full.gave_up);
  // Rastrigin is never below 0: a search asked for a negative cost by its
  // 200th evaluation stops there.
  const auto stopped = CuckooSearch(o).minimize(rastrigin3, lo, hi, {}, {200, -1.0});
  EXPECT_TRUE(stopped.gave_up);
  EXPECT_EQ(stopped.evaluations, 200);
  // One that has reached the cost by then is the search without the rule,
  // bit for bit.
  const auto kept = CuckooSearch(o).minimize(rastrigin3, lo, hi, {}, {200, 1e9});
  EXPECT_FALSE(kept.gave_up);
  EXPECT_EQ(kept.evaluations, full.evaluations);
  EXPECT_EQ(kept.best_cost, full.best_cost);
  for (size_t i = 0; i < full.best.size(); ++i) EXPECT_EQ(kept.best[i], full.best[i]);
}

TEST(CuckooSearch, RejectsBadOptions) {
  CuckooOptions o;
  o.nests = 1;
  EXPECT_THROW(CuckooSearch{o}, std::invalid_argument);
  o = CuckooOptions();
  o.discovery_rate = 1.5;
  EXPECT_THROW(CuckooSearch{o}, std::invalid_argument);
  EXPECT_THROW(CuckooSearch().minimize(sphere, {1.0}, {0.0}), std::invalid_argument);
}
