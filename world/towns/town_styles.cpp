// Procedural town styles: each turns a seed into a RoadGraph plus style params.
#include <algorithm>
#include <functional>
#include <map>
#include <numeric>
#include <random>

#include "world/towns/town_catalog.h"
#include "world/towns/town_generator.h"

namespace dt {

namespace {

using Rng = std::mt19937_64;
double uni(Rng& r, double a, double b) { return std::uniform_real_distribution<double>(a, b)(r); }

struct Lattice {
  int nx, ny;
  std::vector<int> id;  // node index per (i, j)
  int at(int i, int j) const { return id[static_cast<size_t>(j * nx + i)]; }
};

Lattice addLattice(RoadGraph& g, const std::vector<double>& xs, const std::vector<double>& ys,
                   double jitter, Rng& rng) {
  Lattice L{static_cast<int>(xs.size()), static_cast<int>(ys.size()), {}};
  for (int j = 0; j < L.ny; ++j)
    for (int i = 0; i < L.nx; ++i) {
      RoadGraph::Node n;
      // Separate statements: a call's arguments are evaluated in an
      // unspecified order (GCC and clang differ). y first, as GCC drew it.
      const double dy = uni(rng, -jitter, jitter), dx = uni(rng, -jitter, jitter);
      n.p = Vec2(xs[i] + dx, ys[j] + dy);
      L.id.push_back(static_cast<int>(g.nodes.size()));
      g.nodes.push_back(n);
    }
  return L;
}

std::vector<double> spacedAxis(int n, double lo, double hi, Rng& rng) {
  std::vector<double> v{0};
  for (int i = 1; i < n; ++i) v.push_back(v.back() + uni(rng, lo, hi));
  return v;
}

RoadGraph::Edge edge(int a, int b, int lanes, double width, double speed) {
  RoadGraph::Edge e;
  e.a = a;
  e.b = b;
  e.forward = e.backward = lanes;
  e.lane_width = width;
  e.speed_limit = speed;
  return e;
}

std::vector<int> degrees(const RoadGraph& g) {
  std::vector<int> d(g.nodes.size(), 0);
  for (const auto& e : g.edges) {
    d[e.a]++;
    d[e.b]++;
  }
  return d;
}

bool connected(const RoadGraph& g) {
  std::vector<std::vector<int>> adj(g.nodes.size());
  for (const auto& e : g.edges) {
    adj[e.a].push_back(e.b);
    adj[e.b].push_back(e.a);
  }
  std::vector<char> seen(g.nodes.size(), 0);
  std::vector<int> st{0};
  seen[0] = 1;
  size_t count = 1;
  while (!st.empty()) {
    int n = st.back();
    st.pop_back();
    for (int m : adj[n])
      if (!seen[m]) {
        seen[m] = 1;
        ++count;
        st.push_back(m);
      }
  }
  return count == g.nodes.size();
}

// Removes up to `count` random edges whose ends keep degree >= 3 (so crossings
// become T-junctions, never dead ends) and keeps the graph connected.
void carveTJunctions(RoadGraph& g, int count, Rng& rng,
                     const std::function<bool(const RoadGraph::Edge&)>& allowed) {
  for (int tries = 0; tries < 200 && count > 0; ++tries) {
    const size_t k = rng() % g.edges.size();
    const auto deg = degrees(g);
    const auto e = g.edges[k];
    if (!allowed(e) || deg[e.a] < 4 || deg[e.b] < 4) continue;
    RoadGraph h = g;
    h.edges.erase(h.edges.begin() + static_cast<long>(k));
    if (!connected(h)) continue;
    g = std::move(h);
    --count;
  }
}

void setSignals(RoadGraph& g, double p4, double p3) {
  const auto deg = degrees(g);
  for (size_t n = 0; n < g.nodes.size(); ++n)
    g.nodes[n].signal_probability = deg[n] >= 4 ? p4 : (deg[n] == 3 ? p3 : 0);
}

void latticeEdges(RoadGraph& g, const Lattice& L,
                  const std::function<RoadGraph::Edge(int i, int j, bool horizontal)>& make) {
  for (int j = 0; j < L.ny; ++j)
    for (int i = 0; i < L.nx; ++i) {
      if (i + 1 < L.nx) g.edges.push_back(make(i, j, true));
      if (j + 1 < L.ny) g.edges.push_back(make(i, j, false));
    }
}

// Classic downtown grid: one lane each way, signalised crossings, T-junctions
// at the edges and where blocks merge.
void styleGrid(uint64_t seed, RoadGraph& g, StyleParams& p) {
  Rng rng(seed);
  const int nx = 5 + static_cast<int>(rng() % 2), ny = 4 + static_cast<int>(rng() % 2);
  const auto ys = spacedAxis(ny, 70, 100, rng),
             xs = spacedAxis(nx, 75, 105, rng);  // y first (see addLattice)
  auto L = addLattice(g, xs, ys, 0, rng);
  latticeEdges(g, L, [&](int i, int j, bool h) {
    return edge(L.at(i, j), h ? L.at(i + 1, j) : L.at(i, j + 1), 1, 3.5, 13.9);
  });
  carveTJunctions(g, 2 + static_cast<int>(rng() % 2), rng, [](const auto&) { return true; });
  setSignals(g, 0.9, 0.3);
  p.building_height_min = 8;
  p.building_height_max = 32;
}

// Small village: jittered narrow streets, stop signs, low houses, many trees.
void styleVillage(uint64_t seed, RoadGraph& g, StyleParams& p) {
  Rng rng(seed);
  const int nx = 4 + static_cast<int>(rng() % 2), ny = 4;
  const auto ys = spacedAxis(ny, 60, 80, rng),
             xs = spacedAxis(nx, 62, 85, rng);  // y first (see addLattice)
  auto L = addLattice(g, xs, ys, 8, rng);
  latticeEdges(g, L, [&](int i, int j, bool h) {
    auto e = edge(L.at(i, j), h ? L.at(i + 1, j) : L.at(i, j + 1), 1, 3.0, 8.3);
    e.sidewalk_width = 2.2;
    // Gentle bends: village streets are rarely ruler-straight.
    const Vec2 a = g.nodes[e.a].p, b = g.nodes[e.b].p;
    if (rng() % 3 == 0) e.geom = bulgedArc(a, b, uni(rng, -6, 6));
    return e;
  });
  carveTJunctions(g, 3, rng, [](const auto&) { return true; });
  setSignals(g, 0.15, 0.0);
  p.building_height_min = 4;
  p.building_height_max = 10;
  p.building_width_min = 7;
  p.building_width_max = 13;
  p.building_depth_min = 7;
  p.building_depth_max = 11;
  p.building_gap_probability = 0.3;
  p.tree_spacing = 9;
  p.park_trees = 120;
  p.street_light_spacing = 40;
}

// Suburb: a curved two-lane-each-way arterial through a residential grid,
// with a roundabout where the arterial meets the main cross street.
void styleSuburb(uint64_t seed, RoadGraph& g, StyleParams& p) {
  Rng rng(seed);
  const int nx = 5, ny = 4;
  auto xs = spacedAxis(nx, 85, 110, rng), ys = spacedAxis(ny, 85, 105, rng);
  auto L = addLattice(g, xs, ys, 0, rng);
  const int art_row = 1 + static_cast<int>(rng() % 2);
  const double amp = uni(rng, 10, 16);
  for (int i = 0; i < nx; ++i) g.nodes[L.at(i, art_row)].p.y() += amp * std::sin(i * 1.7);
  const int ring_i = 2;
  g.nodes[L.at(ring_i, art_row)].roundabout = true;
  g.nodes[L.at(ring_i, art_row)].ring_radius = 20;
  latticeEdges(g, L, [&](int i, int j, bool h) {
    const int a = L.at(i, j), b = h ? L.at(i + 1, j) : L.at(i, j + 1);
    const bool arterial = h && j == art_row;
    auto e = edge(a, b, arterial ? 2 : 1, 3.5, arterial ? 16.7 : 11.1);
    if (arterial) {
      e.geom = bulgedArc(g.nodes[a].p, g.nodes[b].p, (i % 2 ? 1 : -1) * uni(rng, 5, 9));
    }
    return e;
  });
  // Keep the arterial whole: only side streets are carved.
  carveTJunctions(g, 2, rng, [](const RoadGraph::Edge& e) { return e.forward == 1; });
  setSignals(g, 0.6, 0.3);
  for (auto& n : g.nodes)
    if (n.roundabout) n.signal_probability = 0;
  p.building_height_min = 5;
  p.building_height_max = 14;
  p.building_gap_probability = 0.25;
  p.tree_spacing = 11;
  p.park_trees = 70;
}

// Roundabout town: a central roundabout with spokes and an outer loop of bowed
// avenues meeting side streets at T-junctions.
void styleRoundabout(uint64_t seed, RoadGraph& g, StyleParams& p) {
  Rng rng(seed);
  const double sx = uni(rng, 105, 125), sy = uni(rng, 105, 125);
  auto L = addLattice(g, {0, sx, 2 * sx, 3 * sx}, {0, sy, 2 * sy}, 0, rng);
  g.nodes[L.at(1, 1)].roundabout = true;
  g.nodes[L.at(1, 1)].ring_radius = 24;
  latticeEdges(g, L, [&](int i, int j, bool h) {
    const int a = L.at(i, j), b = h ? L.at(i + 1, j) : L.at(i, j + 1);
    const bool outer = (h && (j == 0 || j == 2)) || (!h && (i == 0 || i == 3));
    auto e = edge(a, b, 1, 3.5, 13.9);
    if (outer) {
      // Bow the outer loop outwards: to the right of a->b on the bottom and right sides.
      const bool bottom_or_right = (h && j == 0) || (!h && i == 3);
      e.geom = bulgedArc(g.nodes[a].p, g.nodes[b].p, (bottom_or_right ? -1 : 1) * uni(rng, 10, 18));
    }
    return e;
  });
  setSignals(g, 0.9, 0.5);
  for (auto& n : g.nodes)
    if (n.roundabout) n.signal_probability = 0;
  p.building_height_min = 6;
  p.building_height_max = 24;
  p.park_trees = 60;
}

// Held-out: multi-lane avenues (2-3 lanes each way) in a dense downtown grid,
// every crossing signalised, tall buildings (as CARLA's Town05 differs).
void styleAvenues(uint64_t seed, RoadGraph& g, StyleParams& p) {
  Rng rng(seed);
  const int nx = 5, ny = 4 + static_cast<int>(rng() % 2);
  const auto ys = spacedAxis(ny, 85, 110, rng),
             xs = spacedAxis(nx, 95, 120, rng);  // y first (see addLattice)
  auto L = addLattice(g, xs, ys, 0, rng);
  latticeEdges(g, L, [&](int i, int j, bool h) {
    const int a = L.at(i, j), b = h ? L.at(i + 1, j) : L.at(i, j + 1);
    int lanes = 2;
    if (!h && (i == 1 || i == 3)) lanes = 3;  // north-south avenues
    if (h && j % 2 == 1) lanes = 1;           // narrow cross streets
    auto e = edge(a, b, lanes, lanes == 1 ? 3.3 : 3.5, lanes == 3 ? 16.7 : 13.9);
    e.sidewalk_width = 4.0;
    return e;
  });
  carveTJunctions(g, 1, rng, [](const RoadGraph::Edge& e) { return e.forward == 1; });
  setSignals(g, 1.0, 1.0);
  p.building_height_min = 20;
  p.building_height_max = 70;
  p.building_width_min = 14;
  p.building_width_max = 32;
  p.building_depth_min = 12;
  p.building_depth_max = 24;
  p.building_gap_probability = 0.08;
  p.tree_spacing = 18;
  p.park_trees = 15;
  p.street_light_spacing = 25;
}

// Held-out: radial town. A two-lane-each-way outer ring road of arcs, spokes to
// a signalised centre, and an inner ring of one-lane streets crossing the spokes.
void styleRadial(uint64_t seed, RoadGraph& g, StyleParams& p) {
  Rng rng(seed);
  const int k = 8;
  const double R = uni(rng, 165, 185), r_in = R * uni(rng, 0.45, 0.52);
  const double phase = uni(rng, 0, kPi / 4);
  RoadGraph::Node centre;
  centre.p = Vec2(0, 0);
  g.nodes.push_back(centre);
  std::vector<int> outer, inner;
  for (int i = 0; i < k; ++i) {
    RoadGraph::Node n;
    const double a = phase + 2 * kPi * i / k;
    n.p = unitFromHeading(a) * R;
    outer.push_back(static_cast<int>(g.nodes.size()));
    g.nodes.push_back(n);
  }
  for (int i = 0; i < k; i += 2) {
    RoadGraph::Node n;
    n.p = unitFromHeading(phase + 2 * kPi * i / k) * r_in;
    inner.push_back(static_cast<int>(g.nodes.size()));
    g.nodes.push_back(n);
  }
  for (int i = 0; i < k; ++i) {
    const double a0 = phase + 2 * kPi * i / k;
    auto e = edge(outer[i], outer[(i + 1) % k], 2, 3.5, 16.7);
    e.geom = Polyline::arc(g.nodes[outer[i]].p, a0 + kPi / 2, 1.0 / R, R * 2 * kPi / k);
    g.edges.push_back(e);
  }
  const int ni = static_cast<int>(inner.size());
  for (int m = 0; m < ni; ++m) {
    const double a0 = phase + 2 * kPi * (2 * m) / k;
    auto e = edge(inner[m], inner[(m + 1) % ni], 1, 3.5, 11.1);
    e.geom = Polyline::arc(g.nodes[inner[m]].p, a0 + kPi / 2, 1.0 / r_in, r_in * 2 * kPi / ni);
    g.edges.push_back(e);
    g.edges.push_back(edge(0, inner[m], 2, 3.5, 13.9));
    g.edges.push_back(edge(inner[m], outer[2 * m], 2, 3.5, 13.9));
  }
  // Odd outer nodes lead out to an outer loop of arcs (T-junctions on both rings).
  std::vector<int> loop;
  const double R2 = R + 85;
  for (int i = 1; i < k; i += 2) {
    RoadGraph::Node n;
    n.p = unitFromHeading(phase + 2 * kPi * i / k) * R2;
    loop.push_back(static_cast<int>(g.nodes.size()));
    g.nodes.push_back(n);
    g.edges.push_back(edge(outer[i], loop.back(), 1, 3.5, 13.9));
  }
  const int nl = static_cast<int>(loop.size());
  for (int m = 0; m < nl; ++m) {
    const double a0 = phase + 2 * kPi * (2 * m + 1) / k;
    auto e = edge(loop[m], loop[(m + 1) % nl], 1, 3.5, 13.9);
    e.geom = Polyline::arc(g.nodes[loop[m]].p, a0 + kPi / 2, 1.0 / R2, R2 * 2 * kPi / nl);
    g.edges.push_back(e);
  }
  setSignals(g, 1.0, 0.6);
  p.building_height_min = 10;
  p.building_height_max = 45;
  p.tree_spacing = 15;
  p.park_trees = 50;
}

using StyleFn = void (*)(uint64_t, RoadGraph&, StyleParams&);
const std::map<std::string, StyleFn>& styleFns() {
  static const std::map<std::string, StyleFn> m{
      {"grid", styleGrid},       {"village", styleVillage},
      {"suburb", styleSuburb},   {"roundabout", styleRoundabout},
      {"avenues", styleAvenues}, {"radial", styleRadial}};
  return m;
}

}  // namespace

const std::vector<TownStyle>& townStyles() {
  static const std::vector<TownStyle> s{
      {"grid", "downtown grid, one lane each way, signalised crossings and T-junctions"},
      {"village", "jittered narrow streets with gentle bends, stop signs, low houses, trees"},
      {"suburb", "curved two-lane arterial through a residential grid, with a roundabout"},
      {"roundabout", "central roundabout with spokes inside a bowed outer loop"},
      {"avenues", "multi-lane avenues (2-3 lanes each way), every crossing signalised, towers"},
      {"radial", "two-lane ring road of arcs, spokes to a signalised centre, inner ring street"},
  };
  return s;
}

bool isTownStyle(const std::string& name) { return styleFns().count(name) > 0; }

Town generateTown(const std::string& style, uint64_t seed, const std::string& name) {
  auto it = styleFns().find(style);
  if (it == styleFns().end())
    throw InputError("unknown town style '" + style + "'; valid: " + validTownNames());
  RoadGraph g;
  StyleParams p;
  it->second(seed, g, p);
  return buildTown(std::move(g), p, name.empty() ? style + ":" + std::to_string(seed) : name, style,
                   seed);
}

}  // namespace dt
