// The dataset manifest (every dataset command): any bytes as manifest.json
// either read or throw InputError naming the file and field (exit 2);
// `dataset verify` on it reports, never crashes.
#include <cstdint>
#include <filesystem>
#include <string>

#include "agents/dataset/dataset.h"
#include "tests/fuzz/fuzz_support.h"
#include "world/util/input_error.h"

// The seed manifest's episode beside it, so that verify opens a real file.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  std::filesystem::copy_file(DT_FUZZ_CORPUS "/episode_file/tiny.h5",
                             dt::fuzz::scratch() / "ep000000_Harbor_ClearNoon.h5",
                             std::filesystem::copy_options::overwrite_existing);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = dt::fuzz::writeInput("manifest.json", data, size);
  const std::string dir = dt::fuzz::scratch().string();
  try {
    const dt::Manifest m = dt::readManifest(dir);
    (void)dt::readManifests(dir);
    (void)dt::verifyDataset(dir);
    (void)m.frames;
  } catch (const dt::InputError&) {
  }
  return 0;
}
