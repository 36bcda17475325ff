#include "app/bridge/python_agent.h"

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <filesystem>
#include <mutex>

#include "agents/collect/observer.h"
#include "agents/expert.h"
#include "app/bridge/convert.h"
#include "planners/motion.h"
#include "world/util/input_error.h"

namespace pyb = pybind11;

namespace dt::py {

Sensors sensorsOf(pyb::handle agent, const std::string& name) {
  Sensors s;
  if (!pyb::hasattr(agent, "sensors")) return s;
  const pyb::object v = agent.attr("sensors");
  if (v.is_none()) return s;
  if (!pyb::isinstance<pyb::dict>(v))
    throw InputError("agent '" + name + "': `sensors` must be a dict of rig, privileged, expert");
  for (auto kv : pyb::reinterpret_borrow<pyb::dict>(v)) {
    const std::string k = pyb::str(kv.first).cast<std::string>();
    if (k == "rig")
      s.rig = kv.second.is_none() ? std::nullopt : std::optional<std::string>(pyb::str(kv.second));
    else if (k == "privileged")
      s.privileged = kv.second.cast<bool>();
    else if (k == "expert")
      s.expert = kv.second.is_none() ? std::string() : pyb::str(kv.second).cast<std::string>();
    else
      throw InputError("agent '" + name + "': unknown sensors key '" + k +
                       "'; valid: rig, privileged, expert");
  }
  if (s.rig) loadRig(*s.rig);  // throws naming the valid rigs
  if (!s.expert.empty()) {
    const auto& names = motionPlanners();
    if (std::find(names.begin(), names.end(), s.expert) == names.end())
      throw InputError("agent '" + name + "': sensors expert '" + s.expert +
                       "' is not a planner; valid: " + validMotionPlanners());
  }
  return s;
}

PythonAgent::PythonAgent(pyb::object agent, std::string name, const TownPtr& town,
                         const Route& route, Scenario* scenario, const Sensors& sensors,
                         bool needs_act)
    : agent_(std::move(agent)), name_(std::move(name)), town_(town), route_length_m_(route.length) {
  if (needs_act && !pyb::hasattr(agent_, "act"))
    throw InputError("agent '" + name_ + "' has no act(obs) method");
  std::optional<Rig> rig;
  if (sensors.rig) rig = loadRig(*sensors.rig);
  observer_ = std::make_unique<Observer>(town, route, rig, sensors.privileged);
  if (!sensors.expert.empty()) {
    ExpertOptions o;
    if (scenario)
      o = scenario->expertOptions(sensors.expert);
    else
      o.planner = sensors.expert;
    expert_ = std::make_unique<Expert>(*town, route, o);
  }
}

PythonAgent::~PythonAgent() {
  pyb::gil_scoped_acquire gil;
  agent_ = pyb::object();
}

void PythonAgent::fail(const std::string& what) const {
  throw AgentError("agent '" + name_ + "' at tick " + std::to_string(tick_) + ": " + what);
}

void PythonAgent::begin(const World& world, int ego) {
  tick_ = 0;
  constants_ = Fields();
  observer_->constants(constants_);
  obs_ = Fields();
  observer_->observe(world, ego, obs_);
  pyb::gil_scoped_acquire gil;
  if (!pyb::hasattr(agent_, "reset")) return;
  pyb::dict info;
  info["town"] = town_->name();
  info["weather"] = world.config().weather.name;
  info["route_length_m"] = route_length_m_;
  info["tick_s"] = world.config().tick_s;
  try {
    agent_.attr("reset")(info);
  } catch (pyb::error_already_set& e) {
    if (e.matches(PyExc_KeyboardInterrupt)) throw;
    fail(std::string("reset() raised ") + e.what());
  }
}

void PythonAgent::tick(const World& world, int ego, const VehicleControl&) {
  ++tick_;
  obs_ = Fields();
  observer_->observe(world, ego, obs_);
}

std::vector<Field> PythonAgent::observation(const World& world, int vehicle) {
  std::vector<Field> fields = obs_.items;
  if (expert_) {
    Fields labels;
    const VehicleControl c = expert_->act(world, vehicle);
    putAction("expert/action", c, labels);
    putControl("expert/control", c, labels);
    fields.insert(fields.end(), labels.items.begin(), labels.items.end());
  }
  fields.insert(fields.end(), constants_.items.begin(), constants_.items.end());
  return fields;
}

VehicleControl PythonAgent::act(const World& world, int vehicle) {
  std::vector<Field> fields = observation(world, vehicle);
  pyb::gil_scoped_acquire gil;
  pyb::object out;
  try {
    out = agent_.attr("act")(toDict(std::move(fields)));
  } catch (pyb::error_already_set& e) {
    if (e.matches(PyExc_KeyboardInterrupt)) throw;
    fail(std::string("act() raised ") + e.what());
  }
  try {
    return controlFrom(out);
  } catch (const std::invalid_argument& e) {
    fail(std::string("act() returned a bad ") + e.what());
  }
}

namespace {

// "python:FILE.py:Class" -> (FILE.py, Class); throws InputError.
std::pair<std::string, std::string> splitSpec(const std::string& spec) {
  const std::string rest = spec.substr(7);
  const size_t colon = rest.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == rest.size())
    throw InputError("--agent '" + spec + "': give python:FILE.py:Class");
  const std::string file = rest.substr(0, colon), cls = rest.substr(colon + 1);
  if (!std::filesystem::is_regular_file(file))
    throw InputError("--agent '" + spec + "': no file " + file);
  return {file, cls};
}

// The class's one instance, made when first asked for.
pyb::object instanceFor(const std::string& spec) {
  static std::map<std::string, pyb::object>* made = new std::map<std::string, pyb::object>();
  auto it = made->find(spec);
  if (it != made->end()) return it->second;
  const auto [file, cls] = splitSpec(spec);
  pyb::object agent;
  try {
    // The agent's own modules beside it import as they would from there.
    const std::string folder = std::filesystem::absolute(file).parent_path().string();
    pyb::list path = pyb::module_::import("sys").attr("path");
    if (!path.contains(folder)) path.insert(0, folder);
    const pyb::module_ util = pyb::module_::import("importlib.util");
    const std::string mod = "dreamtown_agent_" + std::to_string(made->size());
    pyb::object s = util.attr("spec_from_file_location")(mod, file);
    pyb::object m = util.attr("module_from_spec")(s);
    pyb::module_::import("sys").attr("modules")[pyb::str(mod)] = m;
    s.attr("loader").attr("exec_module")(m);
    if (!pyb::hasattr(m, cls.c_str()))
      throw InputError("--agent '" + spec + "': " + file + " has no class " + cls);
    agent = m.attr(cls.c_str())();
  } catch (pyb::error_already_set& e) {
    throw InputError("--agent '" + spec + "': loading it raised " + e.what());
  }
  (*made)[spec] = agent;
  return agent;
}

}  // namespace

AgentKind pythonFileAgents() {
  AgentKind k;
  k.usage = "python:FILE.py:Class";
  k.matches = [](const std::string& spec) { return spec.rfind("python:", 0) == 0; };
  k.check = [](const std::string& spec) {
    pyb::gil_scoped_acquire gil;
    sensorsOf(instanceFor(spec), spec);
  };
  k.make = [](const std::string& spec, const TownPtr& town, const Route& route,
              Scenario* sc) -> std::unique_ptr<Agent> {
    pyb::gil_scoped_acquire gil;
    pyb::object agent = instanceFor(spec);
    return std::make_unique<PythonAgent>(agent, spec, town, route, sc, sensorsOf(agent, spec));
  };
  return k;
}

AgentKind objectKind(std::map<std::string, pyb::object> objects, std::string usage,
                     const MakeFromObject& make) {
  auto held = std::make_shared<std::map<std::string, pyb::object>>(std::move(objects));
  AgentKind k;
  k.usage = std::move(usage);
  k.matches = [held](const std::string& spec) { return held->count(spec) > 0; };
  k.check = [held](const std::string& spec) {
    pyb::gil_scoped_acquire gil;
    sensorsOf(held->at(spec), spec);
  };
  k.make = [held, make](const std::string& spec, const TownPtr& town, const Route& route,
                        Scenario* sc) -> std::unique_ptr<Agent> {
    pyb::gil_scoped_acquire gil;
    pyb::object o = held->at(spec);
    return make(o, spec, town, route, sc, sensorsOf(o, spec));
  };
  return k;
}

AgentKind pythonObjectAgents(std::map<std::string, pyb::object> agents) {
  return objectKind(std::move(agents), "a Python object with act(obs)",
                    [](pyb::object o, const std::string& spec, const TownPtr& town,
                       const Route& route, Scenario* sc, const Sensors& s) {
                      return std::make_unique<PythonAgent>(o, spec, town, route, sc, s);
                    });
}

}  // namespace dt::py
