#include "agents/collect/branches.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>

#include "agents/manoeuvres.h"
#include "world/util/mix64.h"

namespace dt {

namespace fs = std::filesystem;

namespace {

// The four manoeuvres first, the most different first; then sampled ones.
const std::vector<std::string> kFixed = {"brake", "left", "right", "keep"};
constexpr double kSampleEvery_s = 0.5;

// The ego's agent in a branch: the parent's driver (the expert, under its
// steering noise) for the lead-in, then the branch's actions. The expert
// acts every tick, so every frame records what it would do from there.
class BranchDriver : public Demonstration {
 public:
  BranchDriver(SteerNoise& lead, std::string branch, uint64_t lead_ticks, uint64_t seed,
               double tick_s)
      : lead_(lead),
        branch_(std::move(branch)),
        fixed_(std::find(kFixed.begin(), kFixed.end(), branch_) != kFixed.end()),
        lead_ticks_(lead_ticks),
        rng_(seed),
        resample_(std::max(1L, std::lround(kSampleEvery_s / tick_s))) {}
  std::string name() const override { return "branch " + branch_; }
  VehicleControl act(const World& world, int vehicle) override {
    const VehicleControl c = lead_.act(world, vehicle);
    offset_ = lead_.steerOffset();
    if (ticks_++ < lead_ticks_) return c;
    const uint64_t k = ticks_ - 1 - lead_ticks_;  // ticks since the fork tick
    if (k == 0) {
      const VehicleControl& held = world.actor(vehicle).control;
      held_ = {held.acceleration(), held.steer};
    }
    if (fixed_) {
      action_ = manoeuvre(branch_, held_);
    } else if (k % static_cast<uint64_t>(resample_) == 0) {
      std::uniform_real_distribution<double> acc(-1.0, 1.0), steer(-0.6, 0.6);
      const double a = acc(rng_);  // acceleration first, then steering
      const double st = steer(rng_);
      action_ = {a, st};
    }
    const VehicleControl out = VehicleControl::fromAction(action_.acceleration, action_.steering);
    offset_ = out.steer - lead_.intended().steer;
    return out;
  }
  const VehicleControl& intended() const override { return lead_.intended(); }
  double steerOffset() const override { return offset_; }

 private:
  SteerNoise& lead_;
  std::string branch_;
  bool fixed_;  // a manoeuvre, else sampled
  uint64_t lead_ticks_, ticks_ = 0;
  std::mt19937_64 rng_;
  long resample_;
  ModelAction held_, action_;
  double offset_ = 0;
};

}  // namespace

std::vector<std::string> collectBranchNames(int k) {
  std::vector<std::string> out;
  for (int i = 0; i < k; ++i)
    out.push_back(i < static_cast<int>(kFixed.size()) ? kFixed[static_cast<size_t>(i)]
                                                      : "sampled" + std::to_string(i + 1));
  return out;
}

CleaningRule branchCleaningRule(const CollectOptions& o) {
  CleaningRule rule = cleaningRuleOf(o);
  rule.before_violation_s = 0;
  rule.after_violation_s = 0;
  rule.min_usable_s = 0;
  rule.discard_deviation = false;
  return rule;
}

std::string Brancher::prefix(const std::string& file) {
  return fs::path(file).stem().string() + "_f";
}

// The copy of the episode's scene the branches are driven in: rebuilt once
// from its spec, each branch loaded into it from the state saved at its fork.
struct Brancher::Scene {
  Scene(const Context& parent, const SteerNoiseOptions& noise)
      : sc(parent.sc.world().townPtr(), parent.ep.spec),
        expert(sc.world().town(), sc.route(), sc.expertOptions(parent.o.planner)),
        noisy(expert, noise, sc.world().config().tick_s),
        cx{parent.o, parent.ep, parent.rig, parent.renderer, parent.bev, sc, parent.hz} {}
  Scenario sc;
  Expert expert;
  SteerNoise noisy;
  Context cx;
};

Brancher::Brancher(const Context& cx, Recording& parent, const SteerNoise& driver)
    : cx_(cx), parent_(parent), driver_(driver) {
  const double tick_s = cx.sc.world().config().tick_s;
  const auto ticks = [&](double s) { return static_cast<uint64_t>(std::llround(s / tick_s)); };
  lead_ = ticks(cx.o.branch_lead_s);
  horizon_ = std::max<uint64_t>(1, ticks(cx.o.branch_horizon_s));
  every_ = std::max<uint64_t>(1, ticks(cx.o.branch_every_s));
}

Brancher::~Brancher() = default;

void Brancher::beforeTick(const Episode& episode) {
  if (cx_.o.branches <= 0 || episode.done()) return;
  // Fork ticks every_, 2 every_, ...: the state is saved lead_ before each,
  // where a branch can still drive its whole horizon within the tick limit.
  const uint64_t t = episode.result().ticks + lead_;
  if (t < every_ || t % every_ != 0 || t + horizon_ > episode.maxTicks()) return;
  fork(episode, t);
}

void Brancher::fork(const Episode& episode, uint64_t fork_tick) {
  StateWriter w;
  episode.saveState(w, /*ego_agent=*/false, /*sinks=*/false);
  driver_.saveState(w);
  parent_.mon.saveState(w);
  parent_.rew.saveState(w);
  parent_.rec.saveProgress(w);
  const std::string state = w.take();
  const uint64_t t0 = episode.result().ticks;
  if (!scene_) scene_ = std::make_unique<Scene>(cx_, driver_.options());
  Scenario& sc = scene_->sc;
  World& world = sc.world();
  const std::string parent_file = fs::path(parent_.path).filename().string();
  const std::vector<std::string> names = collectBranchNames(cx_.o.branches);
  for (size_t b = 0; b < names.size(); ++b) {
    char name[200];
    std::snprintf(name, sizeof name, "%s%06llu_%s.h5", prefix(cx_.ep.file).c_str(),
                  static_cast<unsigned long long>(fork_tick), names[b].c_str());
    const std::string path = (fs::path(cx_.o.out) / name).string();
    auto rc = std::make_unique<Recording>(scene_->cx, path, sc.ego(), "branch", 0, sc.route());
    rc->out.attribute("parent", parent_file);
    rc->out.attribute("fork_tick", static_cast<int64_t>(fork_tick));
    rc->out.attribute("branch", names[b]);
    rc->out.attribute("lead_frames", static_cast<int64_t>(lead_));
    rc->rule = branchCleaningRule(cx_.o);
    Episode ep(world, {sc.ego(), nullptr}, sc.others(), {rc.get()}, episode.maxTicks(),
               sc.controllers());
    ep.begin();
    StateReader r(state, "a fork of " + parent_file);
    ep.loadState(r);
    scene_->noisy.loadState(r);
    rc->mon.loadState(r);
    rc->rew.loadState(r);
    rc->rec.loadProgress(r);
    r.finish();
    rc->first_infraction = rc->mon.log().infractions.size();
    rc->t0_s = static_cast<double>(t0) * world.config().tick_s;
    const uint64_t seed = mix64(cx_.ep.hash ^ (fork_tick << 8) ^ b);
    BranchDriver driver(scene_->noisy, names[b], lead_, seed, world.config().tick_s);
    rc->rec.setDemonstration(&driver);
    for (uint64_t i = 0; i < lead_ + horizon_ && !ep.done(); ++i) {
      ep.prepare();  // the driver sees what the parent's saw: the others have acted
      ep.step(driver.act(world, sc.ego()));
    }
    ep.end();
    Cleaning clean = rc->close();
    spdlog::debug("{}: {} frames, {}", name, rc->rec.frames(), rc->endReason());
    closed_.emplace_back(std::move(rc), std::move(clean));
  }
}

}  // namespace dt
