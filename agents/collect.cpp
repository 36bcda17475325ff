#include "agents/collect.h"

#include <openssl/evp.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "agents/scenario.h"
#include "eval/monitors.h"
#include "eval/reward.h"
#include "world/bev.h"
#include "world/io.h"
#include "world/render/gl_context.h"
#include "world/render/renderer.h"
#include "world/render/rig.h"
#include "world/town_catalog.h"
#include "world/weather.h"

namespace dt {

namespace fs = std::filesystem;
using json = nlohmann::json;
using clk = std::chrono::steady_clock;

namespace {

double since(clk::time_point t0) { return std::chrono::duration<double>(clk::now() - t0).count(); }

std::vector<std::string> splitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

uint64_t mix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

// One row per actor: id, kind, x, y, z, yaw, half length, half width, half height, vx, vy.
constexpr size_t kActorRow = 11;

}  // namespace

std::vector<std::string> resolveTowns(const std::string& spec) {
  std::vector<std::string> out;
  for (const std::string& name : splitList(spec)) {
    if (name == "train" || name == "test") {
      for (const auto& t : namedTowns())
        if (t.split == name) out.push_back(t.name);
      continue;
    }
    bool known = false;
    for (const auto& t : namedTowns()) known = known || t.name == name;
    if (!known)
      throw InputError("--towns: unknown town '" + name + "'; valid: train, test or " +
                       validTownNames());
    out.push_back(name);
  }
  if (out.empty()) throw InputError("--towns: give at least one town (or 'train')");
  return out;
}

std::vector<std::string> resolveWeathers(const std::string& spec) {
  std::vector<std::string> out;
  for (const std::string& name : splitList(spec)) {
    if (name == "train" || name == "test") {
      for (const auto& w : weatherPresets())
        if (w.split == name) out.push_back(w.name);
      continue;
    }
    weatherByName(name);  // throws InputError listing the presets
    out.push_back(name);
  }
  if (out.empty()) throw InputError("--weathers: give at least one weather (or 'train')");
  return out;
}

std::string sha256File(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("cannot read " + path);
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr);
  std::vector<char> buf(1 << 16);
  while (f) {
    f.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    if (f.gcount() > 0) EVP_DigestUpdate(ctx, buf.data(), static_cast<size_t>(f.gcount()));
  }
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  EVP_DigestFinal_ex(ctx, md, &len);
  EVP_MD_CTX_free(ctx);
  std::string hex;
  const char* digits = "0123456789abcdef";
  for (unsigned int i = 0; i < len; ++i) {
    hex += digits[md[i] >> 4];
    hex += digits[md[i] & 15];
  }
  return hex;
}

// ---------------------------------------------------------------------------
// Recorder

struct Recorder::Pending {
  Snapshot snap;
  ActorState ego;
  std::vector<CameraImage> images;
  VehicleControl control;
  uint8_t command = 0;
  uint8_t infractions = 0;
  float reward = 0;
};

Recorder::Recorder(EpisodeWriter& out, Renderer& renderer, BevRenderer& bev, const Rig& rig,
                   const Route& route, const RouteMonitor& monitor, const RewardMonitor& reward)
    : out_(out),
      renderer_(renderer),
      bev_(bev),
      rig_(rig),
      monitor_(monitor),
      reward_(reward),
      waypoints_(route.waypoints(bev.town(), 1.0)) {}

void Recorder::begin(const World& /*world*/, int /*ego*/) {
  for (const CameraSpec& c : rig_.cameras) {
    const Eigen::Matrix3d K = c.intrinsics();
    const Eigen::Matrix4d E = c.extrinsics();
    double k[9], e[16];
    for (int r = 0; r < 3; ++r)
      for (int col = 0; col < 3; ++col) k[r * 3 + col] = K(r, col);
    for (int r = 0; r < 4; ++r)
      for (int col = 0; col < 4; ++col) e[r * 4 + col] = E(r, col);
    out_.constant("cameras/" + c.name + "/intrinsics", Dtype::F64, {3, 3}, k);
    out_.constant("cameras/" + c.name + "/extrinsics", Dtype::F64, {4, 4}, e);
  }
}

void Recorder::tick(const World& world, int ego, const VehicleControl& applied) {
  auto p = std::make_unique<Pending>();
  p->snap = world.snapshot();
  p->ego = world.actor(ego);
  p->control = applied;
  auto t0 = clk::now();
  p->images = renderer_.render(world, ego, rig_, world.config().weather, world.tickIndex());
  render_s_ += since(t0);
  // The high-level command of the nearest waypoint ahead.
  const Vec2 q(p->ego.position[0], p->ego.position[1]);
  double best = 1e18;
  const size_t hi = std::min(waypoints_.size(), wp_ + 40);
  for (size_t i = wp_; i < hi; ++i) {
    const double d = (waypoints_[i].pose.p - q).norm();
    if (d < best) best = d, wp_ = i;
  }
  if (!waypoints_.empty()) p->command = static_cast<uint8_t>(waypoints_[wp_].command);
  const size_t n = monitor_.log().infractions.size();
  p->infractions = static_cast<uint8_t>(std::min<size_t>(255, n - infractions_seen_));
  infractions_seen_ = n;
  p->reward = static_cast<float>(reward_.last().total());
  flush(&p->snap);
  pending_ = std::move(p);
}

void Recorder::end(const World& /*world*/, int /*ego*/) { flush(nullptr); }

void Recorder::flush(const Snapshot* next) {
  if (!pending_) return;
  const Pending& p = *pending_;
  auto t0 = clk::now();
  std::vector<Vec2> route_pts;
  for (size_t i = wp_ > 20 ? wp_ - 20 : 0; i < std::min(waypoints_.size(), wp_ + 80); ++i)
    route_pts.push_back(waypoints_[i].pose.p);
  const BevFrame f = bev_.frame(p.snap, next, p.ego, route_pts);
  label_s_ += since(t0);
  t0 = clk::now();
  for (size_t c = 0; c < p.images.size(); ++c) {
    const CameraImage& im = p.images[c];
    const std::string base = "cameras/" + im.camera + "/";
    const size_t h = static_cast<size_t>(im.height), w = static_cast<size_t>(im.width);
    if (!im.rgb.empty()) out_.append(base + "rgb", Dtype::U8, {h, w, 3}, im.rgb.data());
    if (!im.depth.empty()) {
      std::vector<uint16_t> mm(im.depth.size());
      for (size_t i = 0; i < mm.size(); ++i)
        mm[i] = static_cast<uint16_t>(std::clamp(std::lround(im.depth[i] * 1000.0), 0L, 65535L));
      out_.append(base + "depth_mm", Dtype::U16, {h, w}, mm.data());
    }
    if (!im.semantic.empty()) out_.append(base + "semantic", Dtype::U8, {h, w}, im.semantic.data());
    if (!im.instance.empty())
      out_.append(base + "instance", Dtype::U32, {h, w}, im.instance.data());
  }
  const size_t B = kBevSize;
  out_.append("bev/label", Dtype::U8, {B, B}, f.label.bits.data());
  out_.append("bev/centre", Dtype::F32, {B, B}, f.instances.centre.data());
  out_.append("bev/offset", Dtype::F32, {B, B, 2}, f.instances.offset.data());
  out_.append("bev/flow", Dtype::F32, {B, B, 2}, f.instances.flow.data());
  out_.append("route_map", Dtype::U8, {kRouteSize, kRouteSize}, f.route.data());
  const ActorState& e = p.ego;
  const double pose[6] = {e.position[0], e.position[1], e.position[2], e.yaw, e.pitch, e.roll};
  out_.append("ego/pose", Dtype::F64, {6}, pose);
  const float vel[3] = {static_cast<float>(e.velocity[0]), static_cast<float>(e.velocity[1]),
                        static_cast<float>(e.velocity[2])};
  out_.append("ego/velocity", Dtype::F32, {3}, vel);
  const float speed = static_cast<float>(e.speed);
  out_.append("ego/speed", Dtype::F32, {}, &speed);
  const float action[2] = {static_cast<float>(p.control.acceleration()),
                           static_cast<float>(p.control.steer)};
  out_.append("expert/action", Dtype::F32, {2}, action);
  const float control[3] = {static_cast<float>(p.control.throttle),
                            static_cast<float>(p.control.brake),
                            static_cast<float>(p.control.steer)};
  out_.append("expert/control", Dtype::F32, {3}, control);
  out_.append("expert/command", Dtype::U8, {}, &p.command);
  // Every other actor, as rows indexed per tick by (first, count).
  const uint32_t first = static_cast<uint32_t>(actor_rows_);
  uint32_t count = 0;
  for (const ActorState& a : p.snap.actors) {
    if (a.id == e.id) continue;
    const float row[kActorRow] = {
        static_cast<float>(a.id),          static_cast<float>(a.kind),
        static_cast<float>(a.position[0]), static_cast<float>(a.position[1]),
        static_cast<float>(a.position[2]), static_cast<float>(a.yaw),
        static_cast<float>(a.extent[0]),   static_cast<float>(a.extent[1]),
        static_cast<float>(a.extent[2]),   static_cast<float>(a.velocity[0]),
        static_cast<float>(a.velocity[1])};
    out_.append("actors/rows", Dtype::F32, {kActorRow}, row);
    ++count;
  }
  actor_rows_ += count;
  out_.append("actors/first", Dtype::U32, {}, &first);
  out_.append("actors/count", Dtype::U32, {}, &count);
  if (!p.snap.lights.empty()) {
    std::vector<uint8_t> lights;
    for (const auto& l : p.snap.lights) lights.push_back(static_cast<uint8_t>(l.state));
    out_.append("lights", Dtype::U8, {lights.size()}, lights.data());
  }
  out_.append("infractions", Dtype::U8, {}, &p.infractions);
  out_.append("reward", Dtype::F32, {}, &p.reward);
  write_s_ += since(t0);
  ++frames_;
  pending_.reset();
}

// ---------------------------------------------------------------------------
// The collection job

namespace {

json settingsOf(const CollectOptions& o) {
  return {
      {"towns", o.towns},     {"weathers", o.weathers}, {"episodes", o.episodes},  {"rig", o.rig},
      {"planner", o.planner}, {"seed", o.seed},         {"max_ticks", o.max_ticks}};
}

struct EpisodePlan {
  int index;
  std::string town, weather, file;
  ScenarioSpec spec;
};

EpisodePlan planEpisode(const CollectOptions& o, int k) {
  EpisodePlan e;
  e.index = k;
  const size_t nt = o.towns.size(), nw = o.weathers.size();
  e.town = o.towns[static_cast<size_t>(k) % nt];
  e.weather = o.weathers[(static_cast<size_t>(k) / nt) % nw];
  const uint64_t h = mix64(o.seed * 0x100000001b3ull + static_cast<uint64_t>(k));
  e.spec.weather = e.weather;
  e.spec.route_seed = h % 1000000007ull;
  e.spec.min_route_m = 300;
  e.spec.max_route_m = 1500;
  e.spec.vehicles = 20 + static_cast<int>((h >> 20) % 21);
  e.spec.walkers = 20 + static_cast<int>((h >> 30) % 41);
  e.spec.parked_per_km = static_cast<int>((h >> 40) % 3);
  e.spec.traffic_planner = o.planner;
  char name[96];
  std::snprintf(name, sizeof name, "ep%06d_%s_%s.h5", k, e.town.c_str(), e.weather.c_str());
  e.file = name;
  return e;
}

}  // namespace

CollectResult collect(const CollectOptions& o) {
  if (o.shards < 1 || o.shard < 0 || o.shard >= o.shards)
    throw InputError("--shard " + std::to_string(o.shard) + "/" + std::to_string(o.shards) +
                     ": give I/N with 0 <= I < N");
  const auto& planners = motionPlanners();
  if (std::find(planners.begin(), planners.end(), o.planner) == planners.end())
    throw InputError("--planner: unknown planner '" + o.planner +
                     "'; valid: " + validMotionPlanners());
  const Rig rig = loadRig(o.rig);  // InputError lists the rigs
  fs::create_directories(o.out);
  const std::string manifest_path = (fs::path(o.out) / "manifest.json").string();
  const json settings = settingsOf(o);
  if (fs::exists(manifest_path)) {
    json old;
    try {
      std::ifstream(manifest_path) >> old;
    } catch (const std::exception& e) {
      throw InputError(manifest_path + ": not a readable manifest (" + e.what() + ")");
    }
    if (old.value("settings", json()) != settings)
      throw InputError(o.out + " holds a dataset made with other settings (" +
                       old.value("settings", json()).dump() + "); use another --out");
  }
  CollectResult res;
  const auto t_all = clk::now();
  GlContext ctx;
  std::map<std::string, TownPtr> towns;
  std::map<std::string, std::unique_ptr<Renderer>> renderers;
  std::map<std::string, std::unique_ptr<BevRenderer>> bevs;
  for (int k = o.shard; k < o.episodes; k += o.shards) {
    const EpisodePlan ep = planEpisode(o, k);
    const std::string path = (fs::path(o.out) / ep.file).string();
    if (fs::exists(path)) {
      ++res.skipped;
      continue;  // whole (files get their name only when complete)
    }
    if (!towns.count(ep.town)) {
      towns[ep.town] = makeTown(ep.town);
      renderers[ep.town] = std::make_unique<Renderer>(ctx, towns[ep.town]);
      bevs[ep.town] = std::make_unique<BevRenderer>(towns[ep.town]);
    }
    const TownPtr town = towns[ep.town];
    Scenario sc(town, ep.spec);
    ExpertOptions eo;
    eo.planner = o.planner;
    eo.follow.arbiter = sc.arbiter();
    Expert expert(*town, sc.route(), eo);
    RouteMonitor mon(*town, sc.route());
    RewardMonitor rew(*town, sc.route(), mon);
    EpisodeWriter out(path);
    out.attribute("town", ep.town);
    out.attribute("weather", ep.weather);
    out.attribute("seed", static_cast<int64_t>(o.seed));
    out.attribute("episode", static_cast<int64_t>(k));
    out.attribute("route_seed", static_cast<int64_t>(ep.spec.route_seed));
    out.attribute("rig", rig.name);
    out.attribute("planner", o.planner);
    out.attribute("hz", 1.0 / sc.world().config().tick_s);
    out.attribute("dreamtown_version", std::string(DT_VERSION));
    out.attribute("schema_version", static_cast<int64_t>(kEpisodeSchemaVersion));
    out.attribute("traffic_vehicles", static_cast<int64_t>(sc.trafficVehicles()));
    out.attribute("walkers", static_cast<int64_t>(ep.spec.walkers));
    Recorder rec(out, *renderers[ep.town], *bevs[ep.town], rig, sc.route(), mon, rew);
    const auto t0 = clk::now();
    const EpisodeResult r = runEpisode(sc.world(), {sc.ego(), &expert}, sc.others(),
                                       {&mon, &rew, &rec}, o.max_ticks, sc.controllers());
    out.attribute("end_reason",
                  mon.endReason().empty() ? std::string("tick limit") : mon.endReason());
    out.finish();
    const double wall = since(t0);
    res.frames += rec.frames();
    res.bytes += fs::file_size(path);
    res.render_s += rec.renderSeconds();
    res.labels_s += rec.labelSeconds();
    res.write_s += rec.writeSeconds();
    res.physics_s += r.physics_s;
    res.agents_s += r.agents_s;
    ++res.episodes;
    spdlog::info("episode {} ({} / {}): {} frames in {:.1f} s ({:.1f} frames/s), {}", k, ep.town,
                 ep.weather, rec.frames(), wall, rec.frames() / std::max(wall, 1e-9),
                 mon.endReason().empty() ? "tick limit" : mon.endReason());
  }
  // The manifest lists every whole episode of the list on disk, so shards
  // written into one directory add up to the unsharded dataset.
  json eps = json::array();
  uint64_t frames = 0;
  for (int k = 0; k < o.episodes; ++k) {
    const EpisodePlan ep = planEpisode(o, k);
    const std::string path = (fs::path(o.out) / ep.file).string();
    if (!fs::exists(path)) continue;
    EpisodeReader r(path);
    const uint64_t ticks = r.shape("/ego/speed").at(0);
    frames += ticks;
    eps.push_back({{"file", ep.file},
                   {"town", ep.town},
                   {"weather", ep.weather},
                   {"seed", ep.spec.route_seed},
                   {"episode", k},
                   {"ticks", ticks},
                   {"hz", r.numberAttribute("hz")},
                   {"rig", rig.name},
                   {"planner", o.planner},
                   {"sha256", sha256File(path)}});
  }
  const json manifest = {{"version", kEpisodeSchemaVersion},
                         {"dreamtown_version", DT_VERSION},
                         {"settings", settings},
                         {"episodes", eps},
                         {"frames", frames}};
  writeFileAtomic(manifest_path, manifest.dump(2) + "\n");
  res.wall_s = since(t_all);
  return res;
}

}  // namespace dt
