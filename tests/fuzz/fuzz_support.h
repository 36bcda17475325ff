// Shared by the libFuzzer targets: each input is written to a file in a
// private temporary folder, because the code under test (suites, configs,
// datasets) is given paths, as the command line gives them.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace dt::fuzz {

// A folder of this process, made once and removed at exit.
inline const std::filesystem::path& scratch() {
  static const std::filesystem::path dir = [] {
    std::string pattern = (std::filesystem::temp_directory_path() / "dt_fuzz_XXXXXX").string();
    if (!mkdtemp(pattern.data())) {
      std::perror("dt_fuzz: mkdtemp");
      std::abort();
    }
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(scratch(), ec);
    });
    return std::filesystem::path(pattern);
  }();
  return dir;
}

// Writes the input to scratch()/name and returns its path.
inline std::string writeInput(const std::string& name, const uint8_t* data, size_t size) {
  const std::filesystem::path p = scratch() / name;
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  out.close();
  if (!out) {
    std::perror("dt_fuzz: cannot write the input");
    std::abort();
  }
  return p.string();
}

}  // namespace dt::fuzz
