#include "learning/data/vpq.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <tuple>

namespace dt {

InstanceMap extractInstances(const InstanceFrame& f, const VpqOptions& o) {
  const int S = f.size;
  const size_t n = static_cast<size_t>(S) * static_cast<size_t>(S);
  if (f.mask.size() != n || f.centre.size() != n || f.offset.size() != 2 * n)
    throw std::invalid_argument("extractInstances: maps of the wrong size");
  InstanceMap m;
  m.id.assign(n, 0);
  const int r = o.nms / 2;
  for (int y = 0; y < S; ++y)
    for (int x = 0; x < S; ++x) {
      const size_t i = static_cast<size_t>(y * S + x);
      const float c = f.centre[i];
      if (!f.mask[i] || c < o.threshold) continue;
      bool peak = true;  // ties go to the first pixel in row-major order
      for (int dy = -r; dy <= r && peak; ++dy)
        for (int dx = -r; dx <= r; ++dx) {
          const int yy = y + dy, xx = x + dx;
          if ((dy == 0 && dx == 0) || yy < 0 || yy >= S || xx < 0 || xx >= S) continue;
          const float v = f.centre[static_cast<size_t>(yy * S + xx)];
          if (v > c || (v == c && (dy < 0 || (dy == 0 && dx < 0)))) {
            peak = false;
            break;
          }
        }
      if (peak) m.centres.push_back({static_cast<double>(y), static_cast<double>(x)});
    }
  if (m.centres.empty()) return m;
  for (int y = 0; y < S; ++y)
    for (int x = 0; x < S; ++x) {
      const size_t i = static_cast<size_t>(y * S + x);
      if (!f.mask[i]) continue;
      const double py = y + f.offset[i], px = x + f.offset[n + i];
      double best = 1e300;
      for (size_t k = 0; k < m.centres.size(); ++k) {
        const double d = std::hypot(m.centres[k][0] - py, m.centres[k][1] - px);
        if (d < best) best = d, m.id[i] = static_cast<int>(k) + 1;
      }
    }
  return m;
}

InstanceMap componentInstances(const std::vector<uint8_t>& mask, int S) {
  const size_t n = static_cast<size_t>(S) * static_cast<size_t>(S);
  if (mask.size() != n) throw std::invalid_argument("componentInstances: a mask of the wrong size");
  InstanceMap m;
  m.id.assign(n, 0);
  std::vector<size_t> stack;
  for (size_t start = 0; start < n; ++start) {
    if (!mask[start] || m.id[start]) continue;
    const int id = static_cast<int>(m.centres.size()) + 1;
    double rows = 0, cols = 0, count = 0;
    m.id[start] = id;
    stack.assign(1, start);
    while (!stack.empty()) {
      const size_t i = stack.back();
      stack.pop_back();
      const int y = static_cast<int>(i) / S, x = static_cast<int>(i) % S;
      rows += y, cols += x, count += 1;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int yy = y + dy, xx = x + dx;
          if (yy < 0 || yy >= S || xx < 0 || xx >= S) continue;
          const size_t j = static_cast<size_t>(yy * S + xx);
          if (mask[j] && !m.id[j]) m.id[j] = id, stack.push_back(j);
        }
    }
    m.centres.push_back({rows / count, cols / count});
  }
  return m;
}

namespace {

// Track ids for every frame's instances: linked to the previous frame's
// centres, nearest pairs first, within link_px; the rest start new tracks.
std::vector<std::vector<int>> track(const std::vector<InstanceMap>& frames, double link_px) {
  std::vector<std::vector<int>> ids(frames.size());
  int next = 0;
  for (size_t t = 0; t < frames.size(); ++t) {
    const auto& cur = frames[t].centres;
    ids[t].assign(cur.size(), -1);
    if (t > 0) {
      const auto& prev = frames[t - 1].centres;
      std::vector<std::tuple<double, size_t, size_t>> pairs;
      for (size_t a = 0; a < prev.size(); ++a)
        for (size_t b = 0; b < cur.size(); ++b) {
          const double d = std::hypot(prev[a][0] - cur[b][0], prev[a][1] - cur[b][1]);
          if (d <= link_px) pairs.emplace_back(d, a, b);
        }
      std::sort(pairs.begin(), pairs.end());
      std::vector<bool> used(prev.size(), false);
      for (const auto& [d, a, b] : pairs)
        if (!used[a] && ids[t][b] < 0) used[a] = true, ids[t][b] = ids[t - 1][a];
    }
    for (int& id : ids[t])
      if (id < 0) id = next++;
  }
  return ids;
}

}  // namespace

VpqAccumulator::VpqAccumulator(int steps, const VpqOptions& o)
    : o_(o), counts_(static_cast<size_t>(std::max(0, steps))) {}

void VpqAccumulator::add(const std::vector<InstanceFrame>& pred,
                         const std::vector<InstanceFrame>& gt) {
  if (pred.size() != counts_.size() || gt.size() != counts_.size())
    throw std::invalid_argument("VpqAccumulator::add: expected one frame per step");
  std::vector<InstanceMap> P, G;
  for (size_t t = 0; t < pred.size(); ++t) {
    P.push_back(extractInstances(pred[t], o_));
    G.push_back(extractInstances(gt[t], o_));
  }
  add(P, G);
}

void VpqAccumulator::add(const std::vector<InstanceMap>& P, const std::vector<InstanceMap>& G) {
  if (P.size() != counts_.size() || G.size() != counts_.size())
    throw std::invalid_argument("VpqAccumulator::add: expected one frame per step");
  for (size_t t = 0; t < P.size(); ++t)
    if (P[t].id.size() != G[t].id.size())
      throw std::invalid_argument("VpqAccumulator::add: maps of different sizes");
  const auto ptrack = track(P, o_.link_px), gtrack = track(G, o_.link_px);
  std::map<int, int> last_match;  // ground-truth track -> predicted track of its last TP
  for (size_t t = 0; t < P.size(); ++t) {
    const size_t np = P[t].centres.size(), ng = G[t].centres.size();
    // Intersections and areas by instance.
    std::vector<double> inter(np * ng, 0), area_p(np, 0), area_g(ng, 0);
    for (size_t i = 0; i < P[t].id.size(); ++i) {
      const int p = P[t].id[i], g = G[t].id[i];
      if (p) ++area_p[static_cast<size_t>(p - 1)];
      if (g) ++area_g[static_cast<size_t>(g - 1)];
      if (p && g) ++inter[static_cast<size_t>(p - 1) * ng + static_cast<size_t>(g - 1)];
    }
    Counts& c = counts_[t];
    std::vector<bool> p_tp(np, false), g_tp(ng, false);
    for (size_t p = 0; p < np; ++p)
      for (size_t g = 0; g < ng; ++g) {
        const double in = inter[p * ng + g], iou = in / (area_p[p] + area_g[g] - in);
        if (in <= 0 || iou <= o_.iou) continue;  // above 0.5: at most one match each
        const int gid = gtrack[t][g], pid = ptrack[t][p];
        const auto it = last_match.find(gid);
        const bool consistent = it == last_match.end() || it->second == pid;
        last_match[gid] = pid;
        if (!consistent) continue;  // an identity switch: an FP and an FN below
        p_tp[p] = g_tp[g] = true;
        c.iou_sum += iou;
        c.tp += 1;
      }
    c.fp += static_cast<double>(std::count(p_tp.begin(), p_tp.end(), false));
    c.fn += static_cast<double>(std::count(g_tp.begin(), g_tp.end(), false));
  }
}

std::vector<double> VpqAccumulator::pq() const {
  std::vector<double> out;
  for (const Counts& c : counts_) {
    const double d = c.tp + 0.5 * c.fp + 0.5 * c.fn;
    out.push_back(d > 0 ? c.iou_sum / d : 0.0);
  }
  return out;
}

double VpqAccumulator::vpq() const {
  const std::vector<double> v = pq();
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

}  // namespace dt
