// dreamtown._core: the C++ side of the Python package (python/dreamtown/).
// Arrays leave as numpy arrays that own the C++ buffer they were built in (no
// second copy, read-only); the GIL is released while the world ticks and renders.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>

#include "app/registry.h"
#include "python/env_core.h"
#include "world/town_catalog.h"

namespace py = pybind11;
using dt::py::EnvConfig;
using dt::py::EnvCore;
using dt::py::Field;

namespace {

py::dtype dtypeOf(dt::Dtype t) {
  switch (t) {
    case dt::Dtype::U8:
      return py::dtype::of<uint8_t>();
    case dt::Dtype::U16:
      return py::dtype::of<uint16_t>();
    case dt::Dtype::U32:
      return py::dtype::of<uint32_t>();
    case dt::Dtype::I32:
      return py::dtype::of<int32_t>();
    case dt::Dtype::F32:
      return py::dtype::of<float>();
    case dt::Dtype::F64:
      return py::dtype::of<double>();
  }
  throw std::logic_error("unknown dtype");
}

// Hands the field's buffer to numpy: the array keeps it alive.
py::array toArray(Field&& f) {
  auto* bytes = new std::vector<uint8_t>(std::move(f.bytes));
  py::capsule owner(bytes, [](void* p) { delete static_cast<std::vector<uint8_t>*>(p); });
  std::vector<py::ssize_t> shape(f.shape.begin(), f.shape.end());
  py::array a(dtypeOf(f.type), shape, bytes->data(), owner);
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

// "cameras/front/rgb" goes to d["cameras"]["front"]["rgb"].
void insert(py::dict& root, const std::string& name, py::object value) {
  py::dict d = root;
  size_t from = 0;
  for (size_t slash; (slash = name.find('/', from)) != std::string::npos; from = slash + 1) {
    const py::str key(name.substr(from, slash - from));
    if (!d.contains(key)) d[key] = py::dict();
    d = d[key].cast<py::dict>();
  }
  d[py::str(name.substr(from))] = std::move(value);
}

py::dict toDict(std::vector<Field> fields) {
  py::dict out;
  for (Field& f : fields) {
    const std::string name = f.name;
    insert(out, name, toArray(std::move(f)));
  }
  return out;
}

py::dict infoDict(const dt::py::StepInfo& i, uint64_t max_ticks) {
  py::list inf;
  for (const dt::Infraction& x : i.infractions) {
    py::dict d;
    d["type"] = x.type;
    d["t"] = x.t;
    if (!x.with.empty()) d["with"] = x.with;
    inf.append(d);
  }
  py::dict d;
  d["route_completion"] = i.route_completion;
  d["driving_score"] = i.driving_score;
  d["infraction_penalty"] = i.infraction_penalty;
  d["infractions"] = inf;
  d["end_reason"] = i.end_reason.empty() ? py::object(py::none()) : py::str(i.end_reason);
  d["tick"] = i.tick;
  d["sim_time"] = i.sim_time;
  d["max_ticks"] = max_ticks;
  return d;
}

py::object registry(const std::string& what) {
  return py::module_::import("json").attr("loads")(dt::app::registryItems(what).dump());
}

py::tuple observation(EnvCore& env) {
  std::vector<Field> obs = env.observation();
  const dt::py::StepInfo& i = env.info();
  py::dict info = infoDict(i, env.maxTicks());
  if (!i.previous_flow.empty()) {
    Field f{"bev_flow",
            dt::Dtype::F32,
            {dt::kBevSize, dt::kBevSize, 2},
            std::vector<uint8_t>(i.previous_flow.size() * sizeof(float))};
    std::memcpy(f.bytes.data(), i.previous_flow.data(), f.bytes.size());
    info["previous_bev_flow"] = toArray(std::move(f));
  }
  py::dict o = toDict(std::move(obs));
  // The per-episode camera calibration, in every observation as in the file.
  for (Field f : env.constants()) {
    const std::string name = f.name;
    insert(o, name, toArray(std::move(f)));
  }
  return py::make_tuple(o, i.reward, i.terminated, i.truncated, info);
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "dreamtown's C++ core (use the dreamtown package, not this module)";
  m.attr("__version__") = DT_VERSION;
  py::register_exception<dt::InputError>(m, "InputError", PyExc_ValueError);
  m.def("registry", &registry, py::arg("what"),
        "the items of one registry, as `dreamtown list WHAT --json` gives them");
  m.def("registry_names", &dt::app::registryNames);

  py::class_<EnvCore>(m, "EnvCore")
      .def(py::init([](const std::string& town, const std::string& weather,
                       std::optional<std::string> rig, double min_route_m, double max_route_m,
                       int vehicles, int walkers, double jaywalkers, int parked_per_km,
                       double max_seconds, bool privileged, const std::string& expert) {
             EnvConfig c;
             c.town = town;
             c.scene.weather = weather;
             c.rig = std::move(rig);
             c.scene.min_route_m = min_route_m;
             c.scene.max_route_m = max_route_m;
             c.scene.vehicles = vehicles;
             c.scene.walkers = walkers;
             c.scene.jaywalkers = jaywalkers;
             c.scene.parked_per_km = parked_per_km;
             c.max_seconds = max_seconds;
             c.privileged = privileged;
             c.expert = expert;
             py::gil_scoped_release nogil;
             return std::make_unique<EnvCore>(c);
           }),
           py::arg("town"), py::arg("weather"), py::arg("rig"), py::arg("min_route_m"),
           py::arg("max_route_m"), py::arg("vehicles"), py::arg("walkers"), py::arg("jaywalkers"),
           py::arg("parked_per_km"), py::arg("max_seconds"), py::arg("privileged"),
           py::arg("expert"))
      .def(
          "reset",
          [](EnvCore& e, uint64_t route_seed, int repetition) {
            {
              py::gil_scoped_release nogil;
              e.reset(route_seed, repetition);
            }
            return observation(e);
          },
          py::arg("route_seed"), py::arg("repetition") = 0,
          "a new episode; returns (obs, reward, terminated, truncated, info)")
      .def(
          "step",
          [](EnvCore& e, double throttle, double brake, double steer) {
            {
              py::gil_scoped_release nogil;
              dt::VehicleControl c;
              c.throttle = throttle;
              c.brake = brake;
              c.steer = steer;
              e.step(c);
            }
            return observation(e);
          },
          py::arg("throttle"), py::arg("brake"), py::arg("steer"))
      .def(
          "step_action",
          [](EnvCore& e, double acceleration, double steering) {
            {
              py::gil_scoped_release nogil;
              e.step(dt::VehicleControl::fromAction(acceleration, steering));
            }
            return observation(e);
          },
          py::arg("acceleration"), py::arg("steering"),
          "one tick with the dataset's [acceleration, steering] action")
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
      .def_property_readonly("tick_s",
                             [](const EnvCore& e) { return e.scenario().world().config().tick_s; })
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
