#include "agents/collect/collect.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "agents/collect/branches.h"
#include "agents/collect/dagger.h"
#include "agents/collect/recording.h"
#include "agents/collect/steer_noise.h"
#include "agents/dataset/dataset.h"
#include "agents/monitors.h"
#include "agents/reward.h"
#include "agents/scenario.h"
#include "world/bev.h"
#include "world/render/gl_context.h"
#include "world/render/renderer.h"
#include "world/render/version.h"
#include "world/rig.h"
#include "world/towns/town_catalog.h"
#include "world/util/io.h"
#include "world/util/mix64.h"
#include "world/util/progress.h"
#include "world/weather.h"

namespace dt {

namespace fs = std::filesystem;
using json = nlohmann::json;
using clk = std::chrono::steady_clock;

namespace {

double since(clk::time_point t0) { return std::chrono::duration<double>(clk::now() - t0).count(); }

// "a,b,c"; an empty name ("test,,", ",a") is a typo, refused naming `flag`.
std::vector<std::string> splitList(const std::string& s, const char* flag) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  bool gap = false;
  while (std::getline(ss, item, ',')) {
    gap = gap || item.empty();
    out.push_back(item);
  }
  // getline yields no item after a trailing comma.
  if (gap || (!s.empty() && s.back() == ','))
    throw InputError(std::string(flag) + " '" + s + "': an empty name between commas");
  return out;
}

}  // namespace

std::vector<std::string> resolveTowns(const std::string& spec) {
  std::vector<std::string> out;
  for (const std::string& name : splitList(spec, "--towns")) {
    if (name == "train" || name == "test") {
      for (std::string& t : townsOfSplit(name)) out.push_back(std::move(t));
      continue;
    }
    if (!findTownSpec(name, "--towns"))
      throw InputError("--towns: unknown town '" + name + "'; valid: train, test or " +
                       validTownNames());
    out.push_back(name);
  }
  if (out.empty()) throw InputError("--towns: give at least one town (or 'train')");
  return out;
}

std::vector<std::string> resolveWeathers(const std::string& spec) {
  std::vector<std::string> out;
  for (const std::string& name : splitList(spec, "--weathers")) {
    if (name == "train" || name == "test") {
      for (std::string& w : weathersOfSplit(name)) out.push_back(std::move(w));
      continue;
    }
    weatherByName(name);  // throws InputError listing the presets
    out.push_back(name);
  }
  if (out.empty()) throw InputError("--weathers: give at least one weather (or 'train')");
  return out;
}

// ---------------------------------------------------------------------------
// The collection job

namespace {

// The episodes' progress bar (world/util/progress.h), fed every tick; the
// per-episode log lines are the plain progress.
class Progress : public EpisodeSink {
 public:
  Progress(int episodes, uint64_t max_ticks)
      : bar_(episodes, "episode", "frames/s"), max_ticks_(max_ticks) {}
  void tick(const World&, int, const VehicleControl&) override {
    ++ticks_;
    const double per_ep =
        recorded_ ? static_cast<double>(done_ticks_) / recorded_ : double(max_ticks_);
    bar_.update(done_ + std::min(0.99, static_cast<double>(ticks_) / per_ep),
                static_cast<double>(done_ticks_ + ticks_));
  }
  void episodeDone(uint64_t ticks) {
    ++done_;
    ++recorded_;
    done_ticks_ += ticks;
    ticks_ = 0;
    bar_.update(done_, static_cast<double>(done_ticks_));
  }
  // Another process took it: done, but not an episode's length for the ETA.
  void episodeTakenElsewhere() {
    ++done_;
    bar_.update(done_, static_cast<double>(done_ticks_));
  }
  int done() const { return done_; }
  void clear() const { bar_.clear(); }
  std::string eta() const { return bar_.eta(); }

 private:
  ProgressBar bar_;
  int done_ = 0, recorded_ = 0;
  uint64_t max_ticks_, ticks_ = 0, done_ticks_ = 0;
};

}  // namespace

namespace {

json settingsOf(const CollectOptions& o) {
  // Not the episode count: a rerun with more episodes extends the dataset
  // (episode k is the same episode whatever the count).
  json s = {{"towns", o.towns},
            {"weathers", o.weathers},
            {"rig", o.rig},
            {"planner", o.planner},
            {"seed", o.seed},
            {"max_ticks", o.max_ticks},
            {"min_usable_s", o.min_usable_s},
            {"all_agents", o.all_agents},
            {"renderer_version", kRendererVersion}};
  // Only when on, so that datasets made before the setting existed still extend.
  if (o.steer_noise > 0) s["steer_noise"] = o.steer_noise;
  if (!o.learner.empty()) {
    s["learner"] = o.learner;
    s["learner_share"] = o.learner_share;
    if (o.learner_takeover_m > 0) s["learner_takeover_m"] = o.learner_takeover_m;
  }
  if (o.scene.vehicles >= 0) s["vehicles"] = o.scene.vehicles;
  if (o.scene.walkers >= 0) s["walkers"] = o.scene.walkers;
  if (o.scene.parked_per_km >= 0) s["parked_per_km"] = o.scene.parked_per_km;
  if (o.scene.parked_every_m > 0) s["parked_every_m"] = o.scene.parked_every_m;
  if (o.branches > 0) {
    s["branches"] = o.branches;
    s["branch_horizon_s"] = o.branch_horizon_s;
    s["branch_every_s"] = o.branch_every_s;
    s["branch_lead_s"] = o.branch_lead_s;
  }
  return s;
}

EpisodePlan planEpisode(const CollectOptions& o, int k) {
  EpisodePlan e;
  e.index = k;
  const size_t nt = o.towns.size(), nw = o.weathers.size();
  e.town = o.towns[static_cast<size_t>(k) % nt];
  e.weather = o.weathers[(static_cast<size_t>(k) / nt) % nw];
  const uint64_t h = mix64(o.seed * 0x100000001b3ull + static_cast<uint64_t>(k));
  e.hash = h;
  e.spec = o.scene;
  e.spec.weather = e.weather;
  e.spec.route_seed = h % 1000000007ull;
  // Drawn even when fixed, so that fixing one count leaves the other draws as they were.
  const int vehicles = 20 + static_cast<int>((h >> 20) % 21);
  const int walkers = 20 + static_cast<int>((h >> 30) % 41);
  const int parked = static_cast<int>((h >> 40) % 3);
  if (e.spec.vehicles < 0) e.spec.vehicles = vehicles;
  if (e.spec.walkers < 0) e.spec.walkers = walkers;
  if (e.spec.parked_per_km < 0) e.spec.parked_per_km = parked;
  e.spec.traffic_planner = o.planner;
  char name[96];
  std::string town_part = e.town;  // STYLE:SEED is written STYLE-SEED in the file name
  std::replace(town_part.begin(), town_part.end(), ':', '-');
  std::snprintf(name, sizeof name, "ep%06d_%s_%s.h5", k, town_part.c_str(), e.weather.c_str());
  e.file = name;
  return e;
}

json cleaningJson(const CleaningRule& c) {
  json j = {{"before_violation_s", c.before_violation_s},
            {"after_violation_s", c.after_violation_s},
            {"blocked_s", c.blocked_s},
            {"min_usable_s", c.min_usable_s}};
  if (!c.discard_deviation) j["discard_deviation"] = false;
  return j;
}

}  // namespace

namespace {

// --all-agents: every traffic vehicle that can carry the rig as the ego does
// (roof below the lowest camera, so the cameras see what the ego's would: a
// van's or a bus's would be inside its body) is recorded as well, each with
// its own rig, one file per route it drives (a traffic vehicle takes a new
// random route when one ends or when it is unjammed), named
// epKKKKKK_<town>_<weather>_v<vehicle>_r<route>.h5.
class FleetRecorder : public EpisodeSink {
 public:
  explicit FleetRecorder(const Context& cx) : cx_(cx) {
    double lowest = 1e9;
    for (const CameraSpec& cam : cx.rig.cameras) lowest = std::min(lowest, cam.z);
    for (int id : cx.sc.traffic().vehicleIds())
      if (2.0 * cx.sc.world().actor(id).extent[2] < lowest - 0.1) carriers_.push_back(id);
  }
  void tick(const World& w, int, const VehicleControl& c) override {
    for (int id : carriers_) {
      const TrafficDriver& d = cx_.sc.traffic().driver(id);
      auto it = open_.find(id);
      if (it != open_.end() && (d.routes() != it->second.route || !d.route())) {
        closeOne(it->second.rec);
        open_.erase(it);
        it = open_.end();
      }
      if (it == open_.end()) {
        if (!d.route() || done_[id] == d.routes()) continue;
        char name[160];
        std::snprintf(name, sizeof name, "%s_v%d_r%d.h5",
                      fs::path(cx_.ep.file).stem().string().c_str(), id, d.routes());
        const std::string path = (fs::path(cx_.o.out) / name).string();
        Open o{d.routes(),
               std::make_unique<Recording>(cx_, path, id, "traffic", d.routes(), *d.route())};
        o.rec->begin(w, id);
        it = open_.emplace(id, std::move(o)).first;
      }
      it->second.rec->tick(w, id, c);
      if (it->second.rec->wantsStop()) {  // its route is done (or failed): close it now
        done_[id] = d.routes();
        closeOne(it->second.rec);
        open_.erase(it);
      }
    }
  }
  void end(const World&, int) override {
    for (auto& [id, o] : open_) closeOne(o.rec);
    open_.clear();
  }
  const std::vector<std::pair<std::unique_ptr<Recording>, Cleaning>>& closed() const {
    return closed_;
  }
  uint64_t frames() const {
    uint64_t n = 0;
    for (const auto& [rc, c] : closed_) n += rc->rec.frames();
    return n;
  }

 private:
  struct Open {
    int route;
    std::unique_ptr<Recording> rec;
  };
  void closeOne(std::unique_ptr<Recording>& rc) {
    Cleaning c = rc->close();
    closed_.emplace_back(std::move(rc), std::move(c));
  }
  const Context& cx_;
  std::vector<int> carriers_;  // the traffic vehicles recorded
  std::map<int, Open> open_;
  std::map<int, int> done_;  // vehicle -> the route whose recording ended early
  std::vector<std::pair<std::unique_ptr<Recording>, Cleaning>> closed_;
};

}  // namespace

namespace {

// The lock that claims an episode while it is recorded.
std::string claimPath(const CollectOptions& o, const std::string& file) {
  return (fs::path(o.out) / ("." + fs::path(file).stem().string() + ".lock")).string();
}

// Drops these files' entries from the manifest, if there is one.
void forgetEntries(const CollectOptions& o, const std::set<std::string>& files) {
  const fs::path manifest = fs::path(o.out) / "manifest.json";
  const auto guard = FileLock::lock((fs::path(o.out) / ".manifest.lock").string());
  if (!fs::exists(manifest)) return;
  json j;
  std::ifstream(manifest) >> j;
  json kept = json::array();
  for (const json& x : j.value("episodes", json::array()))
    if (!files.count(x.value("file", ""))) kept.push_back(x);
  j["episodes"] = kept;
  writeFileAtomic(manifest.string(), j.dump(2) + "\n");
}

// An episode collected again (its file was missing or bad) gets new
// branches: those of an earlier, unfinished try go, with their entries.
void removeBranches(const CollectOptions& o, const std::string& file) {
  std::set<std::string> gone;
  const std::string prefix = Brancher::prefix(file);
  for (const auto& entry : fs::directory_iterator(o.out)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(prefix, 0) == 0 && entry.path().extension() == ".h5") gone.insert(name);
  }
  if (gone.empty()) return;
  for (const std::string& name : gone) fs::remove(fs::path(o.out) / name);
  forgetEntries(o, gone);
}

// An episode file already there that `dataset verify` would find bad (a
// damaged file, or one whose manifest hash was taken of damage) is moved
// aside as FILE.bad, its manifest entry dropped, and collected again: true.
// A file the manifest does not list yet is taken as whole.
// `listed`: the manifest's entries by file, read once for the scan (it is
// replaced atomically, so a read needs no lock).
bool repairIfBad(const CollectOptions& o, const std::string& file,
                 const std::map<std::string, ManifestEpisode>& listed) {
  const auto it = listed.find(file);
  if (it == listed.end()) return false;
  const std::string why = checkEpisode((fs::path(o.out) / file).string(), it->second);
  if (why.empty()) return false;
  spdlog::warn("{}: {}; moved aside as {}.bad and collected again", file, why, file);
  fs::rename(fs::path(o.out) / file, fs::path(o.out) / (file + ".bad"));
  forgetEntries(o, {file});
  return true;
}

// The manifest's entries by file; none when there is no readable manifest
// (it is rewritten from the files at the end).
std::map<std::string, ManifestEpisode> listedEpisodes(const CollectOptions& o) {
  std::map<std::string, ManifestEpisode> out;
  if (!fs::exists(fs::path(o.out) / "manifest.json")) return out;
  try {
    for (ManifestEpisode& e : readManifest(o.out).episodes) out[e.file] = std::move(e);
  } catch (const InputError&) {
  }
  return out;
}

}  // namespace

void writeCollectManifest(const CollectOptions& o) {
  // The manifest lists every whole episode of the list on disk, so shards
  // written into one directory add up to the unsharded dataset. An entry
  // already listed is kept as it was (its hash stays the one taken when the
  // file was new, so later damage shows in `dataset verify`).
  const std::string manifest_path = (fs::path(o.out) / "manifest.json").string();
  // Processes sharing the directory write it one at a time.
  const auto guard = FileLock::lock((fs::path(o.out) / ".manifest.lock").string());
  std::map<std::string, json> old;
  if (fs::exists(manifest_path)) {
    json j;
    std::ifstream(manifest_path) >> j;
    for (const json& e : j.value("episodes", json::array())) old[e.value("file", "")] = e;
  }
  json eps = json::array();
  uint64_t frames = 0, ticks = 0;
  int discarded = 0;
  // Every whole episode file of these settings in the directory, in episode order.
  // With --all-agents an episode's traffic recordings follow its ego file.
  std::map<std::pair<int, std::string>, std::string> files;
  for (const auto& entry : fs::directory_iterator(o.out)) {
    const std::string name = entry.path().filename().string();
    int k = -1;
    if (std::sscanf(name.c_str(), "ep%d_", &k) != 1 || k < 0) continue;
    const std::string own = planEpisode(o, k).file;
    const std::string fleet = fs::path(own).stem().string() + "_v";
    const bool h5 = fs::path(name).extension() == ".h5";
    if (name == own)
      files[{k, ""}] = name;
    else if (o.all_agents && name.rfind(fleet, 0) == 0 && h5)
      files[{k, name}] = name;
    // A branch only with its parent: one of a parent never finished is not whole.
    else if (o.branches > 0 && name.rfind(Brancher::prefix(own), 0) == 0 && h5 &&
             fs::exists(fs::path(o.out) / own))
      files[{k, name}] = name;
  }
  for (const auto& [key, file] : files) {
    json e = old.count(file) ? old[file] : manifestEntry(o.out, file, key.first);
    ticks += e.at("ticks").get<uint64_t>();
    if (e.at("discarded").is_null())
      frames += e.at("usable_frames").get<uint64_t>();
    else
      ++discarded;
    eps.push_back(std::move(e));
  }
  json manifest = {{"version", kEpisodeSchemaVersion},
                   {"dreamtown_version", DT_VERSION},
                   {"settings", settingsOf(o)},
                   {"cleaning", cleaningJson(cleaningRuleOf(o))},
                   {"episodes", eps},
                   {"ticks", ticks},
                   {"discarded", discarded},
                   {"frames", frames}};
  if (o.branches > 0) manifest["branch_cleaning"] = cleaningJson(branchCleaningRule(o));
  writeFileAtomic(manifest_path, manifest.dump(2) + "\n");
}

namespace {

// Flags that contradict each other or are out of range: InputError.
void checkOptions(const CollectOptions& o) {
  if (o.shards < 1 || o.shard < 0 || o.shard >= o.shards)
    throw InputError("--shard " + std::to_string(o.shard) + "/" + std::to_string(o.shards) +
                     ": give I/N with 0 <= I < N");
  const auto& planners = motionPlanners();
  if (std::find(planners.begin(), planners.end(), o.planner) == planners.end())
    throw InputError("--planner: unknown planner '" + o.planner +
                     "'; valid: " + validMotionPlanners());
  if (!o.learner.empty()) {
    if (o.steer_noise > 0)
      throw InputError("--learner with --steer-noise: give one way of leaving the expert's path");
    if (!(o.learner_share > 0 && o.learner_share <= 1))
      throw InputError("--learner-share " + std::to_string(o.learner_share) +
                       ": give a share in (0, 1]");
    if (!(o.learner_takeover_m >= 0 && o.learner_takeover_m <= 30))
      throw InputError("--learner-takeover " + std::to_string(o.learner_takeover_m) +
                       ": give metres in [0, 30]");
    if (!o.make_learner) throw std::invalid_argument("collect: a learner without make_learner");
  }
  if (o.branches < 0 || o.branches > 16)
    throw InputError("--branches " + std::to_string(o.branches) + ": give 0 to 16 branches a fork");
  if (o.branches > 0) {
    if (!o.learner.empty())
      throw InputError("--branches with --learner: a learner's state cannot be forked");
    if (!(o.branch_horizon_s >= 0.1 && o.branch_horizon_s <= 10))
      throw InputError("--branch-horizon " + std::to_string(o.branch_horizon_s) +
                       ": give seconds in [0.1, 10]");
    if (!(o.branch_lead_s >= 0 && o.branch_lead_s <= 10))
      throw InputError("--branch-lead " + std::to_string(o.branch_lead_s) +
                       ": give seconds in [0, 10]");
    if (!(o.branch_every_s >= o.branch_lead_s && o.branch_every_s > 0))
      throw InputError("--branch-every " + std::to_string(o.branch_every_s) +
                       ": give seconds > 0 and at least --branch-lead (" +
                       std::to_string(o.branch_lead_s) + ")");
  }
}

// A rerun extends the dataset in `out` only with the settings it was made with.
void checkSameSettings(const CollectOptions& o) {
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
}

}  // namespace

CollectResult collect(const CollectOptions& o) {
  checkOptions(o);
  const Rig rig = loadRig(o.rig);  // InputError lists the rigs
  fs::create_directories(o.out);
  checkSameSettings(o);
  CollectResult res;
  const auto t_all = clk::now();
  std::vector<EpisodePlan> todo;
  const std::map<std::string, ManifestEpisode> listed = listedEpisodes(o);
  for (int k = o.shard; k < o.episodes; k += o.shards) {
    EpisodePlan ep = planEpisode(o, k);
    if (fs::exists(fs::path(o.out) / ep.file) && !repairIfBad(o, ep.file, listed))
      ++res.skipped;  // whole (files get their name only when complete)
    else
      todo.push_back(std::move(ep));
  }
  GlContext ctx;
  std::map<std::string, TownPtr> towns;
  std::map<std::string, std::unique_ptr<Renderer>> renderers;
  std::map<std::string, std::unique_ptr<BevRenderer>> bevs;
  Progress progress(static_cast<int>(todo.size()), o.max_ticks);
  try {
    for (const EpisodePlan& ep : todo) {
      const int k = ep.index;
      const std::string path = (fs::path(o.out) / ep.file).string();
      // The episode is claimed before its .partial is touched: processes on
      // one directory divide the episodes and never write one another's.
      auto claim = FileLock::tryLock(claimPath(o, ep.file));
      if (!claim || fs::exists(path)) {
        if (claim) claim->releaseAndRemove();
        ++res.skipped;
        progress.episodeTakenElsewhere();
        spdlog::info("episode {} ({}): {}", k, ep.file,
                     claim ? "finished by another process" : "another process is collecting it");
        continue;
      }
      if (!towns.count(ep.town)) {
        towns[ep.town] = makeTown(ep.town);
        renderers[ep.town] = std::make_unique<Renderer>(ctx, towns[ep.town]);
        bevs[ep.town] = std::make_unique<BevRenderer>(towns[ep.town]);
      }
      const TownPtr town = towns[ep.town];
      Scenario sc(town, ep.spec);
      Expert expert(*town, sc.route(), sc.expertOptions(o.planner));
      SteerNoiseOptions no;
      no.share = o.steer_noise;
      no.seed = o.seed * 1000003ULL + static_cast<uint64_t>(k);
      SteerNoise noisy(expert, no, sc.world().config().tick_s);
      std::unique_ptr<Agent> learner;
      std::unique_ptr<DaggerMix> mix;
      if (!o.learner.empty()) {
        learner = o.make_learner(town, sc.route());
        DaggerOptions d;
        d.share = o.learner_share;
        d.takeover_gap = o.learner_takeover_m;
        d.seed = no.seed;
        mix = std::make_unique<DaggerMix>(expert, *learner, d, sc.world().config().tick_s);
      }
      Demonstration& driver = mix ? static_cast<Demonstration&>(*mix) : noisy;
      const double hz = 1.0 / sc.world().config().tick_s;
      const Context cx{o, ep, rig, *renderers[ep.town], *bevs[ep.town], sc, hz};
      if (o.branches > 0) removeBranches(o, ep.file);
      Recording ego(cx, path, sc.ego(), "ego", 0, sc.route());
      if (o.steer_noise > 0 || mix) ego.rec.setDemonstration(&driver);
      FleetRecorder fleet(cx);
      Brancher brancher(cx, ego, noisy);
      std::vector<EpisodeSink*> sinks = {&ego, &progress};
      if (o.all_agents) sinks.push_back(&fleet);
      const auto t0 = clk::now();
      Episode run(sc.world(), {sc.ego(), &driver}, sc.others(), sinks, o.max_ticks,
                  sc.controllers());
      run.begin();
      while (!run.done()) {
        brancher.beforeTick(run);
        run.step();
      }
      run.end();
      const EpisodeResult r = run.result();
      const Cleaning clean = ego.close();
      claim->releaseAndRemove();  // after the files have their names
      const double wall = since(t0);
      progress.episodeDone(ego.rec.frames());
      auto add = [&](const Recording& rc, const Cleaning& c) {
        res.frames += rc.rec.frames();
        res.usable_frames += c.usableFrames();
        res.discarded += c.discarded.empty() ? 0 : 1;
        res.bytes += fs::file_size(rc.path);
        res.render_s += rc.rec.renderSeconds();
        res.labels_s += rc.rec.labelSeconds();
        res.write_s += rc.rec.writeSeconds();
        ++res.files;
      };
      add(ego, clean);
      for (const auto& [rc, c] : fleet.closed()) add(*rc, c);
      for (const auto& [rc, c] : brancher.closed()) {
        add(*rc, c);
        ++res.branch_files;
        res.branch_frames += rc->rec.frames();
      }
      res.ego_ticks += mix ? mix->ticks() : noisy.ticks();
      res.noised_ticks += noisy.perturbedTicks();
      if (mix) res.learner_ticks += mix->learnerTicks();
      if (mix) res.takeovers += mix->takeovers();
      res.physics_s += r.physics_s;
      res.agents_s += r.agents_s;
      ++res.episodes;
      progress.clear();
      spdlog::info(
          "[{}/{}, ETA {}] episode {} ({} / {}): {} frames in {:.1f} s ({:.1f} frames/s), {}; "
          "{}{}{}",
          progress.done(), todo.size(), progress.eta(), k, ep.town, ep.weather, ego.rec.frames(),
          wall, (ego.rec.frames() + fleet.frames()) / std::max(wall, 1e-9), ego.endReason(),
          clean.discarded.empty() ? std::to_string(clean.usableFrames()) + " usable"
                                  : "discarded: " + clean.discarded,
          o.all_agents ? fmt::format("; {} traffic recordings, {} frames", fleet.closed().size(),
                                     fleet.frames())
                       : std::string(),
          o.branches > 0 ? fmt::format("; {} branches", brancher.closed().size()) : std::string());
    }
  } catch (...) {
    // The episode in flight is gone with its .partial (~EpisodeWriter); the
    // whole ones stay listed.
    progress.clear();
    if (o.write_manifest) writeCollectManifest(o);
    throw;
  }
  if (o.write_manifest) writeCollectManifest(o);
  res.wall_s = since(t_all);
  return res;
}

}  // namespace dt
