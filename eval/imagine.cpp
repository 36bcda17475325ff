#include "eval/imagine.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <set>

#include "agents/expert.h"
#include "agents/manoeuvres.h"
#include "agents/world_model.h"
#include "eval/imagine_vpq.h"
#include "world/bev.h"
#include "world/util/chart.h"
#include "world/util/input_error.h"

namespace dt {

namespace {

using json = nlohmann::json;
constexpr int kClasses = 5;  // imagineClasses()

// The reported class of a class-map pixel: 0 road, 1 lane marking, 2 vehicle,
// 3 pedestrian, 4 lights (green, yellow or red); -1 none of them.
int reported(uint8_t c) {
  switch (c) {
    case kBevRoad:
      return 0;
    case kBevLaneMarking:
      return 1;
    case kBevVehicle:
      return 2;
    case kBevPedestrian:
      return 3;
    case kBevGreen:
    case kBevYellow:
    case kBevRed:
      return 4;
    default:
      return -1;
  }
}

// IoU per reported class of two class maps; NaN where both lack the class.
std::array<double, kClasses> iou(const ClassMap& a, const ClassMap& b) {
  std::array<double, kClasses> in{}, un{};
  for (size_t i = 0; i < a.size(); ++i) {
    const int x = reported(a[i]), y = reported(b[i]);
    if (x >= 0) un[static_cast<size_t>(x)] += 1;
    if (y >= 0 && y != x) un[static_cast<size_t>(y)] += 1;
    if (x >= 0 && x == y) in[static_cast<size_t>(x)] += 1;
  }
  std::array<double, kClasses> out{};
  for (size_t k = 0; k < out.size(); ++k) out[k] = un[k] > 0 ? in[k] / un[k] : std::nan("");
  return out;
}

// The mean IoU over the classes either map has, over the steps both have:
// how alike two futures are.
double similarity(const std::vector<ClassMap>& a, const std::vector<ClassMap>& b) {
  double sum = 0;
  int n = 0;
  for (size_t t = 0; t < std::min(a.size(), b.size()); ++t)
    for (double v : iou(a[t], b[t]))
      if (std::isfinite(v)) sum += v, ++n;
  return n ? sum / n : 0.0;
}

// The ego's footprint in a class map of side S: its bounding box in pixels.
struct Footprint {
  int r0 = 0, r1 = 0, c0 = 0, c1 = 0;
};
Footprint footprint(const ActorState& ego, int S) {
  const double scale = static_cast<double>(S) / kBevSize;
  Footprint f{S, -1, S, -1};
  for (double x : {-ego.extent[0], ego.extent[0]})
    for (double y : {-ego.extent[1], ego.extent[1]}) {
      const BevPoint p = egoToBev(Vec2(x, y));
      f.r0 = std::min(f.r0, static_cast<int>(std::floor(p.row * scale)));
      f.r1 = std::max(f.r1, static_cast<int>(std::ceil(p.row * scale)));
      f.c0 = std::min(f.c0, static_cast<int>(std::floor(p.col * scale)));
      f.c1 = std::max(f.c1, static_cast<int>(std::ceil(p.col * scale)));
    }
  f.r0 = std::max(0, f.r0), f.c0 = std::max(0, f.c0);
  f.r1 = std::min(S - 1, f.r1), f.c1 = std::min(S - 1, f.c1);
  return f;
}

// What a class map says of the ego: something in its footprint (a
// collision), most of its footprint off the road.
struct Imagined {
  bool collision = false, off_road = false;
};
Imagined readEgo(const std::vector<ClassMap>& future, const Footprint& f, int S) {
  Imagined out;
  for (const ClassMap& m : future) {
    int off = 0, all = 0;
    for (int r = f.r0; r <= f.r1; ++r)
      for (int c = f.c0; c <= f.c1; ++c) {
        const uint8_t v = m[static_cast<size_t>(r * S + c)];
        out.collision = out.collision || v == kBevVehicle || v == kBevPedestrian;
        off += v == kBevBackground;
        ++all;
      }
    out.off_road = out.off_road || (all > 0 && 2 * off > all);
  }
  return out;
}

// What happened to the ego in a branch.
struct Outcome {
  bool collision = false, left_lanes = false;
  double distance_m = 0;
};

// A copy of a running episode in which branches are driven: the same
// scenario rebuilt once per episode, each branch loaded into it from the
// state saved at the fork (the World, traffic and walkers, the monitors).
class BranchRunner {
 public:
  explicit BranchRunner(const EpisodeParts& p)
      : sc_(p.town, p.spec),
        mon_(*p.town, sc_.route()),
        rew_(*p.town, sc_.route(), mon_),
        ep_(sc_.world(), {sc_.ego(), nullptr}, sc_.others(), {&mon_, &rew_}, p.episode.maxTicks(),
            sc_.controllers()),
        bev_(p.town) {
    mon_.markParked(sc_.parkedIds());
    ep_.begin();
  }
  static std::string save(const EpisodeParts& p) {
    StateWriter w;
    p.episode.saveState(w, false, false);
    p.monitor.saveState(w);
    p.reward.saveState(w);
    return w.take();
  }
  // From `state`: `prefix` ticks holding `held` (the rest of the model step
  // under way), then one model step of `stride` ticks for each action; with
  // an `expert`, its control at each step's first tick, held, is the action
  // (written into `actions`). The true class maps (side S) after each step,
  // and into `vehicles` (if given) the true vehicles' instances.
  std::vector<ClassMap> drive(const std::string& state, int prefix, const VehicleControl& held,
                              int stride, int steps, std::vector<ModelAction>& actions,
                              Expert* expert, int S, Outcome* outcome,
                              std::vector<InstanceMap>* vehicles = nullptr) {
    StateReader r(state, "a fork");
    ep_.loadState(r);
    mon_.loadState(r);
    rew_.loadState(r);
    r.finish();
    World& w = sc_.world();
    const int ego = sc_.ego();
    const size_t infractions = mon_.log().infractions.size();
    const double outside = mon_.log().outside_lanes_m;
    ActorState last = w.actor(ego);
    double distance = 0;
    const auto tick = [&](const VehicleControl& c) {
      if (ep_.done()) return false;
      ep_.step(c);
      const ActorState now = w.actor(ego);
      distance +=
          std::hypot(now.position[0] - last.position[0], now.position[1] - last.position[1]);
      last = now;
      return true;
    };
    for (int i = 0; i < prefix; ++i) tick(held);
    std::vector<ClassMap> truth;
    for (int k = 0; k < steps && !ep_.done(); ++k) {
      VehicleControl c;
      if (expert) {
        ep_.prepare();  // the expert sees what an ego's agent sees in the loop
        c = w.applyControl(ego, expert->act(w, ego));
        actions.push_back({c.acceleration(), c.steer});
      } else {
        const ModelAction& a = actions[static_cast<size_t>(k)];
        c = VehicleControl::fromAction(a.acceleration, a.steering);
      }
      bool alive = true;
      for (int i = 0; i < stride && alive; ++i) alive = tick(c);
      if (!alive) break;
      const Snapshot now = w.snapshot();
      const BevLabel label = bev_.label(now, poseOf(w.actor(ego)), ego);
      truth.push_back(bevClassMap(label, S));
      if (vehicles)
        vehicles->push_back(trueVehicles(label, bev_.instances(now, nullptr, w.actor(ego)), S));
    }
    if (outcome) {
      for (size_t i = infractions; i < mon_.log().infractions.size(); ++i)
        outcome->collision =
            outcome->collision || mon_.log().infractions[i].type.rfind("collision", 0) == 0;
      outcome->left_lanes = mon_.log().outside_lanes_m > outside;
      outcome->distance_m = distance;
    }
    return truth;
  }

 private:
  Scenario sc_;
  RouteMonitor mon_;
  RewardMonitor rew_;
  Episode ep_;
  BevRenderer bev_;
};

// Everything one driver's forks gave.
struct Figures {
  int forks = 0;
  // [branch][class][step]: IoU over forks (finite values only).
  std::map<std::string, std::vector<std::vector<std::vector<double>>>> iou;
  std::map<std::string, BranchVpq> vpq;  // per branch
  std::vector<double> sensitivity;
  std::vector<double> own_collision, own_imagined_collision, own_left_lanes, own_imagined_off_road,
      own_distance_m, own_collision_agrees, own_lanes_agree;
  // One fork's futures, for the picture: branch -> (truth, imagined).
  std::vector<std::pair<std::string, std::pair<std::vector<ClassMap>, std::vector<ClassMap>>>>
      shown;
  int shown_size = 0;
  double shown_spread = 0;  // 1 - the mean similarity of its branches' true futures
  double hz = 0;            // the model's steps a second
};

class Forker {
 public:
  explicit Forker(const ImagineRequest& req) : req_(req) {}

  void begin(EpisodeParts& p) {
    wm_ = p.agent.worldModel();
    if (!wm_)
      throw InputError("imagine: agent " + p.driver +
                       " has no world model to imagine with; mile: agents have one (a run "
                       "with the RSSM and the BEV decoder), experts do not");
    if (!wm_->plans() &&
        std::find(req_.branches.begin(), req_.branches.end(), "own") != req_.branches.end())
      throw InputError("imagine: " + p.driver +
                       " has no plan(steps), which the own branch drives: leave own out of "
                       "the branches or give the model one");
    const double hz = wm_->modelHz();
    if (!(hz > 0) || req_.horizon > static_cast<int>(std::lround(4.0 * hz)) + 0)
      throw InputError("imagine: --horizon " + std::to_string(req_.horizon) + " model steps is " +
                       std::to_string(req_.horizon / hz) + " s at " + p.driver +
                       "'s rate; give at most 4 s (" +
                       std::to_string(static_cast<int>(std::lround(4.0 * hz))) + " steps)");
    // The expert branch's driver: the privileged expert on the same route,
    // following the episode without driving it (and so without the traffic's
    // junction arbiter, whose claims would change the episode).
    ExpertOptions o;
    shadow_ = std::make_unique<Expert>(*p.town, p.scenario.route(), o);
    runner_.reset();
    last_fork_ = 0;
  }

  void tick(EpisodeParts& p) {
    World& w = p.scenario.world();
    shadow_->act(w, p.scenario.ego());
    const uint64_t ticks = p.episode.result().ticks;
    const auto every =
        static_cast<uint64_t>(std::max(1L, std::lround(req_.every_s / w.config().tick_s)));
    const int stride = ticksPerModelStep(w.config().tick_s, wm_->modelHz());
    // Only where every branch can run its whole horizon before the tick limit.
    const uint64_t needs = static_cast<uint64_t>(stride - 1 + req_.horizon * stride);
    if (ticks < last_fork_ + every || !wm_->stepped() || p.episode.done() ||
        ticks + needs > p.episode.maxTicks())
      return;
    last_fork_ = ticks;
    fork(p, stride);
  }

  std::map<std::string, Figures>& figures() { return figures_; }

 private:
  using Maps = std::map<std::string, std::vector<ClassMap>>;  // per branch
  using Vehicles = std::map<std::string, std::vector<InstanceMap>>;

  // `stride`: the ticks of one model step.
  void fork(EpisodeParts& p, int stride) {
    if (!runner_) runner_ = std::make_unique<BranchRunner>(p);
    const World& w = p.scenario.world();
    const int ego = p.scenario.ego();
    const int H = req_.horizon, S = wm_->bevSize();
    const std::string state = BranchRunner::save(p);
    StateWriter xs;
    shadow_->saveState(xs);
    const std::string expert_state = xs.take();
    const VehicleControl held = w.actor(ego).control;
    const ModelAction keep{held.acceleration(), held.steer};
    wm_->offerSimulator([&](const std::vector<ModelAction>& actions) {
      std::vector<ModelAction> a = actions;
      return runner_->drive(state, stride - 1, held, stride, static_cast<int>(a.size()), a, nullptr,
                            S, nullptr);
    });
    Maps truth, imagined;
    Vehicles true_vehicles, imagined_vehicles;
    Outcome own;
    for (const std::string& b : req_.branches) {
      std::vector<ModelAction> actions;
      std::unique_ptr<Expert> expert;
      if (b == "own") {
        actions = wm_->plan(H);
      } else if (b == "expert") {
        ExpertOptions o;
        expert = std::make_unique<Expert>(*p.town, p.scenario.route(), o);
        StateReader r(expert_state, "the expert's state");
        expert->loadState(r);
      } else {
        actions.assign(static_cast<size_t>(H), manoeuvre(b, keep, req_.steer_step));
      }
      truth[b] = runner_->drive(state, stride - 1, held, stride, H, actions, expert.get(), S,
                                b == "own" ? &own : nullptr, &true_vehicles[b]);
      std::vector<ClassMap>& maps = imagined[b];
      std::vector<InstanceMap>& vehicles = imagined_vehicles[b];
      // A branch the episode's end cut before its first step has nothing to imagine.
      if (!actions.empty()) imagine(p.driver, actions, S, maps, vehicles);
    }
    wm_->offerSimulator({});
    record(p, truth, imagined, true_vehicles, imagined_vehicles, own, S);
  }

  // The model's class maps and vehicles for `actions`, checked: a wrong
  // count or size is the model's error (AgentError), naming it.
  void imagine(const std::string& driver, const std::vector<ModelAction>& actions, int S,
               std::vector<ClassMap>& maps, std::vector<InstanceMap>& vehicles) {
    maps = wm_->imagine(actions);
    const std::vector<WorldModel::Instances> inst = wm_->imaginedInstances();
    if (maps.size() != actions.size())
      throw AgentError(driver + ": imagined " + std::to_string(maps.size()) + " steps for " +
                       std::to_string(actions.size()) + " actions");
    const size_t n = static_cast<size_t>(S) * static_cast<size_t>(S);
    for (const ClassMap& m : maps)
      if (m.size() != n)
        throw AgentError(driver + ": an imagined BEV of " + std::to_string(m.size()) +
                         " pixels, not " + std::to_string(S) + " x " + std::to_string(S));
    if (!inst.empty() && inst.size() != actions.size())
      throw AgentError(driver + ": instances for " + std::to_string(inst.size()) +
                       " imagined steps, not " + std::to_string(actions.size()));
    for (size_t k = 0; k < maps.size(); ++k) {
      if (!inst.empty() && (inst[k].centre.size() != n || inst[k].offset.size() != 2 * n))
        throw AgentError(driver + ": imagined instances of the wrong size (a centre of " +
                         std::to_string(n) + " and offsets of " + std::to_string(2 * n) +
                         " values are needed)");
      vehicles.push_back(imaginedVehicles(maps[k], inst.empty() ? nullptr : &inst[k], S));
    }
  }

  void record(EpisodeParts& p, const Maps& truth, const Maps& imagined,
              const Vehicles& true_vehicles, const Vehicles& imagined_vehicles, const Outcome& own,
              int S) {
    Figures& f = figures_[p.driver];
    ++f.forks;
    f.hz = wm_->modelHz();
    const int H = req_.horizon;
    for (const std::string& b : req_.branches)
      f.vpq.emplace(b, BranchVpq(H))
          .first->second.add(imagined_vehicles.at(b), true_vehicles.at(b));
    for (const std::string& b : req_.branches) {
      auto& per = f.iou[b];
      per.resize(kClasses, std::vector<std::vector<double>>(static_cast<size_t>(H)));
      const auto& t = truth.at(b);
      const auto& m = imagined.at(b);
      for (size_t k = 0; k < std::min(t.size(), m.size()); ++k) {
        const auto v = iou(m[k], t[k]);
        for (size_t c = 0; c < kClasses; ++c)
          if (std::isfinite(v[c])) per[c][k].push_back(v[c]);
      }
    }
    // Action sensitivity: how much better each branch's imagination matches
    // its own truth than the other branches' truths.
    if (req_.branches.size() > 1) {
      double sum = 0;
      for (const std::string& a : req_.branches) {
        double others = 0;
        for (const std::string& b : req_.branches)
          if (b != a) others += similarity(imagined.at(a), truth.at(b));
        sum += similarity(imagined.at(a), truth.at(a)) -
               others / static_cast<double>(req_.branches.size() - 1);
      }
      f.sensitivity.push_back(sum / static_cast<double>(req_.branches.size()));
    }
    if (imagined.count("own")) {
      const Imagined im =
          readEgo(imagined.at("own"), footprint(p.scenario.world().actor(p.scenario.ego()), S), S);
      f.own_collision.push_back(own.collision);
      f.own_imagined_collision.push_back(im.collision);
      f.own_collision_agrees.push_back(own.collision == im.collision);
      f.own_left_lanes.push_back(own.left_lanes);
      f.own_imagined_off_road.push_back(im.off_road);
      f.own_lanes_agree.push_back(own.left_lanes == im.off_road);
      f.own_distance_m.push_back(own.distance_m);
    }
    // The picture shows the fork whose branches' true futures differ most
    // (the first of them): a car waiting at a red light has one future.
    double spread = 0;
    int pairs = 0;
    for (size_t a = 0; a < req_.branches.size(); ++a)
      for (size_t b = a + 1; b < req_.branches.size(); ++b, ++pairs)
        spread += 1.0 - similarity(truth.at(req_.branches[a]), truth.at(req_.branches[b]));
    if (pairs) spread /= pairs;
    if (f.shown.empty() || spread > f.shown_spread) {
      f.shown.clear();
      f.shown_spread = spread;
      f.shown_size = S;
      for (const std::string& b : req_.branches)
        f.shown.push_back({b, {truth.at(b), imagined.at(b)}});
    }
  }

  const ImagineRequest& req_;
  WorldModel* wm_ = nullptr;
  std::unique_ptr<Expert> shadow_;
  std::unique_ptr<BranchRunner> runner_;
  uint64_t last_fork_ = 0;
  std::map<std::string, Figures> figures_;
};

// One fork's futures: a row per branch, each step's true BEV above its
// imagined one, a light gap between steps.
void writeSheet(const std::string& path, const Figures& f, int H) {
  const int S = f.shown_size, gap = 4, label = 0;
  Image img;
  img.channels = 3;
  img.cols = H * (S + gap) + gap;
  img.rows = static_cast<int>(f.shown.size()) * (2 * S + 3 * gap) + gap + label;
  img.data.assign(static_cast<size_t>(img.rows * img.cols * 3), 235);
  const auto paint = [&](const ClassMap& m, int top, int left) {
    for (int r = 0; r < S; ++r)
      for (int c = 0; c < S; ++c) {
        const BevColour col = bevPalette(m[static_cast<size_t>(r * S + c)]);
        uint8_t* px = &img.data[static_cast<size_t>(((top + r) * img.cols + left + c) * 3)];
        px[0] = col.r, px[1] = col.g, px[2] = col.b;
      }
  };
  for (size_t b = 0; b < f.shown.size(); ++b) {
    const int top = gap + static_cast<int>(b) * (2 * S + 3 * gap);
    const auto& [truth, imagined] = f.shown[b].second;
    for (int k = 0; k < H; ++k) {
      const int left = gap + k * (S + gap);
      if (static_cast<size_t>(k) < truth.size()) paint(truth[static_cast<size_t>(k)], top, left);
      if (static_cast<size_t>(k) < imagined.size())
        paint(imagined[static_cast<size_t>(k)], top + S + gap, left);
    }
  }
  writePng(path, img);
}

json stepsJson(const std::vector<std::vector<double>>& per_step) {
  json out = json::array();
  for (const auto& v : per_step) out.push_back(meanStdJson(meanStd(v)));
  return out;
}

}  // namespace

const std::vector<std::string>& imagineBranches() {
  static const std::vector<std::string> b = {"own", "expert", "brake", "keep", "left", "right"};
  return b;
}

const std::vector<std::string>& imagineClasses() {
  static const std::vector<std::string> c = {"road", "lane_marking", "vehicle", "pedestrian",
                                             "lights"};
  return c;
}

json runImagine(const ImagineRequest& req, const LearnedAgents& learned) {
  const auto& valid = imagineBranches();
  std::set<std::string> seen;
  std::string names;
  for (const std::string& v : valid) names += (names.empty() ? "" : ", ") + v;
  if (req.branches.empty()) throw InputError("imagine: --branches: give at least one of " + names);
  for (const std::string& b : req.branches) {
    if (std::find(valid.begin(), valid.end(), b) == valid.end())
      throw InputError("imagine: --branches: unknown branch '" + b + "'; valid: " + names);
    if (!seen.insert(b).second) throw InputError("imagine: --branches: '" + b + "' given twice");
  }
  if (req.horizon < 1) throw InputError("imagine: --horizon: give >= 1 model steps");
  if (!(req.every_s > 0)) throw InputError("imagine: --every: give seconds > 0");
  const Suite suite = loadSuite(req.suite);
  Forker forker(req);
  EvalOutputs out = req.eval;
  out.on_begin = [&](EpisodeParts& p) { forker.begin(p); };
  out.on_tick = [&](EpisodeParts& p) { forker.tick(p); };
  const std::vector<EpisodeRecord> eps = evaluate(suite, req.agents, req.repetitions, learned, out);
  const auto summaries = summariseAgents(eps, req.repetitions);
  // Every driver, with the errors that ended its episodes (a model's
  // exception or wrong shape), forks or none.
  std::map<std::string, std::vector<std::string>> errors;
  for (const EpisodeRecord& e : eps) {
    forker.figures()[e.agent];
    if (!e.error.empty()) errors[e.agent].push_back(e.error);
  }
  json agents = json::array();
  std::vector<Chart> charts;
  int index = 0;
  for (auto& [driver, f] : forker.figures()) {
    json branches = json::object();
    for (const auto& [b, per] : f.iou) {
      json classes = json::object();
      for (size_t c = 0; c < per.size(); ++c) classes[imagineClasses()[c]] = stepsJson(per[c]);
      branches[b] = {{"iou", classes}, {"vpq_vehicle", f.vpq.at(b).toJson()}};
    }
    const auto rate = [](const std::vector<double>& v) { return meanStdJson(meanStd(v)); };
    json a = {{"agent", driver},
              {"forks", f.forks},
              {"horizon", req.horizon},
              {"branches", branches},
              {"action_sensitivity", rate(f.sensitivity)},
              {"errors", errors[driver]}};
    if (!f.own_distance_m.empty())
      a["own_plan"] = {{"collision", rate(f.own_collision)},
                       {"imagined_collision", rate(f.own_imagined_collision)},
                       {"collision_agrees", rate(f.own_collision_agrees)},
                       {"left_lanes", rate(f.own_left_lanes)},
                       {"imagined_off_road", rate(f.own_imagined_off_road)},
                       {"lanes_agree", rate(f.own_lanes_agree)},
                       {"distance_m", rate(f.own_distance_m)}};
    if (!req.out.empty() && !f.shown.empty()) {
      std::filesystem::create_directories(req.out);
      const std::string stem =
          (std::filesystem::path(req.out) / ("agent" + std::to_string(index))).string();
      writeSheet(stem + "_fork.png", f, req.horizon);
      a["fork_sheet"] = stem + "_fork.png";
      Chart chart;
      chart.stem = stem + "_iou";
      chart.cols = 3;
      for (size_t c = 0; c < kClasses; ++c) {
        ChartPanel panel;
        panel.title = imagineClasses()[c];
        panel.xlabel = "seconds ahead";
        panel.ylabel = "IoU, imagined against true";
        for (const auto& [b, per] : f.iou) {
          ChartSeries s;
          s.name = b;
          for (size_t k = 0; k < per[c].size(); ++k) {
            if (per[c][k].empty()) continue;
            const MeanStd m = meanStd(per[c][k]);
            s.x.push_back(static_cast<double>(k + 1) / f.hz);
            s.y.push_back(m.mean);
            s.lo.push_back(m.ci95.lo);
            s.hi.push_back(m.ci95.hi);
          }
          panel.series.push_back(std::move(s));
        }
        chart.panels.push_back(std::move(panel));
      }
      charts.push_back(std::move(chart));
    }
    agents.push_back(std::move(a));
    ++index;
  }
  if (!charts.empty()) drawChartsOrWarn(charts, "dreamtown imagine again");
  return {{"suite", suite.name},
          {"every_s", req.every_s},
          {"branches", req.branches},
          {"agents", agents},
          {"driving", summaryJson(suite.name, summaries)}};
}

}  // namespace dt
