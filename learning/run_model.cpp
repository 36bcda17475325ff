#include "learning/run_model.h"

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "world/util/input_error.h"

namespace dt::mile {

namespace fs = std::filesystem;

RunModel loadRunModel(const std::string& checkpoint) {
  const fs::path run = fs::path(checkpoint).parent_path().parent_path();
  RunModel r;
  try {
    r.cfg = loadMileConfig((run / "config.yaml").string(), {});
  } catch (const std::invalid_argument& e) {
    throw InputError((run / "config.yaml").string() + ": " + e.what());
  }
  try {
    std::ifstream f(run / "dataset.json");
    const nlohmann::json ds = nlohmann::json::parse(f);
    r.rig = ds.at("rig").get<std::string>();
    r.data_hz = ds.at("hz").get<double>();
    // Runs trained before datasets recorded their look learnt renderer 1's images.
    r.renderer_versions = ds.value("renderer_versions", std::vector<int>{1});
  } catch (const std::exception& e) {
    throw InputError((run / "dataset.json").string() + ": " + e.what());
  }
  r.model = MileModel(r.cfg);
  torch::serialize::InputArchive root, m;
  try {
    root.load_from(checkpoint);
    root.read("model", m);
    r.model->load(m);
  } catch (const c10::Error& e) {
    throw InputError(checkpoint + ": not a checkpoint of this run's model (" +
                     std::string(e.what_without_backtrace()).substr(0, 200) + ")");
  }
  r.model->eval();
  return r;
}

}  // namespace dt::mile
