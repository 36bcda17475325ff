#include "world/opendrive/opendrive.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <pugixml.hpp>
#include <sstream>

#include "world/util/input_error.h"

namespace dt::odr {

double evalCubics(const std::vector<Cubic>& records, double s) {
  const Cubic* use = nullptr;
  for (const Cubic& c : records)
    if (c.s0 <= s + 1e-9) use = &c;
  return use ? use->at(s) : 0.0;
}

const char* kindName(Geometry::Kind k) {
  switch (k) {
    case Geometry::Kind::Line:
      return "line";
    case Geometry::Kind::Arc:
      return "arc";
    case Geometry::Kind::Spiral:
      return "spiral";
    case Geometry::Kind::Poly3:
      return "poly3";
    case Geometry::Kind::ParamPoly3:
      return "paramPoly3";
  }
  return "?";
}

// ---------------------------------------------------------------- geometry

namespace {

// 5-point Gauss-Legendre nodes and weights on [-1, 1].
constexpr double kGx[5] = {-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831,
                           0.9061798459386640};
constexpr double kGw[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889,
                           0.4786286704993665, 0.2369268850561891};

template <typename F>
double gauss(F&& f, double a, double b) {
  const double h = (b - a) / 2, m = (a + b) / 2;
  double sum = 0;
  for (int i = 0; i < 5; ++i) sum += kGw[i] * f(m + h * kGx[i]);
  return sum * h;
}

Vec2 toWorld(const Geometry& g, double u, double v) {
  const double c = std::cos(g.hdg), s = std::sin(g.hdg);
  return {g.x + c * u - s * v, g.y + s * u + c * v};
}

// A curve given by a parameter p in [0, P] (local u(p), v(p) and their
// derivatives), sampled by arc length: a table of the arc length at fine
// steps of p, inverted by interpolation.
template <typename Eval>
std::vector<RefPoint> sampleParametric(const Geometry& g, double P, Eval&& eval, double step) {
  const int fine = std::clamp(static_cast<int>(std::ceil(g.length / 0.02)), 400, 200000);
  std::vector<double> ps(fine + 1), ss(fine + 1, 0.0);
  auto speed = [&](double p) {
    double u, v, du, dv;
    eval(p, u, v, du, dv);
    return std::hypot(du, dv);
  };
  for (int i = 0; i <= fine; ++i) ps[i] = P * i / fine;
  for (int i = 1; i <= fine; ++i) ss[i] = ss[i - 1] + gauss(speed, ps[i - 1], ps[i]);
  const double total = ss.back();
  const int n = std::max(1, static_cast<int>(std::ceil(g.length / step)));
  std::vector<RefPoint> out;
  size_t k = 0;
  for (int i = 0; i <= n; ++i) {
    // Along the record's nominal length, mapped onto the curve's own length.
    const double sl = g.length * i / n, target = total * i / n;
    while (k + 1 < ss.size() - 1 && ss[k + 1] < target) ++k;
    const double f = ss[k + 1] > ss[k] ? (target - ss[k]) / (ss[k + 1] - ss[k]) : 0.0;
    const double p = ps[k] + std::clamp(f, 0.0, 1.0) * (ps[k + 1] - ps[k]);
    double u, v, du, dv;
    eval(p, u, v, du, dv);
    out.push_back({g.s + sl, toWorld(g, u, v), wrapAngle(g.hdg + std::atan2(dv, du))});
  }
  return out;
}

}  // namespace

std::vector<RefPoint> sampleGeometry(const Geometry& g, double step) {
  using K = Geometry::Kind;
  if (g.kind == K::Poly3) {
    // v(u) with u along hdg; u runs to where the arc length reaches `length`
    // (at most `length`, since the curve is no shorter than its chord).
    auto eval = [&](double u, double& uu, double& v, double& du, double& dv) {
      uu = u;
      v = g.a + u * (g.b + u * (g.c + u * g.d));
      du = 1;
      dv = g.b + u * (2 * g.c + u * 3 * g.d);
    };
    // Find U with arc length(U) = length by bisection on the table's integral.
    auto arc = [&](double U) {
      double s = 0;
      const int m = 200;
      for (int i = 0; i < m; ++i)
        s += gauss([&](double u) { return std::hypot(1.0, g.b + u * (2 * g.c + u * 3 * g.d)); },
                   U * i / m, U * (i + 1) / m);
      return s;
    };
    double lo = 0, hi = g.length;
    for (int it = 0; it < 60; ++it) {
      const double mid = (lo + hi) / 2;
      (arc(mid) < g.length ? lo : hi) = mid;
    }
    return sampleParametric(g, (lo + hi) / 2, eval, step);
  }
  if (g.kind == K::ParamPoly3) {
    auto eval = [&](double p, double& u, double& v, double& du, double& dv) {
      u = g.au + p * (g.bu + p * (g.cu + p * g.du));
      v = g.av + p * (g.bv + p * (g.cv + p * g.dv));
      du = g.bu + p * (2 * g.cu + p * 3 * g.du);
      dv = g.bv + p * (2 * g.cv + p * 3 * g.dv);
    };
    return sampleParametric(g, g.normalized ? 1.0 : g.length, eval, step);
  }
  // Line, arc, spiral: heading(t) = hdg + k0 t + c t^2 / 2 with t the arc length.
  const double k0 = g.kind == K::Arc ? g.curvature : g.kind == K::Spiral ? g.curv_start : 0.0;
  const double c =
      g.kind == K::Spiral && g.length > 0 ? (g.curv_end - g.curv_start) / g.length : 0.0;
  const double kmax = std::max(std::abs(k0), std::abs(k0 + c * g.length));
  int n = std::max(1, static_cast<int>(std::ceil(g.length / step)));
  n = std::max(n, static_cast<int>(std::ceil(kmax * g.length / 0.03)));  // <= 1.7 degrees a step
  auto heading = [&](double t) { return g.hdg + k0 * t + 0.5 * c * t * t; };
  std::vector<RefPoint> out;
  out.push_back({g.s, {g.x, g.y}, wrapAngle(g.hdg)});
  Vec2 p{g.x, g.y};
  for (int i = 1; i <= n; ++i) {
    const double t0 = g.length * (i - 1) / n, t1 = g.length * i / n;
    if (g.kind == K::Line || (g.kind == K::Arc && std::abs(k0) < 1e-12)) {
      p = Vec2{g.x, g.y} + unitFromHeading(g.hdg) * t1;
    } else if (g.kind == K::Arc) {
      p = Vec2{g.x + (std::sin(heading(t1)) - std::sin(g.hdg)) / k0,
               g.y - (std::cos(heading(t1)) - std::cos(g.hdg)) / k0};
    } else {
      // Fresnel integrals of the clothoid, piecewise (pieces of 0.5 m or less).
      const int m = std::max(1, static_cast<int>(std::ceil((t1 - t0) / 0.5)));
      for (int j = 0; j < m; ++j) {
        const double a = t0 + (t1 - t0) * j / m, b = t0 + (t1 - t0) * (j + 1) / m;
        p.x() += gauss([&](double t) { return std::cos(heading(t)); }, a, b);
        p.y() += gauss([&](double t) { return std::sin(heading(t)); }, a, b);
      }
    }
    out.push_back({g.s + t1, p, wrapAngle(heading(t1))});
  }
  return out;
}

std::vector<RefPoint> sampleReference(const Road& r, double step) {
  std::vector<RefPoint> out;
  for (const Geometry& g : r.plan) {
    auto pts = sampleGeometry(g, step);
    if (!out.empty()) pts.erase(pts.begin());
    out.insert(out.end(), pts.begin(), pts.end());
  }
  return out;
}

// ----------------------------------------------------------------- parsing

namespace {

constexpr double kMaxLength = 1e5;      // m, one road or geometry
constexpr double kMaxCoordinate = 1e6;  // m from the origin
constexpr double kMaxCurvature = 10.0;  // 1/m

class Parser {
 public:
  explicit Parser(std::string path) : path_(std::move(path)) {}

  Map parse() {
    std::ifstream in(path_, std::ios::binary);
    if (!in) throw InputError(path_ + ": cannot open the OpenDRIVE file");
    std::stringstream ss;
    ss << in.rdbuf();
    text_ = ss.str();
    line_starts_.push_back(0);
    for (size_t i = 0; i < text_.size(); ++i)
      if (text_[i] == '\n') line_starts_.push_back(i + 1);
    pugi::xml_document doc;
    const pugi::xml_parse_result res = doc.load_buffer(text_.data(), text_.size());
    if (!res)
      throw InputError(path_ + ":" + std::to_string(lineAt(res.offset)) +
                       ": not well-formed XML (" + res.description() + ")");
    const pugi::xml_node root = doc.child("OpenDRIVE");
    if (!root)
      throw InputError(path_ + ": no <OpenDRIVE> root element (root is <" +
                       std::string(doc.first_child().name()) + ">)");
    Map m;
    m.path = path_;
    const size_t slash = path_.find_last_of('/');
    m.name = path_.substr(slash == std::string::npos ? 0 : slash + 1);
    if (m.name.size() > 5 && m.name.substr(m.name.size() - 5) == ".xodr")
      m.name.resize(m.name.size() - 5);
    const pugi::xml_node header = root.child("header");
    if (!header) fail(root, "missing <header>");
    const int rev_major = header.attribute("revMajor").as_int(1);
    const int rev_minor = header.attribute("revMinor").as_int(4);
    if (rev_major != 1 || rev_minor > 8)
      fail(header, "OpenDRIVE " + std::to_string(rev_major) + "." + std::to_string(rev_minor) +
                       " is not supported (1.4-1.6, and 1.7-1.8 files within that subset)");
    for (pugi::xml_node n : root.children()) {
      const std::string tag = n.name();
      if (tag == "road")
        m.roads.push_back(road(n));
      else if (tag == "junction")
        m.junctions.push_back(junction(n));
      else if (tag == "controller") {
        Controller c;
        c.id = str(n, "id");
        for (pugi::xml_node ctl : n.children("control")) c.signals.push_back(str(ctl, "signalId"));
        m.controllers.push_back(std::move(c));
      }
    }
    if (m.roads.empty()) fail(root, "the file has no <road>");
    return m;
  }

  [[noreturn]] void fail(const pugi::xml_node& n, const std::string& msg) const {
    throw InputError(path_ + ":" + std::to_string(lineOf(n)) + ": <" + n.name() + ">: " + msg);
  }
  int lineOf(const pugi::xml_node& n) const { return lineAt(n.offset_debug()); }

 private:
  std::string path_, text_;
  std::vector<size_t> line_starts_;

  int lineAt(ptrdiff_t offset) const {
    if (offset < 0) return 0;
    return static_cast<int>(
        std::upper_bound(line_starts_.begin(), line_starts_.end(), static_cast<size_t>(offset)) -
        line_starts_.begin());
  }

  std::string str(const pugi::xml_node& n, const char* name) const {
    const pugi::xml_attribute a = n.attribute(name);
    if (!a) fail(n, std::string("missing attribute '") + name + "'");
    return a.value();
  }
  double num(const pugi::xml_node& n, const char* name, std::optional<double> fallback = {}) const {
    const pugi::xml_attribute a = n.attribute(name);
    if (!a) {
      if (fallback) return *fallback;
      fail(n, std::string("missing attribute '") + name + "'");
    }
    const std::string v = a.value();
    char* end = nullptr;
    const double x = std::strtod(v.c_str(), &end);
    if (v.empty() || end == v.c_str() || *end != '\0' || !std::isfinite(x))
      fail(n, std::string("attribute '") + name + "' is not a finite number: '" + v + "'");
    return x;
  }
  int integer(const pugi::xml_node& n, const char* name) const {
    const double v = num(n, name);
    if (v != std::floor(v) || std::abs(v) > 1e6)
      fail(n, std::string("attribute '") + name + "' must be an integer");
    return static_cast<int>(v);
  }
  Cubic cubic(const pugi::xml_node& n, const char* s_name) const {
    return {num(n, s_name), num(n, "a"), num(n, "b"), num(n, "c"), num(n, "d")};
  }
  std::optional<Link> link(const pugi::xml_node& n) const {
    if (!n) return std::nullopt;
    Link l;
    l.type = str(n, "elementType");
    l.id = str(n, "elementId");
    if (l.type != "road" && l.type != "junction")
      fail(n, "elementType '" + l.type + "' is not supported; valid: road, junction");
    if (l.type == "road") {
      l.contact = str(n, "contactPoint");
      if (l.contact != "start" && l.contact != "end")
        fail(n, "contactPoint '" + l.contact + "'; valid: start, end");
    }
    return l;
  }

  Geometry geometry(const pugi::xml_node& n) const {
    Geometry g;
    g.line = lineOf(n);
    g.s = num(n, "s");
    g.x = num(n, "x");
    g.y = num(n, "y");
    g.hdg = num(n, "hdg");
    g.length = num(n, "length");
    if (g.length <= 0) fail(n, "length must be positive");
    if (g.length > kMaxLength) fail(n, "a geometry longer than 100 km is not supported");
    if (std::abs(g.x) > kMaxCoordinate || std::abs(g.y) > kMaxCoordinate)
      fail(n, "a start more than 1,000 km from the origin is not supported");
    const pugi::xml_node k = n.first_child();
    if (!k) fail(n, "no shape inside; valid: line, arc, spiral, poly3, paramPoly3");
    const std::string kind = k.name();
    if (kind == "line") {
      g.kind = Geometry::Kind::Line;
    } else if (kind == "arc") {
      g.kind = Geometry::Kind::Arc;
      g.curvature = num(k, "curvature");
      if (std::abs(g.curvature) > kMaxCurvature)
        fail(k, "a curvature above 10 1/m (a radius under 0.1 m) is not supported");
    } else if (kind == "spiral") {
      g.kind = Geometry::Kind::Spiral;
      g.curv_start = num(k, "curvStart");
      g.curv_end = num(k, "curvEnd");
      if (std::abs(g.curv_start) > kMaxCurvature || std::abs(g.curv_end) > kMaxCurvature)
        fail(k, "a curvature above 10 1/m (a radius under 0.1 m) is not supported");
    } else if (kind == "poly3") {
      g.kind = Geometry::Kind::Poly3;
      g.a = num(k, "a");
      g.b = num(k, "b");
      g.c = num(k, "c");
      g.d = num(k, "d");
    } else if (kind == "paramPoly3") {
      g.kind = Geometry::Kind::ParamPoly3;
      g.au = num(k, "aU");
      g.bu = num(k, "bU");
      g.cu = num(k, "cU");
      g.du = num(k, "dU");
      g.av = num(k, "aV");
      g.bv = num(k, "bV");
      g.cv = num(k, "cV");
      g.dv = num(k, "dV");
      const std::string range = k.attribute("pRange").as_string("normalized");
      if (range != "normalized" && range != "arcLength")
        fail(k, "pRange '" + range + "'; valid: normalized, arcLength");
      g.normalized = range == "normalized";
    } else {
      fail(k, "unknown geometry '" + kind + "'; valid: line, arc, spiral, poly3, paramPoly3");
    }
    const double kmax =
        std::max({std::abs(g.curvature), std::abs(g.curv_start), std::abs(g.curv_end)});
    if (kmax * g.length > 3000)
      fail(n, "a geometry that turns more than 3000 rad is not supported");
    return g;
  }

  Lane lane(const pugi::xml_node& n) const {
    Lane l;
    l.line = lineOf(n);
    l.id = integer(n, "id");
    l.type = str(n, "type");
    for (pugi::xml_node w : n.children("width")) l.width.push_back(cubic(w, "sOffset"));
    if (n.child("border")) fail(n.child("border"), "lane borders are not supported; give <width>");
    const pugi::xml_node lk = n.child("link");
    if (pugi::xml_node p = lk.child("predecessor")) l.predecessor = integer(p, "id");
    if (pugi::xml_node s = lk.child("successor")) l.successor = integer(s, "id");
    if (pugi::xml_node rm = n.child("roadMark")) {
      l.mark_type = rm.attribute("type").as_string();
      l.lane_change = rm.attribute("laneChange").as_string();
    }
    if (l.id != 0 && l.width.empty() && l.type != "none")
      fail(n, "lane " + std::to_string(l.id) + " has no <width>");
    std::sort(l.width.begin(), l.width.end(),
              [](const Cubic& a, const Cubic& b) { return a.s0 < b.s0; });
    return l;
  }

  Road road(const pugi::xml_node& n) const {
    Road r;
    r.line = lineOf(n);
    r.id = str(n, "id");
    r.name = n.attribute("name").as_string();
    r.length = num(n, "length");
    if (!(r.length > 0) || r.length > kMaxLength)
      fail(n, "road " + r.id + ": length must lie in (0, 100 km]");
    r.junction = n.attribute("junction").as_string("-1");
    const pugi::xml_node lk = n.child("link");
    r.predecessor = link(lk.child("predecessor"));
    r.successor = link(lk.child("successor"));
    for (pugi::xml_node t : n.children("type"))
      if (pugi::xml_node sp = t.child("speed")) {
        const std::string unit = sp.attribute("unit").as_string("m/s");
        const std::string max = sp.attribute("max").as_string();
        if (max == "no limit" || max == "undefined" || max.empty()) continue;
        const double v = num(sp, "max");
        r.speed_limit = unit == "km/h" ? v / 3.6 : unit == "mph" ? v * 0.44704 : v;
      }
    const pugi::xml_node pv = n.child("planView");
    if (!pv) fail(n, "road " + r.id + " has no <planView>");
    for (pugi::xml_node g : pv.children("geometry")) r.plan.push_back(geometry(g));
    if (r.plan.empty()) fail(pv, "road " + r.id + " has no <geometry>");
    std::sort(r.plan.begin(), r.plan.end(),
              [](const Geometry& a, const Geometry& b) { return a.s < b.s; });
    if (pugi::xml_node el = n.child("elevationProfile"))
      for (pugi::xml_node e : el.children("elevation")) {
        const Cubic c = cubic(e, "s");
        if (c.a != 0 || c.b != 0 || c.c != 0 || c.d != 0) r.elevated = true;
      }
    if (pugi::xml_node lat = n.child("lateralProfile"))
      for (pugi::xml_node e : lat.children("superelevation")) {
        const Cubic c = cubic(e, "s");
        if (c.a != 0 || c.b != 0 || c.c != 0 || c.d != 0) r.elevated = true;
      }
    const pugi::xml_node lanes = n.child("lanes");
    if (!lanes) fail(n, "road " + r.id + " has no <lanes>");
    for (pugi::xml_node o : lanes.children("laneOffset")) r.lane_offset.push_back(cubic(o, "s"));
    for (pugi::xml_node sec : lanes.children("laneSection")) {
      LaneSection ls;
      ls.line = lineOf(sec);
      ls.s = num(sec, "s");
      for (pugi::xml_node l : sec.child("left").children("lane")) ls.left.push_back(lane(l));
      for (pugi::xml_node l : sec.child("right").children("lane")) ls.right.push_back(lane(l));
      auto byDistance = [](const Lane& a, const Lane& b) {
        return std::abs(a.id) < std::abs(b.id);
      };
      std::sort(ls.left.begin(), ls.left.end(), byDistance);
      std::sort(ls.right.begin(), ls.right.end(), byDistance);
      for (size_t i = 0; i < ls.left.size(); ++i)
        if (ls.left[i].id != static_cast<int>(i) + 1)
          fail(sec, "left lanes must be numbered 1, 2, ... (found " +
                        std::to_string(ls.left[i].id) + ")");
      for (size_t i = 0; i < ls.right.size(); ++i)
        if (ls.right[i].id != -static_cast<int>(i) - 1)
          fail(sec, "right lanes must be numbered -1, -2, ... (found " +
                        std::to_string(ls.right[i].id) + ")");
      r.sections.push_back(std::move(ls));
    }
    if (r.sections.empty()) fail(lanes, "road " + r.id + " has no <laneSection>");
    std::sort(r.sections.begin(), r.sections.end(),
              [](const LaneSection& a, const LaneSection& b) { return a.s < b.s; });
    if (pugi::xml_node sigs = n.child("signals"))
      for (pugi::xml_node sn : sigs.children("signal")) {
        Signal s;
        s.line = lineOf(sn);
        s.id = str(sn, "id");
        s.s = num(sn, "s");
        s.t = num(sn, "t", 0.0);
        s.dynamic = std::string(sn.attribute("dynamic").as_string("no")) == "yes";
        s.type = sn.attribute("type").as_string();
        s.subtype = sn.attribute("subtype").as_string();
        s.orientation = sn.attribute("orientation").as_string("+");
        s.name = sn.attribute("name").as_string();
        r.signals.push_back(std::move(s));
      }
    if (pugi::xml_node objs = n.child("objects"))
      for (pugi::xml_node on : objs.children("object")) {
        Object o;
        o.line = lineOf(on);
        o.id = str(on, "id");
        o.type = on.attribute("type").as_string();
        o.name = on.attribute("name").as_string();
        o.s = num(on, "s");
        o.t = num(on, "t");
        o.hdg = num(on, "hdg", 0.0);
        o.length = num(on, "length", 0.0);
        o.width = num(on, "width", 0.0);
        o.height = num(on, "height", 0.0);
        o.radius = num(on, "radius", 0.0);
        // <outline> under the object (1.4) or under <outlines> (1.5 on).
        auto corners = [&](pugi::xml_node ol) {
          for (pugi::xml_node c : ol.children("cornerRoad")) {
            const double cs = num(c, "s");
            if (!o.outline_s) o.outline_s = std::make_pair(cs, cs);
            o.outline_s->first = std::min(o.outline_s->first, cs);
            o.outline_s->second = std::max(o.outline_s->second, cs);
          }
        };
        for (pugi::xml_node ol : on.children("outline")) corners(ol);
        for (pugi::xml_node ol : on.child("outlines").children("outline")) corners(ol);
        for (double v : {o.length, o.width, o.height, o.radius})
          if (v < 0 || v > 1000) fail(on, "object sizes must lie in [0, 1000] m");
        if (std::abs(o.t) > 1e4 || o.s > r.length + 1e4)
          fail(on, "an object more than 10 km from its road is not supported");
        r.objects.push_back(std::move(o));
      }
    return r;
  }

  Junction junction(const pugi::xml_node& n) const {
    Junction j;
    j.line = lineOf(n);
    j.id = str(n, "id");
    j.name = n.attribute("name").as_string();
    for (pugi::xml_node c : n.children("connection")) {
      Connection cn;
      cn.line = lineOf(c);
      cn.id = str(c, "id");
      cn.incoming = str(c, "incomingRoad");
      cn.connecting = str(c, "connectingRoad");
      cn.contact = str(c, "contactPoint");
      if (cn.contact != "start" && cn.contact != "end")
        fail(c, "contactPoint '" + cn.contact + "'; valid: start, end");
      for (pugi::xml_node ll : c.children("laneLink"))
        cn.lane_links.emplace_back(integer(ll, "from"), integer(ll, "to"));
      j.connections.push_back(std::move(cn));
    }
    for (pugi::xml_node c : n.children("controller")) j.controllers.push_back(str(c, "id"));
    for (pugi::xml_node u : n.children("userData"))
      if (std::string(u.attribute("code").as_string()) == "dreamtown" &&
          std::string(u.attribute("value").as_string()) == "roundabout")
        j.roundabout = true;
    return j;
  }
};

}  // namespace

Map parseOpenDrive(const std::string& path) { return Parser(path).parse(); }

}  // namespace dt::odr
