// MILE's config (`train --config PRESET,FILE.yaml`): any YAML file over the
// tiny preset either loads, and then writes back as YAML that loads to the
// same settings, or throws std::invalid_argument naming the key (exit 2).
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "learning/config/mile_config.h"
#include "tests/fuzz/fuzz_support.h"

// The YAML without its comment lines (the first says which presets and files
// it was resolved from, which differ between the two loads).
static std::string settings(const std::string& yaml) {
  std::string out;
  size_t at = 0;
  while (at < yaml.size()) {
    size_t end = yaml.find('\n', at);
    if (end == std::string::npos) end = yaml.size();
    if (yaml[at] != '#') out.append(yaml, at, end - at + 1);
    at = end + 1;
  }
  return out;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = dt::fuzz::writeInput("config.yaml", data, size);
  dt::MileConfig c;
  try {
    c = dt::loadMileConfig("tiny," + path);
  } catch (const std::invalid_argument&) {
    return 0;
  }
  // A run's config.yaml must load back to the same settings.
  const std::string yaml = dt::mileConfigYaml(c);
  const std::string back =
      dt::fuzz::writeInput("back.yaml", reinterpret_cast<const uint8_t*>(yaml.data()), yaml.size());
  const dt::MileConfig d = dt::loadMileConfig("full," + back);
  if (settings(dt::mileConfigYaml(d)) != settings(yaml)) {
    std::fprintf(stderr, "config.yaml does not load back to itself:\n%s\n", yaml.c_str());
    std::abort();
  }
  return 0;
}
