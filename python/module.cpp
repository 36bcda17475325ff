// dreamtown._core: the C++ side of the Python package (python/dreamtown/).
// Arrays leave as numpy arrays that own the C++ buffer they were built in (no
// second copy, read-only); the GIL is released while the world ticks and renders.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <map>
#include <memory>
#include <set>

#include "app/bridge/convert.h"
#include "app/bridge/env_core.h"
#include "app/bridge/eval_run.h"
#include "app/bridge/python_agent.h"
#include "app/bridge/python_world_model.h"
#include "app/bridge/registry.h"
#include "eval/imagine.h"
#include "python/sequences_binding.h"
#include "python/vector_binding.h"
#include "world/util/input_error.h"

namespace py = pybind11;
using dt::py::EnvConfig;
using dt::py::EnvCore;
using dt::py::Field;
using dt::py::infoDict;
using dt::py::insertField;
using dt::py::toArray;
using dt::py::toDict;

namespace {

py::object fromJson(const nlohmann::json& j) {
  return py::module_::import("json").attr("loads")(j.dump());
}

py::object registry(const std::string& what) { return fromJson(dt::app::registryItems(what)); }

// dreamtown.evaluate: `agents` maps each name to a spec string (built-in,
// mile:, python:FILE.py:Class) or to an object with act(obs).
py::object evaluate(const py::dict& agents, const std::string& suite, int repetitions,
                    const std::string& out, bool video, bool bev_iou) {
  dt::app::MileAgents mile;
  dt::LearnedAgents kinds = mile.kinds();
  kinds.kinds.push_back(dt::py::pythonFileAgents());
  std::map<std::string, py::object> objects;
  dt::app::EvalRequest r;
  std::vector<std::pair<std::string, std::string>> named;  // (name, spec)
  for (auto kv : agents) {
    const std::string name = py::str(kv.first);
    if (py::isinstance<py::str>(kv.second)) {
      named.emplace_back(name, kv.second.cast<std::string>());
    } else {
      objects[name] = py::reinterpret_borrow<py::object>(kv.second);
      named.emplace_back(name, name);
    }
  }
  kinds.kinds.push_back(dt::py::pythonObjectAgents(objects));
  std::set<std::string> seen;
  for (const auto& [name, spec] : named) {
    if (spec.find(',') != std::string::npos)
      throw dt::InputError("agent '" + name + "': one spec per agent, got '" + spec + "'");
    dt::parseAgentSpecs(spec, kinds);  // throws naming the valid agents
    if (!seen.insert(spec).second)
      throw dt::InputError("agent '" + name + "': '" + spec + "' is given twice");
    r.agents.push_back(spec);
    if (name != spec) r.names[spec] = name;
  }
  if (r.agents.empty()) throw dt::InputError("evaluate: give at least one agent");
  r.suite = suite;
  r.repetitions = repetitions;
  r.out = out;
  r.video = video;
  r.bev_iou = bev_iou;
  nlohmann::json j;
  {
    py::gil_scoped_release nogil;
    j = dt::app::runEval(r, kinds, nullptr);
  }
  return fromJson(j);
}

// dreamtown.evaluate_world_model: `model` scored by `imagine` (eval/imagine.h)
// under `name`; returns `imagine --json`'s figures.
py::object evaluateWorldModel(py::object model, const std::string& name, const std::string& suite,
                              const std::vector<std::string>& branches, int horizon, double every,
                              int repetitions, const std::string& out) {
  dt::LearnedAgents kinds;
  kinds.kinds.push_back(dt::py::pythonWorldModels({{name, model}}));
  dt::ImagineRequest r;
  r.suite = suite;
  r.agents = {name};
  r.branches = branches;
  r.horizon = horizon;
  r.every_s = every;
  r.repetitions = repetitions;
  r.out = out;
  nlohmann::json j;
  {
    py::gil_scoped_release nogil;
    j = dt::runImagine(r, kinds);
  }
  return fromJson(j);
}

// Car k's (obs, reward, terminated, truncated, info).
py::tuple observation(EnvCore& env, int k = 0) {
  std::vector<Field> obs = env.observation(k);
  const dt::py::StepInfo& i = env.info(k);
  py::dict info = infoDict(env, k);
  py::dict o = toDict(std::move(obs));
  // The per-episode camera calibration, in every observation as in the file.
  for (Field f : env.constants()) {
    const std::string name = f.name;
    insertField(o, name, toArray(std::move(f)));
  }
  return py::make_tuple(o, i.reward, i.terminated, i.truncated, info);
}

// Every car's, as a list (MultiAgentEnv keys them by agent id).
py::list observations(EnvCore& env) {
  py::list out;
  for (int k = 0; k < env.agents(); ++k) out.append(observation(env, k));
  return out;
}

// EnvCore: the C++ half of Env and MultiAgentEnv (python/dreamtown/env.py, multi.py).
void addEnv(py::module_& m) {
  py::class_<EnvCore>(m, "EnvCore")
      .def(py::init([](const py::dict& config, int agents) {
             EnvConfig c = dt::py::envConfigFrom(config);
             c.agents = agents;
             py::gil_scoped_release nogil;
             return std::make_unique<EnvCore>(c);
           }),
           py::arg("config"), py::arg("agents") = 1)
      .def(
          "reset",
          [](EnvCore& e, uint64_t route_seed, int repetition) {
            {
              py::gil_scoped_release nogil;
              e.reset(route_seed, repetition);
            }
            return observations(e);
          },
          py::arg("route_seed"), py::arg("repetition") = 0,
          "a new episode; returns (obs, reward, terminated, truncated, info)")
      .def(
          "act",
          [](EnvCore& e, py::handle action) {
            const dt::VehicleControl c = dt::py::controlFrom(action);
            {
              py::gil_scoped_release nogil;
              e.step(c);
            }
            return observation(e);
          },
          py::arg("action"), "one tick with an [acceleration, steering] array or a control dict")
      .def(
          "act_all",
          [](EnvCore& e, const py::list& actions) {
            if (static_cast<int>(actions.size()) != e.agents())
              throw std::invalid_argument("one action per car expected");
            std::vector<dt::VehicleControl> c;
            for (size_t k = 0; k < actions.size(); ++k)
              c.push_back(actions[k].is_none() ? dt::VehicleControl{0, 1, 0}
                                               : dt::py::controlFrom(actions[k]));
            {
              py::gil_scoped_release nogil;
              e.step(c);
            }
            return observations(e);
          },
          py::arg("actions"), "one tick with every car's action (None: a finished car)")
      .def(
          "save_state",
          [](const EnvCore& e) {
            std::string s;
            {
              py::gil_scoped_release nogil;
              s = e.saveState();
            }
            return py::bytes(s);
          },
          "the whole environment as sealed bytes (docs/world.md, Forks)")
      .def(
          "load_state",
          [](EnvCore& e, const py::bytes& state) {
            std::string s = state;
            py::gil_scoped_release nogil;
            e.loadState(s);
          },
          py::arg("state"), "put the environment in a saved state; ValueError if it does not fit")
      .def(
          "fork",
          [](const EnvCore& e) {
            py::gil_scoped_release nogil;
            return e.fork();
          },
          "a new, independent EnvCore in this one's state")
      .def_property_readonly(
          "observation_fields",
          [](const EnvCore& e) {
            py::list out;
            for (const dt::FieldSpec& f : e.observationFields())
              out.append(py::make_tuple(f.name, dt::py::dtypeOf(f.type),
                                        py::tuple(py::cast(f.shape)), f.rows_vary));
            return out;
          })
      .def("observations", &observations)
      .def("car_done", &EnvCore::carDone)
      .def_property_readonly("agents", &EnvCore::agents)
      .def(
          "drive_expert",
          [](EnvCore& e, uint64_t steps) {
            py::gil_scoped_release nogil;
            e.driveExpert(steps);
          },
          py::arg("steps"),
          "the benchmark's C++ loop: `steps` ticks on the expert's control, observed")
      .def("video_frame",
           [](const EnvCore& e) -> py::object {
             const Field* f = e.videoFrame();
             if (!f) return py::none();
             return toArray(Field(*f));
           })
      .def_property_readonly("running", &EnvCore::running)
      .def_property_readonly("done", &EnvCore::done)
      .def_property_readonly("max_ticks", &EnvCore::maxTicks)
      .def_property_readonly("tick_s", &EnvCore::tickSeconds)
      .def_property_readonly("route_length_m",
                             [](const EnvCore& e) { return e.log().route_length_m; })
      .def_property_readonly("cameras", [](const EnvCore& e) {
        std::vector<py::tuple> out;
        if (e.config().rig)
          for (const dt::CameraSpec& c : dt::loadRig(*e.config().rig).cameras)
            out.push_back(py::make_tuple(c.name, c.height, c.width, c.outputs));
        return out;
      });
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "dreamtown's C++ core (use the dreamtown package, not this module)";
  m.attr("__version__") = DT_VERSION;
  py::register_exception<dt::InputError>(m, "InputError", PyExc_ValueError);
  m.def("registry", &registry, py::arg("what"),
        "the items of one registry, as `dreamtown list WHAT --json` gives them");
  m.def("registry_names", &dt::app::registryNames);
  dt::py_bindings::addSequences(m);
  m.def("evaluate_world_model", &evaluateWorldModel, py::arg("model"), py::arg("name"),
        py::arg("suite"), py::arg("branches"), py::arg("horizon"), py::arg("every"),
        py::arg("repetitions"), py::arg("out"));
  m.def("evaluate", &evaluate, py::arg("agents"), py::arg("suite"), py::arg("repetitions"),
        py::arg("out"), py::arg("video"), py::arg("bev_iou"),
        "runs `dreamtown eval` on these agents; returns its summary JSON");

  addEnv(m);
  dt::py_bindings::addVector(m);
}
