// Shared by learning/'s tests that need a trained checkpoint: a micro dataset
// collected and a micro MILE model (a few thousand parameters) trained on it
// for 3 steps by the dreamtown binary, once per test process, in a temporary
// directory removed at exit.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>

#include "tests/learning/shell.h"

namespace dt::test {

// The micro model's settings (after --preset tiny), as train arguments.
inline const std::string kMicroModel =
    " --preset tiny --set image.height=40 --set image.width=104 --set sequence.length=3"
    " --set batch_size=2 --set encoder.widths=[8,8,16,16] --set encoder.features=8"
    " --set route.widths=[4,4,8,8] --set route.features=4 --set compress.widths=[8,8,16,16]"
    " --set embedding=16 --set rssm.hidden=16 --set rssm.state=8 --set rssm.action_latent=4"
    " --set bev_decoder.widths=[16,16,8,8,8,8,8] --set policy.widths=[16,16,16]"
    " --picture-every 0";

struct MicroDir {
  std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("dt_micro_" + std::to_string(getpid()));
  ~MicroDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
    std::filesystem::remove(path.string() + ".log", ec);
  }
};

// The directory holding data/ (the micro dataset) and run/ (the micro run).
inline const std::filesystem::path& microDir() {
  static MicroDir dir;
  return dir.path;
}

// RUN/checkpoints/last.pt of the micro run; empty when collect or train failed
// (their output is in microDir().log).
inline const std::string& microCheckpoint() {
  static const std::string ck = [] {
    const std::filesystem::path dir = microDir();
    std::filesystem::remove_all(dir);
    const std::string d = dir.string(), bin = DT_BINARY;
    if (sh(bin + " collect --towns Maple --weathers ClearNoon --episodes 1 --max-ticks 30" +
           " --min-usable-s 1 --out " + d + "/data > " + d + ".log 2>&1") != 0 ||
        sh(bin + " train --data " + d + "/data --out " + d + "/run --steps 3" + kMicroModel +
           " >> " + d + ".log 2>&1") != 0)
      return std::string();
    return d + "/run/checkpoints/last.pt";
  }();
  return ck;
}

}  // namespace dt::test
