// How sure a benchmark figure is (docs/evaluation.md): percentile-bootstrap
// intervals of a mean over routes and repetitions, and paired comparisons of
// two agents on the same episodes. Seeded, so the same episodes always give
// the same interval and p-value.
#pragma once

#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <vector>

namespace dt {

struct Interval {
  double lo = 0, hi = 0;
};

// The 95 % interval of the mean of every value. `groups` are routes, each
// holding its repetitions' values: a resample draws as many routes with
// replacement, then within each drawn route as many repetitions with
// replacement (the two sources of spread: which routes, and chance within a
// route). `resamples` draws, seeded; a constant gives a zero-width interval.
Interval bootstrapMean(const std::vector<std::vector<double>>& groups, int resamples = 4000,
                       uint64_t seed = 0, double level = 0.95);

struct PairedDifference {
  size_t n = 0;                             // pairs
  double mean_a = 0, mean_b = 0, diff = 0;  // diff = mean of (b - a)
  Interval ci95;                            // of diff, bootstrap over the pairs' routes
  double p = 1;                             // two-sided, sign-flip permutation test
};

// b[i] - a[i] over pairs i; `group[i]` the route of pair i (for the
// bootstrap). The p-value is the share of `permutations` random sign flips
// of the differences whose mean is at least as far from 0 as the observed
// one (counting the observed): 1 when every difference is 0.
PairedDifference comparePaired(const std::vector<double>& a, const std::vector<double>& b,
                               const std::vector<int>& group, int permutations = 20000,
                               uint64_t seed = 0);

nlohmann::json intervalJson(const Interval& i);

}  // namespace dt
