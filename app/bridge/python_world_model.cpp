#include "app/bridge/python_world_model.h"

#include <pybind11/numpy.h>

#include <cmath>
#include <memory>

#include "agents/expert.h"
#include "agents/world_model.h"
#include "app/bridge/convert.h"
#include "world/bev.h"
#include "world/util/input_error.h"

namespace pyb = pybind11;

namespace dt::py {

namespace {

class PythonWorldModel : public PythonAgent, public WorldModel {
 public:
  PythonWorldModel(pyb::object model, const std::string& name, const TownPtr& town,
                   const Route& route, Scenario* scenario, const Sensors& sensors)
      : PythonAgent(model, name, town, route, scenario, sensors, false) {
    for (const char* m : {"observe", "imagine"})
      if (!pyb::hasattr(agent_, m))
        throw InputError("world model '" + name + "' has no " + m + "() method");
    drives_ = pyb::hasattr(agent_, "act");
    instances_ =
        pyb::hasattr(agent_, "imagined_instances") && !agent_.attr("imagined_instances").is_none();
    plans_ = pyb::hasattr(agent_, "plan") && !agent_.attr("plan").is_none();
    if (pyb::hasattr(agent_, "hz") && !agent_.attr("hz").is_none()) {
      hz_ = agent_.attr("hz").cast<double>();
      if (!(hz_ > 0 && hz_ <= 100))
        throw InputError("world model '" + name + "': hz must be in (0, 100], not " +
                         std::to_string(hz_));
    }
    if (!drives_) {
      ExpertOptions o = scenario ? scenario->expertOptions() : ExpertOptions{};
      driver_ = std::make_unique<Expert>(*town, route, o);
    }
  }

  WorldModel* worldModel() override { return this; }
  double modelHz() const override { return hz_ > 0 ? hz_ : 1.0 / tick_s_; }
  int bevSize() const override { return kBevSize; }
  bool stepped() const override { return stepped_; }
  bool plans() const override { return plans_; }

  VehicleControl act(const World& world, int vehicle) override {
    tick_s_ = world.config().tick_s;
    const int stride = ticksPerModelStep(tick_s_, modelHz());
    stepped_ = ticks_++ % static_cast<uint64_t>(stride) == 0;
    if (!stepped_) return held_;
    std::vector<Field> fields = observation(world, vehicle);
    {
      pyb::gil_scoped_acquire gil;
      call("observe", [&] { agent_.attr("observe")(toDict(std::move(fields))); });
    }
    if (drives_) {
      held_ = PythonAgent::act(world, vehicle);
    } else {
      held_ = driver_->act(world, vehicle);
    }
    return held_;
  }

  std::vector<ClassMap> imagine(const std::vector<ModelAction>& actions) override {
    pyb::gil_scoped_acquire gil;
    pyb::array_t<float> a({static_cast<pyb::ssize_t>(actions.size()), pyb::ssize_t{2}});
    auto m = a.mutable_unchecked<2>();
    for (size_t t = 0; t < actions.size(); ++t) {
      m(static_cast<pyb::ssize_t>(t), 0) = static_cast<float>(actions[t].acceleration);
      m(static_cast<pyb::ssize_t>(t), 1) = static_cast<float>(actions[t].steering);
    }
    pyb::object out;
    call("imagine", [&] { out = agent_.attr("imagine")(a); });
    std::vector<ClassMap> maps = classMaps(out, actions.size());
    last_instances_.clear();
    if (instances_) {
      pyb::object inst;
      call("imagined_instances", [&] { inst = agent_.attr("imagined_instances")(); });
      last_instances_ = instances(inst, actions.size());
    }
    return maps;
  }
  std::vector<Instances> imaginedInstances() const override { return last_instances_; }

  std::vector<ModelAction> plan(int steps) override {
    pyb::gil_scoped_acquire gil;
    pyb::object out;
    call("plan", [&] { out = agent_.attr("plan")(steps); });
    const pyb::array_t<double, pyb::array::c_style | pyb::array::forcecast> p =
        pyb::array_t<double, pyb::array::c_style | pyb::array::forcecast>::ensure(out);
    if (!p || p.ndim() != 2 || p.shape(0) != steps || p.shape(1) != 2)
      fail("plan(" + std::to_string(steps) + ") must return a (" + std::to_string(steps) +
           ", 2) array of (acceleration, steering)");
    std::vector<ModelAction> v;
    const auto r = p.unchecked<2>();
    for (pyb::ssize_t t = 0; t < steps; ++t) {
      if (!std::isfinite(r(t, 0)) || !std::isfinite(r(t, 1))) fail("plan() returned NaN");
      v.push_back({std::clamp(r(t, 0), -1.0, 1.0), std::clamp(r(t, 1), -1.0, 1.0)});
    }
    return v;
  }

 private:
  template <class F>
  void call(const char* what, F&& f) {
    try {
      f();
    } catch (pyb::error_already_set& e) {
      if (e.matches(PyExc_KeyboardInterrupt)) throw;
      fail(std::string(what) + "() raised " + e.what());
    }
  }

  // (T, 192, 192) uint8 bits or (T, 8, 192, 192) probabilities -> class maps.
  std::vector<ClassMap> classMaps(const pyb::object& out, size_t T) {
    const pyb::array arr = pyb::array::ensure(out);
    const auto S = static_cast<pyb::ssize_t>(kBevSize);
    const std::string want = "(" + std::to_string(T) + ", 192, 192) uint8 bits or (" +
                             std::to_string(T) + ", 8, 192, 192) probabilities";
    if (!arr) fail("imagine() must return an array: " + want);
    std::vector<ClassMap> maps(T, ClassMap(static_cast<size_t>(S * S), 0));
    if (arr.ndim() == 3 && arr.shape(0) == static_cast<pyb::ssize_t>(T) && arr.shape(1) == S &&
        arr.shape(2) == S && arr.dtype().is(pyb::dtype::of<uint8_t>())) {
      const auto bits =
          pyb::array_t<uint8_t, pyb::array::c_style | pyb::array::forcecast>::ensure(arr);
      const uint8_t* p = bits.data();
      for (size_t t = 0; t < T; ++t)
        for (size_t i = 0; i < static_cast<size_t>(S * S); ++i) {
          const uint8_t b = p[t * static_cast<size_t>(S * S) + i];
          int top = 0;
          for (int k = kBevClasses - 1; k > 0; --k)
            if ((b >> k) & 1) {
              top = k;
              break;
            }
          maps[t][i] = static_cast<uint8_t>(top);
        }
      return maps;
    }
    if (arr.ndim() == 4 && arr.shape(0) == static_cast<pyb::ssize_t>(T) &&
        arr.shape(1) == kBevClasses && arr.shape(2) == S && arr.shape(3) == S &&
        arr.dtype().kind() == 'f') {
      const auto pr = pyb::array_t<float, pyb::array::c_style | pyb::array::forcecast>::ensure(arr);
      const float* p = pr.data();
      const size_t plane = static_cast<size_t>(S * S);
      for (size_t t = 0; t < T; ++t)
        for (size_t i = 0; i < plane; ++i) {
          int top = 0;
          for (int k = kBevClasses - 1; k > 0; --k) {
            const float v = p[(t * kBevClasses + static_cast<size_t>(k)) * plane + i];
            if (!std::isfinite(v)) fail("imagine() returned NaN");
            if (v > 0.5f) {
              top = k;
              break;
            }
          }
          maps[t][i] = static_cast<uint8_t>(top);
        }
      return maps;
    }
    std::string shape;
    for (pyb::ssize_t d = 0; d < arr.ndim(); ++d)
      shape += (d ? ", " : "") + std::to_string(arr.shape(d));
    fail("imagine() returned an array of shape (" + shape + ") and dtype " +
         pyb::str(arr.dtype()).cast<std::string>() + "; give " + want);
  }

  // imagined_instances() -> (centre (T, 192, 192), offset (T, 2, 192, 192)) floats.
  std::vector<Instances> instances(const pyb::object& out, size_t T) {
    const auto S = static_cast<pyb::ssize_t>(kBevSize), t = static_cast<pyb::ssize_t>(T);
    const std::string want = "a (centre, offset) pair of float arrays of shapes (" +
                             std::to_string(T) + ", 192, 192) and (" + std::to_string(T) +
                             ", 2, 192, 192)";
    if (!pyb::isinstance<pyb::tuple>(out) || pyb::len(out) != 2)
      fail("imagined_instances() must return " + want);
    using F = pyb::array_t<float, pyb::array::c_style | pyb::array::forcecast>;
    const pyb::tuple pair = out.cast<pyb::tuple>();
    const F centre = F::ensure(pair[0]), offset = F::ensure(pair[1]);
    if (!centre || !offset || centre.ndim() != 3 || centre.shape(0) != t || centre.shape(1) != S ||
        centre.shape(2) != S || offset.ndim() != 4 || offset.shape(0) != t ||
        offset.shape(1) != 2 || offset.shape(2) != S || offset.shape(3) != S)
      fail("imagined_instances() must return " + want);
    const size_t plane = static_cast<size_t>(S * S);
    std::vector<Instances> v(T);
    for (size_t k = 0; k < T; ++k) {
      v[k].centre.assign(centre.data() + k * plane, centre.data() + (k + 1) * plane);
      v[k].offset.assign(offset.data() + 2 * k * plane, offset.data() + 2 * (k + 1) * plane);
      for (float x : v[k].centre)
        if (!std::isfinite(x)) fail("imagined_instances() returned NaN");
      for (float x : v[k].offset)
        if (!std::isfinite(x)) fail("imagined_instances() returned NaN");
    }
    return v;
  }

  bool drives_ = false, plans_ = false, stepped_ = false, instances_ = false;
  std::vector<Instances> last_instances_;
  double hz_ = 0, tick_s_ = 0.1;
  uint64_t ticks_ = 0;
  VehicleControl held_;
  std::unique_ptr<Expert> driver_;
};

}  // namespace

AgentKind pythonWorldModels(std::map<std::string, pyb::object> models) {
  return objectKind(std::move(models),
                    "a Python world model with observe(obs) and imagine(actions)",
                    [](pyb::object o, const std::string& spec, const TownPtr& town,
                       const Route& route, Scenario* sc, const Sensors& s) {
                      return std::make_unique<PythonWorldModel>(o, spec, town, route, sc, s);
                    });
}

}  // namespace dt::py
