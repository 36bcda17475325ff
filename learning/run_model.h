// A `dreamtown train` run's model loaded from RUN/checkpoints/*.pt with its
// resolved config.yaml and dataset.json (the rig it learnt from), in eval
// mode. For MilePolicy and the offline evaluations. Internal (torch).
#pragma once

#include <string>

#include "learning/model/mile_model.h"

namespace dt::mile {

struct RunModel {
  MileConfig cfg;
  MileModel model{nullptr};
  std::string rig;
  double data_hz = 10;
  std::vector<int> renderer_versions;  // the looks its training images had (version.h)
};

// Throws InputError naming the file that is missing or does not fit.
RunModel loadRunModel(const std::string& checkpoint);

}  // namespace dt::mile
