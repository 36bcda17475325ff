#include "app/bridge/convert.h"

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <cmath>
#include <stdexcept>

namespace pyb = pybind11;

namespace dt::py {

namespace {

double finite(pyb::handle v, const char* what) {
  double x;
  try {
    x = pyb::cast<double>(v);
  } catch (const pyb::cast_error&) {
    throw std::invalid_argument(std::string(what) +
                                " is not a number: " + pyb::str(pyb::repr(v)).cast<std::string>());
  }
  if (!std::isfinite(x))
    throw std::invalid_argument(std::string(what) + " is not finite (" + std::to_string(x) + ")");
  return x;
}

}  // namespace

pyb::dtype dtypeOf(Dtype t) {
  switch (t) {
    case Dtype::U8:
      return pyb::dtype::of<uint8_t>();
    case Dtype::U16:
      return pyb::dtype::of<uint16_t>();
    case Dtype::U32:
      return pyb::dtype::of<uint32_t>();
    case Dtype::I32:
      return pyb::dtype::of<int32_t>();
    case Dtype::F32:
      return pyb::dtype::of<float>();
    case Dtype::F64:
      return pyb::dtype::of<double>();
  }
  throw std::logic_error("unknown dtype");
}

pyb::array toArray(Field&& f) {
  auto* bytes = new std::vector<uint8_t>(std::move(f.bytes));
  pyb::capsule owner(bytes, [](void* p) { delete static_cast<std::vector<uint8_t>*>(p); });
  std::vector<pyb::ssize_t> shape(f.shape.begin(), f.shape.end());
  pyb::array a(dtypeOf(f.type), shape, bytes->data(), owner);
  pyb::detail::array_proxy(a.ptr())->flags &= ~pyb::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

void insertField(pyb::dict& root, const std::string& name, pyb::object value) {
  pyb::dict d = root;
  size_t from = 0;
  for (size_t slash; (slash = name.find('/', from)) != std::string::npos; from = slash + 1) {
    const pyb::str key(name.substr(from, slash - from));
    if (!d.contains(key)) d[key] = pyb::dict();
    d = d[key].cast<pyb::dict>();
  }
  d[pyb::str(name.substr(from))] = std::move(value);
}

pyb::dict toDict(std::vector<Field> fields) {
  pyb::dict out;
  for (Field& f : fields) {
    const std::string name = f.name;
    insertField(out, name, toArray(std::move(f)));
  }
  return out;
}

EnvConfig envConfigFrom(const pyb::dict& d) {
  EnvConfig c;
  c.town = d["town"].cast<std::string>();
  c.scene.weather = d["weather"].cast<std::string>();
  c.rig = d["rig"].cast<std::optional<std::string>>();
  c.scene.min_route_m = d["min_route_m"].cast<double>();
  c.scene.max_route_m = d["max_route_m"].cast<double>();
  c.scene.vehicles = d["vehicles"].cast<int>();
  c.scene.walkers = d["walkers"].cast<int>();
  c.scene.jaywalkers = d["jaywalkers"].cast<double>();
  c.scene.parked_per_km = d["parked_per_km"].cast<int>();
  c.max_seconds = d["max_seconds"].cast<double>();
  c.privileged = d["privileged"].cast<bool>();
  c.expert = d["expert"].cast<std::string>();
  return c;
}

pyb::list infractionList(const StepInfo& i) {
  pyb::list inf;
  for (const Infraction& x : i.infractions) {
    pyb::dict d;
    d["type"] = x.type;
    d["t"] = x.t;
    if (!x.with.empty()) d["with"] = x.with;
    inf.append(d);
  }
  return inf;
}

pyb::dict infoDict(const EnvCore& env, int car) {
  const StepInfo& i = env.info(car);
  pyb::dict d;
  d["route_completion"] = i.route_completion;
  d["driving_score"] = i.driving_score;
  d["infraction_penalty"] = i.infraction_penalty;
  d["infractions"] = infractionList(i);
  d["end_reason"] = i.end_reason.empty() ? pyb::object(pyb::none()) : pyb::str(i.end_reason);
  d["tick"] = i.tick;
  d["sim_time"] = i.sim_time;
  d["max_ticks"] = env.maxTicks();
  if (!i.previous_flow.empty()) {
    const auto* p = reinterpret_cast<const uint8_t*>(i.previous_flow.data());
    const size_t b = static_cast<size_t>(kBevSize);
    d["previous_bev_flow"] = toArray(
        {"bev_flow", Dtype::F32, {b, b, 2}, {p, p + i.previous_flow.size() * sizeof(float)}});
  }
  d["route_length_m"] = env.log(car).route_length_m;
  return d;
}

VehicleControl controlFrom(pyb::handle action) {
  if (pyb::isinstance<pyb::dict>(action)) {
    const pyb::dict d = pyb::reinterpret_borrow<pyb::dict>(action);
    VehicleControl c;
    for (auto kv : d) {
      const std::string k = pyb::str(kv.first).cast<std::string>();
      if (k == "throttle")
        c.throttle = finite(kv.second, "action['throttle']");
      else if (k == "brake")
        c.brake = finite(kv.second, "action['brake']");
      else if (k == "steer")
        c.steer = finite(kv.second, "action['steer']");
      else
        throw std::invalid_argument("action: unknown key '" + k +
                                    "'; valid: throttle, brake, steer");
    }
    return c;
  }
  pyb::array a;
  try {
    a = pyb::array::ensure(action);
  } catch (const pyb::error_already_set&) {
  }
  if (!a || a.ndim() != 1 || a.shape(0) != 2) {
    std::string shape = "not an array";
    if (a) {
      shape = "shape (";
      for (pyb::ssize_t i = 0; i < a.ndim(); ++i)
        shape += (i ? ", " : "") + std::to_string(a.shape(i));
      shape += a.ndim() == 1 ? ",)" : ")";
    }
    throw std::invalid_argument(
        "action: expected [acceleration, steering] (shape (2,)) or a dict of throttle, brake, "
        "steer; got " +
        shape);
  }
  const pyb::list l = a.attr("tolist")();
  return VehicleControl::fromAction(finite(l[0], "action[0] (acceleration)"),
                                    finite(l[1], "action[1] (steering)"));
}

}  // namespace dt::py
