#include "eval/imagine_baselines.h"

#include "agents/expert.h"
#include "agents/world_model.h"

namespace dt {

namespace {

constexpr double kHz = 5.0;
constexpr int kSize = 96;

class Baseline : public Agent, public WorldModel {
 public:
  Baseline(const Town& town, const Route& route, Scenario* sc, bool blind)
      : expert_(town, route, sc->expertOptions()), blind_(blind) {}
  std::string name() const override { return blind_ ? "blind:" : "oracle:"; }
  VehicleControl act(const World& w, int v) override {
    stepped_ = ticks_++ % static_cast<uint64_t>(ticksPerModelStep(w.config().tick_s, kHz)) == 0;
    const VehicleControl c = expert_.act(w, v);  // every tick, as it plans
    if (stepped_) last_ = c;
    return last_;
  }
  WorldModel* worldModel() override { return this; }
  double modelHz() const override { return kHz; }
  int bevSize() const override { return kSize; }
  bool stepped() const override { return stepped_; }
  void offerSimulator(const Simulate& s) override { simulate_ = s; }
  std::vector<ClassMap> imagine(const std::vector<ModelAction>& actions) override {
    if (!simulate_) throw AgentError(name() + " imagines only where the simulator is offered");
    std::vector<ClassMap> m = simulate_(
        blind_ ? std::vector<ModelAction>(actions.size(), ModelAction{-1.0, 0.0}) : actions);
    // A branch the episode's end cut short: its last state, held.
    m.resize(actions.size(), m.empty() ? ClassMap(kSize * kSize, 0) : m.back());
    return m;
  }
  std::vector<ModelAction> plan(int steps) override {
    return std::vector<ModelAction>(static_cast<size_t>(steps),
                                    ModelAction{last_.acceleration(), last_.steer});
  }

 private:
  Expert expert_;
  bool blind_;
  Simulate simulate_;
  uint64_t ticks_ = 0;
  bool stepped_ = false;
  VehicleControl last_;
};

}  // namespace

AgentKind imagineBaselines() {
  AgentKind k;
  k.usage = "oracle: or blind: (imagine's reference world models)";
  k.matches = [](const std::string& s) { return s == "oracle:" || s == "blind:"; };
  k.check = [](const std::string&) {};
  k.make = [](const std::string& s, const TownPtr& town, const Route& route, Scenario* sc) {
    return std::make_unique<Baseline>(*town, route, sc, s == "blind:");
  };
  return k;
}

}  // namespace dt
