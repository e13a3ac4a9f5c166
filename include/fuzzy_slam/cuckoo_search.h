// Cuckoo search via Levy flights (Yang and Deb 2009), the optimizer the paper
// uses for registration. Generic over the cost and the dimension; it
// MINIMIZES the cost. Levy steps by Mantegna's algorithm.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

namespace fuzzy_slam {

struct CuckooOptions {
  int nests = 15;
  double discovery_rate = 0.25;  // pa: fraction of nests abandoned per generation
  // alpha of the Levy step alpha * L * (x - best). Yang & Deb use 0.01,
  // which converges too slowly within registration-sized budgets (Decisions:
  // Cuckoo step scale in bench/RESULTS.md).
  double step_scale = 0.3;
  double levy_beta = 1.5;
  // Budget, counting every cost call (Decisions: Cuckoo budget).
  int max_evaluations = 400;
  // Stop after this many generations without improvement > stall_tolerance;
  // 0 = off, the default (Decisions: Cuckoo stall stop).
  int stall_generations = 0;
  double stall_tolerance = 1e-9;
  uint64_t seed = 1;
};

// Throws std::invalid_argument naming the bad cuckoo/* parameter.
void validate(const CuckooOptions& o);

// An early end of a search that is not going anywhere: once `evaluations`
// cost calls are made (0: never), the search stops if its best cost is still
// above `cost`.
struct CuckooGiveUp {
  int evaluations = 0;
  double cost = 0.0;
};

struct CuckooResult {
  std::vector<double> best;
  double best_cost = 0.0;
  int evaluations = 0;
  int generations = 0;
  bool stalled = false;
  bool gave_up = false;  // stopped by the CuckooGiveUp
  // Final population, for spread / covariance estimates.
  std::vector<std::vector<double>> nests;
  std::vector<double> nest_costs;
};

class CuckooSearch {
 public:
  using Cost = std::function<double(const std::vector<double>&)>;

  explicit CuckooSearch(CuckooOptions options = CuckooOptions());
  const CuckooOptions& options() const { return options_; }

  // Search the box [lower, upper]. `initial` (optional, may be empty) is put
  // in the first nest, so a good prediction is never lost. Until `give_up`
  // stops it, the search is the same as without it.
  CuckooResult minimize(const Cost& cost, const std::vector<double>& lower,
                        const std::vector<double>& upper, const std::vector<double>& initial = {},
                        const CuckooGiveUp& give_up = {}) const;

 private:
  CuckooOptions options_;
};

}  // namespace fuzzy_slam
