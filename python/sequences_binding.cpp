// dreamtown.data's C++ side: the trainer's SequenceLoader (learning/
// sequences.h) handing its batches to numpy without copying them.
#include "python/sequences_binding.h"

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <memory>

#include "app/bridge/convert.h"
#include "learning/config/mile_config.h"
#include "learning/data/sequences.h"
#include "learning/trainer.h"
#include "world/util/input_error.h"

namespace pyb = pybind11;

namespace dt::py_bindings {

namespace {

// The vector handed to numpy, which frees it with the array.
template <typename T>
pyb::array own(std::vector<T>&& v, std::vector<pyb::ssize_t> shape) {
  auto* p = new std::vector<T>(std::move(v));
  pyb::capsule owner(p, [](void* q) { delete static_cast<std::vector<T>*>(q); });
  return pyb::array_t<T>(shape, p->data(), owner);
}

pyb::dict toPython(SequenceBatch&& b) {
  pyb::dict out;
  const pyb::ssize_t B = b.B, T = b.T, N = b.N, H = b.H, W = b.W, G = b.bev, R = b.route;
  for (auto& [name, f] : b.fields) {
    std::vector<size_t> shape{static_cast<size_t>(B), static_cast<size_t>(T)};
    shape.insert(shape.end(), f.frame.begin(), f.frame.end());
    dt::py::insertField(out, name,
                        dt::py::toArray(dt::py::Field{name, f.type, shape, std::move(f.bytes)}));
  }
  std::vector<int64_t> windows;
  for (const Window& w : b.windows) windows.insert(windows.end(), {w.episode, w.start});
  out["windows"] = own(std::move(windows), {B, 2});
  if (b.model_arrays) {
    pyb::dict m;
    m["image"] = own(std::move(b.image), {B, T, N, 3, H, W});
    m["intrinsics"] = own(std::move(b.intrinsics), {B, N, 3, 3});
    m["extrinsics"] = own(std::move(b.extrinsics), {B, N, 4, 4});
    m["route_map"] = own(std::move(b.route_map), {B, T, 1, R, R});
    m["speed"] = own(std::move(b.speed), {B, T, 1});
    m["action"] = own(std::move(b.action), {B, T, 2});
    m["applied_action"] = own(std::move(b.applied), {B, T, 2});
    m["bev_bits"] = own(std::move(b.bev_bits), {B, T, G, G});
    m["centre"] = own(std::move(b.centre), {B, T, 1, G, G});
    m["offset"] = own(std::move(b.offset), {B, T, 2, G, G});
    if (!b.depth.empty()) m["depth"] = own(std::move(b.depth), {B, T, N, H, W});
    if (!b.semantic.empty()) m["semantic"] = own(std::move(b.semantic), {B, T, N, H, W});
    out["model"] = m;
  }
  return out;
}

}  // namespace

void addSequences(pyb::module_& m) {
  m.def(
      "sequence_spec",
      [](const std::string& preset, const std::vector<std::string>& overrides) {
        MileConfig cfg;
        try {
          cfg = loadMileConfig(preset, overrides);
        } catch (const std::invalid_argument& e) {
          throw InputError(e.what());
        }
        const SequenceSpec s = sequenceSpec(cfg);
        pyb::dict d;
        d["sequence_length"] = s.length;
        d["frequency_hz"] = s.frequency_hz;
        d["image_size"] = pyb::make_tuple(s.height, s.width);
        d["standstill_keep"] = s.standstill_keep;
        d["standstill_speed"] = s.standstill_speed;
        d["depth"] = s.depth;
        d["semantic"] = s.semantic;
        d["batch_size"] = cfg.batch_size;
        d["seed"] = cfg.seed;
        return d;
      },
      pyb::arg("preset"), pyb::arg("overrides"),
      "the sequence settings `dreamtown train --preset PRESET --set ...` reads with");

  pyb::class_<SequenceLoader>(m, "SequenceLoader")
      .def(pyb::init([](const std::string& dirs, int length, double frequency_hz, int batch_size,
                        uint64_t seed, const std::vector<std::string>& fields, bool model_arrays,
                        int height, int width, double standstill_keep, double standstill_speed,
                        bool depth, bool semantic, int workers, int prefetch) {
             SequenceSpec s;
             s.length = length;
             s.frequency_hz = frequency_hz;
             s.fields = fields;
             s.model_arrays = model_arrays;
             s.height = height;
             s.width = width;
             s.standstill_keep = standstill_keep;
             s.standstill_speed = standstill_speed;
             s.depth = depth;
             s.semantic = semantic;
             pyb::gil_scoped_release nogil;
             try {
               return std::make_unique<SequenceLoader>(dirs, s, batch_size, seed, workers,
                                                       prefetch);
             } catch (const std::invalid_argument& e) {
               throw InputError(dirs + ": " + e.what());
             }
           }),
           pyb::arg("dirs"), pyb::arg("sequence_length"), pyb::arg("frequency_hz"),
           pyb::arg("batch_size"), pyb::arg("seed"), pyb::arg("fields"), pyb::arg("model_arrays"),
           pyb::arg("height"), pyb::arg("width"), pyb::arg("standstill_keep"),
           pyb::arg("standstill_speed"), pyb::arg("depth"), pyb::arg("semantic"),
           pyb::arg("workers"), pyb::arg("prefetch"))
      .def("next",
           [](SequenceLoader& l) {
             SequenceBatch b;
             {
               pyb::gil_scoped_release nogil;
               b = l.next();
             }
             return toPython(std::move(b));
           })
      .def_property_readonly("windows", &SequenceLoader::windows)
      .def_property_readonly("stride", [](const SequenceLoader& l) { return l.sampler().stride(); })
      .def_property_readonly("episodes",
                             [](const SequenceLoader& l) {
                               std::vector<std::string> files;
                               for (const auto& e : l.manifest().episodes) files.push_back(e.file);
                               return files;
                             })
      .def_property_readonly("state", [](const SequenceLoader& l) {
        return pyb::make_tuple(l.state().epoch, l.state().cursor);
      });
}

}  // namespace dt::py_bindings
