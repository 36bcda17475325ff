#include "eval/stats.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <stdexcept>

namespace dt {

namespace {

// The value at quantile q of sorted v (linear between neighbours).
double quantile(const std::vector<double>& v, double q) {
  if (v.empty()) return 0;
  const double pos = q * static_cast<double>(v.size() - 1);
  const size_t i = static_cast<size_t>(std::floor(pos));
  const double f = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

}  // namespace

Interval bootstrapMean(const std::vector<std::vector<double>>& groups, int resamples, uint64_t seed,
                       double level) {
  std::vector<std::vector<double>> g;
  for (const auto& x : groups)
    if (!x.empty()) g.push_back(x);
  if (g.empty()) return {};
  std::mt19937_64 rng(seed * 0x9e3779b97f4a7c15ull + 0x51ed27);
  std::vector<double> means;
  means.reserve(static_cast<size_t>(std::max(1, resamples)));
  for (int r = 0; r < std::max(1, resamples); ++r) {
    double sum = 0;
    size_t n = 0;
    for (size_t k = 0; k < g.size(); ++k) {
      const auto& route = g[rng() % g.size()];
      for (size_t j = 0; j < route.size(); ++j) sum += route[rng() % route.size()];
      n += route.size();
    }
    means.push_back(sum / static_cast<double>(n));
  }
  std::sort(means.begin(), means.end());
  const double tail = (1 - level) / 2;
  Interval out{quantile(means, tail), quantile(means, 1 - tail)};
  // A constant: every resample the same mean (exactly, not to rounding).
  bool constant = true;
  for (const auto& route : g)
    for (double x : route) constant = constant && x == g.front().front();
  if (constant) out = {g.front().front(), g.front().front()};
  return out;
}

PairedDifference comparePaired(const std::vector<double>& a, const std::vector<double>& b,
                               const std::vector<int>& group, int permutations, uint64_t seed) {
  if (a.size() != b.size() || a.size() != group.size())
    throw std::invalid_argument("comparePaired: a, b and group must have one entry per pair");
  PairedDifference out;
  out.n = a.size();
  if (a.empty()) return out;
  std::vector<double> d(a.size());
  std::map<int, std::vector<double>> by_route;
  for (size_t i = 0; i < a.size(); ++i) {
    d[i] = b[i] - a[i];
    out.mean_a += a[i];
    out.mean_b += b[i];
    by_route[group[i]].push_back(d[i]);
  }
  const double n = static_cast<double>(a.size());
  out.mean_a /= n;
  out.mean_b /= n;
  double sum = 0;
  for (double x : d) sum += x;
  out.diff = sum / n;
  std::vector<std::vector<double>> groups;
  for (auto& [route, v] : by_route) groups.push_back(v);
  out.ci95 = bootstrapMean(groups, 4000, seed);
  // Under "no difference" each pair's sign is a coin flip.
  std::mt19937_64 rng(seed * 0x2545f4914f6cdd1dull + 7);
  const double observed = std::abs(sum);
  int as_far = 1;  // the observed assignment counts
  for (int r = 0; r < permutations; ++r) {
    double s = 0;
    for (double x : d) s += (rng() & 1) ? x : -x;
    // A tolerance so that ties by rounding count as ties.
    if (std::abs(s) >= observed - 1e-9 * (1 + observed)) ++as_far;
  }
  out.p = std::min(1.0, static_cast<double>(as_far) / static_cast<double>(permutations + 1));
  return out;
}

nlohmann::json intervalJson(const Interval& i) { return nlohmann::json::array({i.lo, i.hi}); }

}  // namespace dt
