// The OpenDRIVE import (`--town FILE.xodr`): any bytes either build a Town or
// throw InputError (exit 2); nothing else may escape, crash, allocate without
// bound or trip a sanitizer.
#include <cstdint>
#include <string>

#include "tests/fuzz/fuzz_support.h"
#include "world/opendrive/opendrive.h"
#include "world/towns/opendrive_import.h"
#include "world/util/input_error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = dt::fuzz::writeInput("map.xodr", data, size);
  try {
    const dt::Town t = dt::odr::buildTown(dt::odr::parseOpenDrive(path));
    (void)t.stats();
  } catch (const dt::InputError&) {
  }
  return 0;
}
