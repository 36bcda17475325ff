// The state reader (Env.load_state, DrivenScenario::loadState): any bytes as
// a saved state either load or throw StateError naming what does not fit; no
// crash, no sanitizer report, and a refused state changes nothing. The first
// byte picks the way in: even, the bytes are the sealed state as a file holds
// it (the envelope's checks); odd, the rest is sealed here first, so that the
// fuzzer reaches the payload's reader past the checksum.
//
// The seed corpus (corpus/state/) is written by this fuzzer itself:
//   DT_FUZZ_WRITE_SEEDS=tests/fuzz/corpus/state build-sanitize/tests/fuzz/fuzz_state
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <string>

#include "agents/driven_scenario.h"
#include "world/towns/town_catalog.h"
#include "world/util/state_io.h"

namespace {

dt::ScenarioSpec smallScene() {
  dt::ScenarioSpec spec;
  spec.route_seed = 2;
  spec.min_route_m = 150;
  spec.max_route_m = 400;
  spec.vehicles = 3;
  spec.walkers = 3;
  return spec;
}

struct Fixture {
  dt::TownPtr town = dt::makeTown("Harbor");
  std::unique_ptr<dt::DrivenScenario> scene;
  std::string good;  // its state: what every refused input must leave
  Fixture() {
    scene = std::make_unique<dt::DrivenScenario>(town, smallScene(), true);
    for (int i = 0; i < 30; ++i) scene->step();
    good = scene->saveState();
  }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

// The payload of a sealed state (its envelope stripped), for the odd way in.
std::string payloadOf(const std::string& sealed) {
  return dt::openState("driven scenario", sealed, "seed");
}

void writeSeed(const std::string& dir, const std::string& name, char way,
               const std::string& bytes) {
  std::ofstream(dir + "/" + name, std::ios::binary) << way << bytes;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  Fixture& f = fixture();
  if (const char* dir = std::getenv("DT_FUZZ_WRITE_SEEDS")) {
    writeSeed(dir, "sealed", '\0', f.good);
    writeSeed(dir, "payload", '\1', payloadOf(f.good));
    std::printf("fuzz_state: seeds written to %s\n", dir);
    std::exit(0);
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  Fixture& f = fixture();
  std::string bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  if (data[0] % 2 == 1) bytes = dt::sealState("driven scenario", bytes);
  try {
    f.scene->loadState(bytes);
  } catch (const dt::StateError&) {
    if (f.scene->saveState() != f.good) {
      std::fprintf(stderr, "fuzz_state: a refused state changed the scene\n");
      std::abort();
    }
    return 0;
  }
  f.scene->loadState(f.good);  // it loaded: back to the fixture's state
  return 0;
}
