#include "eval/imagine_vpq.h"

#include <algorithm>
#include <map>
#include <random>

#include "eval/stats.h"

namespace dt {

InstanceMap trueVehicles(const BevLabel& label, const BevInstances& instances, int S) {
  const ClassMap full = bevClassMap(label, kBevSize), small = bevClassMap(label, S);
  const int f = kBevSize / S;
  std::vector<int> actor(static_cast<size_t>(S) * static_cast<size_t>(S), 0);
  for (int r = 0; r < kBevSize; ++r)
    for (int c = 0; c < kBevSize; ++c) {
      const size_t i = static_cast<size_t>(r * kBevSize + c);
      if (full[i] != kBevVehicle || !instances.id[i]) continue;
      int& a = actor[static_cast<size_t>((r / f) * S + c / f)];
      a = std::max(a, static_cast<int>(instances.id[i]));
    }
  InstanceMap m;
  m.id.assign(actor.size(), 0);
  std::map<int, int> index;  // actor id + 1 -> instance id
  std::vector<std::array<double, 3>> sums;
  for (size_t i = 0; i < actor.size(); ++i) {
    if (small[i] != kBevVehicle || !actor[i]) continue;
    auto it = index.find(actor[i]);
    if (it == index.end()) {
      it = index.emplace(actor[i], static_cast<int>(sums.size()) + 1).first;
      sums.push_back({0, 0, 0});
    }
    m.id[i] = it->second;
    auto& s = sums[static_cast<size_t>(it->second - 1)];
    s[0] += static_cast<double>(i / static_cast<size_t>(S));
    s[1] += static_cast<double>(i % static_cast<size_t>(S));
    s[2] += 1;
  }
  for (const auto& s : sums) m.centres.push_back({s[0] / s[2], s[1] / s[2]});
  return m;
}

InstanceMap imaginedVehicles(const ClassMap& classes, const WorldModel::Instances* predicted,
                             int S) {
  std::vector<uint8_t> mask(classes.size());
  for (size_t i = 0; i < classes.size(); ++i) mask[i] = classes[i] == kBevVehicle;
  if (!predicted) return componentInstances(mask, S);
  InstanceFrame f;
  f.size = S;
  f.mask = std::move(mask);
  f.centre = predicted->centre;
  f.offset = predicted->offset;
  return extractInstances(f);  // eval-bev's options
}

void BranchVpq::add(const std::vector<InstanceMap>& imagined,
                    const std::vector<InstanceMap>& truth) {
  const size_t n = std::min({imagined.size(), truth.size(), static_cast<size_t>(horizon_)});
  if (n == 0) return;
  VpqAccumulator acc(static_cast<int>(n));
  acc.add(std::vector<InstanceMap>(imagined.begin(), imagined.begin() + static_cast<long>(n)),
          std::vector<InstanceMap>(truth.begin(), truth.begin() + static_cast<long>(n)));
  forks_.push_back(acc.counts());
}

nlohmann::json BranchVpq::toJson() const {
  nlohmann::json out = nlohmann::json::array();
  for (size_t t = 0; t < static_cast<size_t>(horizon_); ++t) {
    std::vector<const VpqAccumulator::Counts*> at;
    for (const auto& f : forks_)
      if (t < f.size()) at.push_back(&f[t]);
    const auto pq = [](const std::vector<const VpqAccumulator::Counts*>& cs, double* denom) {
      double iou = 0, d = 0;
      for (const auto* c : cs) iou += c->iou_sum, d += c->tp + 0.5 * c->fp + 0.5 * c->fn;
      if (denom) *denom = d;
      return d > 0 ? iou / d : 0.0;
    };
    double denom = 0, instances = 0, imagined = 0;
    const double mean = pq(at, &denom);
    for (const auto* c : at) instances += c->tp + c->fn, imagined += c->tp + c->fp;
    // Percentile bootstrap over forks, seeded per step.
    std::mt19937_64 rng(0x5eedull + t);
    std::vector<double> draws;
    if (!at.empty()) {
      std::uniform_int_distribution<size_t> pick(0, at.size() - 1);
      std::vector<const VpqAccumulator::Counts*> sample(at.size());
      for (int k = 0; k < 2000; ++k) {
        for (auto*& s : sample) s = at[pick(rng)];
        double d = 0;
        const double v = pq(sample, &d);
        if (d > 0) draws.push_back(v);
      }
    }
    std::sort(draws.begin(), draws.end());
    const auto q = [&](double p) {
      return draws.empty() ? mean : draws[static_cast<size_t>(p * (draws.size() - 1))];
    };
    out.push_back({{"mean", denom > 0 ? nlohmann::json(mean) : nlohmann::json(nullptr)},
                   {"n", at.size()},
                   {"ci95", intervalJson({q(0.025), q(0.975)})},
                   {"instances", instances},
                   {"imagined", imagined}});
  }
  return out;
}

}  // namespace dt
