#include "fuzzy_slam/cuckoo_search.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>

#include "fuzzy_slam/parameter_table.h"

namespace fuzzy_slam {

void validate(const CuckooOptions& o) {
  checkRanges(cuckooParameters(), o);
  requireNotBelow("cuckoo/max_evaluations", o.max_evaluations, "cuckoo/nests", o.nests);
}

CuckooSearch::CuckooSearch(CuckooOptions options) : options_(options) {
  validate(options_);
}

namespace {

// Mantegna's algorithm for a Levy-stable step of index beta:
// step = u / |v|^(1/beta), u ~ N(0, sigma_u^2), v ~ N(0, 1).
double mantegnaSigma(double beta) {
  const double num = std::tgamma(1 + beta) * std::sin(M_PI * beta / 2);
  const double den = std::tgamma((1 + beta) / 2) * beta * std::pow(2.0, (beta - 1) / 2);
  return std::pow(num / den, 1.0 / beta);
}

}  // namespace

CuckooResult CuckooSearch::minimize(const Cost& cost, const std::vector<double>& lower,
                                    const std::vector<double>& upper,
                                    const std::vector<double>& initial,
                                    const CuckooGiveUp& give_up) const {
  const size_t dim = lower.size();
  if (dim == 0 || upper.size() != dim) throw std::invalid_argument("cuckoo: bad bounds");
  for (size_t d = 0; d < dim; ++d)
    if (!(upper[d] >= lower[d])) throw std::invalid_argument("cuckoo: upper < lower");
  if (!initial.empty() && initial.size() != dim) throw std::invalid_argument("cuckoo: bad initial");

  // One engine per call, seeded from the options: the same seed gives the
  // same result bit for bit (std::mt19937_64 is specified by the standard;
  // the distributions below are our own transforms of its output).
  std::mt19937_64 rng(options_.seed);
  auto uniform = [&]() { return (rng() >> 11) * (1.0 / 9007199254740992.0); };
  auto normal = [&]() {  // Box-Muller, portable (std::normal_distribution is not)
    double u1 = uniform();
    while (u1 <= 1e-300) u1 = uniform();
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  };
  const double sigma_u = mantegnaSigma(options_.levy_beta);
  auto clampTo = [&](std::vector<double>& x) {
    for (size_t d = 0; d < dim; ++d) x[d] = std::clamp(x[d], lower[d], upper[d]);
  };

  CuckooResult res;
  const int n = options_.nests;
  std::vector<std::vector<double>> nests(n, std::vector<double>(dim));
  std::vector<double> costs(n);
  int budget = options_.max_evaluations;
  // The best cost so far, for give_up.
  double lowest = std::numeric_limits<double>::infinity();
  auto evaluate = [&](const std::vector<double>& x) {
    const double c = cost(x);
    lowest = std::min(lowest, c);
    if (++res.evaluations == give_up.evaluations && lowest > give_up.cost) {
      res.gave_up = true;
      budget = res.evaluations;  // the loops below end here
    }
    return c;
  };
  for (int i = 0; i < n; ++i) {
    if (i == 0 && !initial.empty()) {
      nests[i] = initial;
      clampTo(nests[i]);
    } else {
      for (size_t d = 0; d < dim; ++d) nests[i][d] = lower[d] + uniform() * (upper[d] - lower[d]);
    }
    costs[i] = evaluate(nests[i]);
  }
  auto bestIndex = [&]() { return std::min_element(costs.begin(), costs.end()) - costs.begin(); };
  size_t best = bestIndex();
  double last_best = costs[best];
  int stall = 0;

  std::vector<double> trial(dim);
  while (res.evaluations < budget) {
    ++res.generations;
    // 1. Levy flights: a new egg from each nest, x + alpha * L * (x - best)
    //    * N(0, 1) (the step of Yang & Deb's reference implementation: it
    //    shrinks as the nests gather around the best), kept if better than a
    //    randomly chosen nest.
    for (int i = 0; i < n && res.evaluations < budget; ++i) {
      for (size_t d = 0; d < dim; ++d) {
        const double levy =
            sigma_u * normal() / std::pow(std::abs(normal()) + 1e-300, 1.0 / options_.levy_beta);
        trial[d] =
            nests[i][d] + options_.step_scale * levy * (nests[i][d] - nests[best][d]) * normal();
      }
      clampTo(trial);
      const double c = evaluate(trial);
      if (c < costs[i]) {  // greedy, as in the reference implementation
        nests[i] = trial;
        costs[i] = c;
      }
    }
    best = bestIndex();
    // 2. Discovery: each coordinate of each nest is found out with
    //    probability pa and rebuilt by a biased random walk,
    //    x + r * (x_p - x_q) with random nests p, q; kept if better.
    std::vector<int> perm1(n), perm2(n);
    std::iota(perm1.begin(), perm1.end(), 0);
    std::iota(perm2.begin(), perm2.end(), 0);
    for (int i = n - 1; i > 0; --i) {
      std::swap(perm1[i], perm1[static_cast<int>(uniform() * (i + 1)) % (i + 1)]);
      std::swap(perm2[i], perm2[static_cast<int>(uniform() * (i + 1)) % (i + 1)]);
    }
    for (int i = 0; i < n && res.evaluations < budget; ++i) {
      const double r = uniform();
      bool moved = false;
      for (size_t d = 0; d < dim; ++d) {
        trial[d] = nests[i][d];
        if (uniform() < options_.discovery_rate) {
          trial[d] += r * (nests[perm1[i]][d] - nests[perm2[i]][d]);
          moved = true;
        }
      }
      if (!moved) continue;
      clampTo(trial);
      const double c = evaluate(trial);
      if (c < costs[i]) {
        nests[i] = trial;
        costs[i] = c;
      }
    }
    best = bestIndex();
    if (options_.stall_generations > 0) {
      if (last_best - costs[best] > options_.stall_tolerance) {
        stall = 0;
        last_best = costs[best];
      } else if (++stall >= options_.stall_generations) {
        res.stalled = true;
        break;
      }
    }
  }
  res.best = nests[best];
  res.best_cost = costs[best];
  res.nests = std::move(nests);
  res.nest_costs = std::move(costs);
  return res;
}

}  // namespace fuzzy_slam
