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

// gymnasium's vector infos, made here rather than from N dicts: each key of
// Env's info (convert.h, infoDict) as an (N,) array (an object array for
// the infractions and the end reason), beside its mask `_key` of the
// environments that report it (those the batch ran), and the stacked flow.
pyb::dict batchInfos(const VectorCore& v, const std::vector<VectorOp>& ops,
                     const pyb::object& flow) {
  const auto n = static_cast<pyb::ssize_t>(v.size());
  pyb::array_t<bool> ran(n), flowed(n);
  pyb::array_t<double> completion(n), score(n), penalty(n), sim_time(n), length(n);
  pyb::array_t<int64_t> tick(n), max_ticks(n);
  const pyb::module_ np = pyb::module_::import("numpy");
  pyb::array infractions = np.attr("full")(n, pyb::none(), "object");
  pyb::array end = np.attr("full")(n, pyb::none(), "object");
  for (pyb::ssize_t i = 0; i < n; ++i) {
    const dt::py::EnvCore& env = v.env(static_cast<int>(i));
    const dt::py::StepInfo& s = env.info();
    ran.mutable_at(i) = ops[static_cast<size_t>(i)].kind != VectorOp::Skip;
    flowed.mutable_at(i) = ran.at(i) && !s.previous_flow.empty();
    completion.mutable_at(i) = s.route_completion;
    score.mutable_at(i) = s.driving_score;
    penalty.mutable_at(i) = s.infraction_penalty;
    sim_time.mutable_at(i) = s.sim_time;
    length.mutable_at(i) = env.log().route_length_m;
    tick.mutable_at(i) = static_cast<int64_t>(s.tick);
    max_ticks.mutable_at(i) = static_cast<int64_t>(env.maxTicks());
    infractions[pyb::int_(i)] = dt::py::infractionList(s);
    if (!s.end_reason.empty()) end[pyb::int_(i)] = pyb::str(s.end_reason);
  }
  pyb::dict d;
  auto put = [&](const char* key, const pyb::object& value, const pyb::object& mask) {
    d[key] = value;
    d[(std::string("_") + key).c_str()] = mask;
  };
  put("route_completion", completion, ran);
  put("driving_score", score, ran);
  put("infraction_penalty", penalty, ran);
  put("infractions", infractions, ran);
  put("end_reason", end, ran);
  put("tick", tick, ran);
  put("sim_time", sim_time, ran);
  put("max_ticks", max_ticks, ran);
  if (!flow.is_none()) put("previous_bev_flow", flow, flowed);
  put("route_length_m", length, ran);
  return d;
}

// One batch: the ops run, each field that stacks copied by the workers
// straight into a new numpy array of shape (N, ...) (made here, not zeroed),
// a field whose rows vary as a tuple of arrays. Returns (obs, rewards,
// terminations, truncations, infos), the infos as batchInfos makes them.
pyb::tuple runBatch(VectorCore& v, const std::vector<VectorOp>& ops) {
  const auto n = static_cast<pyb::ssize_t>(v.size());
  std::vector<dt::py::StackTarget> into;
  std::vector<pyb::array> arrays;  // one per field that stacks, in v.fields()' order
  for (const dt::FieldSpec& f : v.fields()) {
    if (f.rows_vary) continue;
    std::vector<pyb::ssize_t> shape{n};
    size_t bytes = dt::dtypeSize(f.type);
    for (size_t d : f.shape) {
      shape.push_back(static_cast<pyb::ssize_t>(d));
      bytes *= d;
    }
    pyb::array a(dt::py::dtypeOf(f.type), shape);
    into.push_back({f.name, static_cast<uint8_t*>(a.mutable_data()), bytes});
    arrays.push_back(std::move(a));
  }
  // The previous observation's BEV flow (info["previous_bev_flow"]), stacked
  // as the fields are.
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
  for (const dt::FieldSpec& f : v.fields()) {
    if (!f.rows_vary) {
      pyb::array a = arrays.at(next++);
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
  for (int i = 0; i < v.size(); ++i) {
    const dt::py::StepInfo& s = v.env(i).info();
    rewards.mutable_at(i) = s.reward;
    terms.mutable_at(i) = s.terminated;
    truncs.mutable_at(i) = s.truncated;
  }
  return pyb::make_tuple(obs, rewards, terms, truncs, batchInfos(v, ops, flow));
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
          "returns (obs, rewards, terminations, truncations, infos)")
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
        for (const dt::FieldSpec& f : v.fields())
          out.append(pyb::make_tuple(f.name, dt::py::dtypeOf(f.type),
                                     pyb::tuple(pyb::cast(f.shape)), f.rows_vary));
        return out;
      });
}

}  // namespace dt::py_bindings
