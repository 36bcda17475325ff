// dreamtown.VectorEnv's C++ side: N EnvCores run as one batch with the GIL
// released for the whole of it, their observations stacked in C++.
#include "python/vector_binding.h"

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <memory>
#include <optional>

#include "app/bridge/convert.h"
#include "app/bridge/vector_core.h"
#include "world/util/input_error.h"

namespace pyb = pybind11;

namespace dt::py_bindings {

namespace {

using dt::py::VectorCore;
using dt::py::VectorOp;

// ("reset", route_seed, repetition), ("step", action) or None (left as is).
VectorOp opFrom(pyb::handle h, size_t i) {
  VectorOp op;
  if (h.is_none()) return op;
  const pyb::tuple t = pyb::reinterpret_borrow<pyb::tuple>(h);
  const std::string kind = t[0].cast<std::string>();
  if (kind == "reset") {
    op.kind = VectorOp::Reset;
    op.route_seed = t[1].cast<uint64_t>();
    op.repetition = t[2].cast<int>();
  } else if (kind == "step") {
    op.kind = VectorOp::Step;
    try {
      op.control = dt::py::controlFrom(t[1]);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("actions[" + std::to_string(i) + "]: " + e.what());
    }
  } else {
    throw std::logic_error("VectorCore.run: unknown op '" + kind + "'");
  }
  return op;
}

// One batch: the ops run, each field that stacks copied by the workers
// straight into a new numpy array of shape (N, ...) (made here, not zeroed),
// a field whose rows vary as a tuple of arrays. Returns (obs, rewards,
// terminations, truncations, infos, previous_bev_flow): the infos one dict
// per environment, the flow (N, B, B, 2) or None (not privileged).
pyb::tuple runBatch(VectorCore& v, const std::vector<VectorOp>& ops) {
  const auto n = static_cast<pyb::ssize_t>(v.size());
  std::vector<dt::py::StackTarget> into;
  std::vector<std::pair<std::string, pyb::array>> arrays;  // stackedFields()' order
  for (const dt::FieldSpec& f : v.stackedFields()) {
    std::vector<pyb::ssize_t> shape{n};
    size_t bytes = dt::dtypeSize(f.type);
    for (size_t d : f.shape) {
      shape.push_back(static_cast<pyb::ssize_t>(d));
      bytes *= d;
    }
    pyb::array a(dt::py::dtypeOf(f.type), shape);
    into.push_back({f.name, static_cast<uint8_t*>(a.mutable_data()), bytes});
    arrays.emplace_back(f.name, std::move(a));
  }
  // The previous observation's BEV flow, stacked as the fields are.
  const auto b = static_cast<pyb::ssize_t>(dt::kBevSize);
  pyb::object flow = pyb::none();
  if (v.env(0).config().privileged) {
    pyb::array f(pyb::dtype::of<float>(), std::vector<pyb::ssize_t>{n, b, b, 2});
    into.push_back({dt::py::kPreviousFlow, static_cast<uint8_t*>(f.mutable_data()),
                    static_cast<size_t>(b * b * 2) * sizeof(float)});
    flow = f;
  }
  {
    pyb::gil_scoped_release nogil;
    v.run(ops, into);
  }
  // In the observation space's order, as Env's.
  pyb::dict obs;
  size_t next = 0;
  for (const dt::FieldSpec& f : v.env(0).observationFields()) {
    if (!f.rows_vary) {
      pyb::array a = arrays.at(next++).second;
      pyb::detail::array_proxy(a.ptr())->flags &= ~pyb::detail::npy_api::NPY_ARRAY_WRITEABLE_;
      dt::py::insertField(obs, f.name, a);
      continue;
    }
    pyb::tuple t(static_cast<size_t>(n));
    for (int i = 0; i < v.size(); ++i)
      for (const dt::py::Field& x : v.env(i).observation())
        if (x.name == f.name) t[static_cast<size_t>(i)] = dt::py::toArray(dt::py::Field(x));
    dt::py::insertField(obs, f.name, t);
  }
  pyb::array_t<double> rewards(n);
  pyb::array_t<bool> terms(n), truncs(n);
  pyb::list infos;
  for (int i = 0; i < v.size(); ++i) {
    const dt::py::StepInfo& s = v.env(i).info();
    rewards.mutable_at(i) = s.reward;
    terms.mutable_at(i) = s.terminated;
    truncs.mutable_at(i) = s.truncated;
    infos.append(dt::py::infoDict(v.env(i), 0, false));
  }
  return pyb::make_tuple(obs, rewards, terms, truncs, infos, flow);
}

}  // namespace

void addVector(pyb::module_& m) {
  pyb::class_<VectorCore>(m, "VectorCore")
      .def(pyb::init([](const pyb::dict& config, int num_envs, int threads) {
             const dt::py::EnvConfig c = dt::py::envConfigFrom(config);
             pyb::gil_scoped_release nogil;
             return std::make_unique<VectorCore>(c, num_envs, threads);
           }),
           pyb::arg("config"), pyb::arg("num_envs"), pyb::arg("threads"))
      .def(
          "run",
          [](VectorCore& v, const pyb::list& ops) {
            if (static_cast<int>(ops.size()) != v.size())
              throw std::invalid_argument("VectorCore.run: one op per environment expected");
            std::vector<VectorOp> o;
            for (size_t i = 0; i < ops.size(); ++i) o.push_back(opFrom(ops[i], i));
            return runBatch(v, o);
          },
          pyb::arg("ops"),
          "one batch: per environment ('reset', seed, repetition), ('step', action) or None; "
          "returns (obs, rewards, terminations, truncations, infos, previous_bev_flow)")
      .def("video_frames",
           [](const VectorCore& v) {
             pyb::list out;
             for (int i = 0; i < v.size(); ++i) {
               const dt::py::Field* f = v.env(i).videoFrame();
               out.append(f ? pyb::object(dt::py::toArray(dt::py::Field(*f)))
                            : pyb::object(pyb::none()));
             }
             return pyb::tuple(out);
           })
      .def("done", [](const VectorCore& v, int i) { return v.env(i).done(); })
      .def_property_readonly("num_envs", &VectorCore::size)
      .def_property_readonly("workers", &VectorCore::workers)
      .def_property_readonly("tick_s", [](const VectorCore& v) { return v.env(0).tickSeconds(); })
      .def_property_readonly("observation_fields", [](const VectorCore& v) {
        pyb::list out;
        for (const dt::FieldSpec& f : v.env(0).observationFields())
          out.append(pyb::make_tuple(f.name, dt::py::dtypeOf(f.type),
                                     pyb::tuple(pyb::cast(f.shape)), f.rows_vary));
        return out;
      });
}

}  // namespace dt::py_bindings
