// A Python object as an agent of the C++ Episode loop: `eval --agent
// python:FILE.py:Class` (an interpreter embedded in the CLI) and
// `dreamtown.evaluate({...})` (from Python) drive it beside the built-in
// agents on identical episodes.
//
// The object has act(obs) -> [acceleration, steering] (or a control dict),
// optionally reset(info) before each episode and a `sensors` dict with the
// Env arguments of the same names (rig, privileged, expert; default: the
// front rig, nothing privileged). It observes exactly what Env would show it:
// the fields of agents/collect/observer.h right after each tick, and the expert's
// action chosen where the ego's agent chooses.
#pragma once

#include <pybind11/pybind11.h>

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "agents/agent.h"
#include "agents/episode.h"
#include "app/bridge/env_core.h"
#include "eval/evaluate.h"

namespace dt {

class Expert;
class Observer;

namespace py {

struct Sensors {
  std::optional<std::string> rig = std::string("front");
  bool privileged = false;
  std::string expert;  // a planner, or empty
};
// The object's `sensors` attribute, checked; throws InputError naming the agent
// and the valid keys or values.
Sensors sensorsOf(pybind11::handle agent, const std::string& name);

class PythonAgent : public Agent, public EpisodeSink {
 public:
  // The GIL must be held.
  PythonAgent(pybind11::object agent, std::string name, const TownPtr& town, const Route& route,
              Scenario* scenario, const Sensors& sensors, bool needs_act = true);
  ~PythonAgent() override;

  std::string name() const override { return name_; }
  VehicleControl act(const World& world, int vehicle) override;
  EpisodeSink* observer() override { return this; }
  void begin(const World& world, int ego) override;
  void tick(const World& world, int ego, const VehicleControl& applied) override;

 protected:
  [[noreturn]] void fail(const std::string& what) const;
  // What Env would show the object now (the last tick's observation, the
  // expert's labels where asked for, the episode's constants). GIL not held.
  std::vector<Field> observation(const World& world, int vehicle);
  pybind11::object agent_;
  std::string name_;
  TownPtr town_;
  double route_length_m_ = 0;
  std::unique_ptr<Observer> observer_;
  std::unique_ptr<Expert> expert_;
  Fields obs_, constants_;
  uint64_t tick_ = 0;
};

// `python:FILE.py:Class`: the class loaded from the file once per spec and
// instantiated once, reused for every episode. The interpreter must be
// running; the kind holds the GIL only while it calls Python.
AgentKind pythonFileAgents();
// Objects already made in Python, by the names given to them.
AgentKind pythonObjectAgents(std::map<std::string, pybind11::object> agents);
// The same for any agent made from such an object (the GIL held).
using MakeFromObject =
    std::function<std::unique_ptr<Agent>(pybind11::object, const std::string& spec, const TownPtr&,
                                         const Route&, Scenario*, const Sensors&)>;
AgentKind objectKind(std::map<std::string, pybind11::object> objects, std::string usage,
                     const MakeFromObject& make);

}  // namespace py
}  // namespace dt
