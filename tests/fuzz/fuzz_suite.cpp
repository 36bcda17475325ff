// The suite file parser (`eval --suite FILE`): any bytes either load as a
// suite or throw InputError (exit 2); nothing else may escape, crash or
// trip a sanitizer.
#include <cstdint>
#include <string>

#include "eval/suites.h"
#include "tests/fuzz/fuzz_support.h"
#include "world/util/input_error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = dt::fuzz::writeInput("suite.yaml", data, size);
  try {
    const dt::Suite s = dt::loadSuite(path);
    // What a grid over the file and its listing read from every entry.
    for (const auto& e : s.entries) (void)e.town.size();
    (void)dt::gridSuite(s, "regular");
  } catch (const dt::InputError&) {
  }
  return 0;
}
