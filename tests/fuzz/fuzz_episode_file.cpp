// The episode file reader (training, `dataset verify`): any bytes as an
// episode .h5 either read or throw InputError naming the file (exit 2); no
// crash, no sanitizer report, no HDF5 error stack.
#include <cstdint>
#include <string>

#include "agents/dataset/dataset.h"
#include "tests/fuzz/fuzz_support.h"
#include "world/episode_file.h"
#include "world/util/input_error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = dt::fuzz::writeInput("ep.h5", data, size);
  try {
    dt::EpisodeReader r(path);
    for (const std::string& name : r.datasets()) {
      const auto shape = r.shape(name);
      (void)r.dtype(name);
      (void)r.read(name);
      if (!shape.empty() && shape[0] > 0) {
        (void)r.frame(name, 0);
        (void)r.frames(name, 0, shape[0]);
      }
    }
    for (const char* a : {"town", "weather", "rig", "planner"}) (void)r.stringAttribute(a);
    for (const char* a : {"schema_version", "hz", "seed"}) (void)r.numberAttribute(a);
  } catch (const dt::InputError&) {
  }
  // What `dataset verify` does with it (an entry that cannot match: the
  // checks run to the end and report, never throw).
  dt::ManifestEpisode m;
  m.file = "ep.h5";
  (void)dt::checkEpisode(path, m);
  return 0;
}
