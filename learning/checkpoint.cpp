#include "learning/checkpoint.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>
#include <mutex>
#include <vector>

#include "learning/run_model.h"
#include "world/util/input_error.h"

namespace dt::mile {

namespace fs = std::filesystem;

namespace {

Tensor rngState() {
  at::Generator gen = at::detail::getDefaultCPUGenerator();
  std::lock_guard<std::mutex> lock(gen.mutex());
  return gen.get_state();
}

void setRngState(const Tensor& t) {
  at::Generator gen = at::detail::getDefaultCPUGenerator();
  std::lock_guard<std::mutex> lock(gen.mutex());
  gen.set_state(t);
}

std::string rankRngPath(const std::string& ckpt, int rank) {
  return (fs::path(ckpt).parent_path() / ("rng.rank" + std::to_string(rank) + ".pt")).string();
}

std::string shapeText(const Tensor& t) {
  std::string s;
  for (int64_t d : t.sizes()) s += (s.empty() ? "" : "x") + std::to_string(d);
  return s;
}

// What the policy reads beside [h_t, s_t], in the order of its input.
std::vector<std::string> policyReads(const MileConfig& c) {
  std::vector<std::string> r;
  if (c.readsEmbedding()) r.push_back("x_t");
  if (c.readsLifted()) r.push_back("lifted");
  return r;
}

}  // namespace

void saveRankRng(const std::string& ckpt, int rank) {
  torch::serialize::OutputArchive a;
  a.write("rng", rngState());
  const std::string path = rankRngPath(ckpt, rank), partial = path + ".partial";
  fs::create_directories(fs::path(path).parent_path());
  a.save_to(partial);
  fs::rename(partial, path);
}

void loadRankRng(const std::string& ckpt, int rank) {
  torch::serialize::InputArchive a;
  const std::string path = rankRngPath(ckpt, rank);
  try {
    a.load_from(path);
  } catch (const std::exception& e) {
    throw InputError(
        path + ": rank " + std::to_string(rank) +
        "'s RNG state is missing or unreadable: resume with the run's number of ranks");
  }
  Tensor t;
  a.read("rng", t);
  setRngState(t);
}

void saveCheckpoint(const std::string& path, MileModel& model, torch::optim::AdamW& opt,
                    const Checkpoint& c) {
  torch::serialize::OutputArchive root, m, o;
  model->save(m);
  opt.save(o);
  root.write("model", m);
  root.write("optimiser", o);
  root.write("step", torch::tensor(c.step, torch::kInt64));
  root.write("total_steps", torch::tensor(c.total, torch::kInt64));
  root.write("sampler_epoch", torch::tensor(static_cast<int64_t>(c.sampler.epoch), torch::kInt64));
  root.write("sampler_cursor",
             torch::tensor(static_cast<int64_t>(c.sampler.cursor), torch::kInt64));
  root.write("rng", rngState());
  fs::create_directories(fs::path(path).parent_path());
  const std::string partial = path + ".partial";
  root.save_to(partial);
  fs::rename(partial, path);
}

Checkpoint loadCheckpoint(const std::string& path, MileModel& model, torch::optim::AdamW& opt) {
  torch::serialize::InputArchive root, m, o;
  try {
    root.load_from(path);
  } catch (const std::exception& e) {
    throw InputError(path + ": not a readable checkpoint (" + std::string(e.what()).substr(0, 200) +
                     ")");
  }
  root.read("model", m);
  root.read("optimiser", o);
  model->load(m);
  opt.load(o);
  auto number = [&](const char* key) {
    Tensor t;  // a fresh tensor each time: read() fills the one it is given
    root.read(key, t);
    return t.item<int64_t>();
  };
  Checkpoint c;
  c.step = number("step");
  c.total = number("total_steps");
  c.sampler.epoch = static_cast<uint64_t>(number("sampler_epoch"));
  c.sampler.cursor = static_cast<uint64_t>(number("sampler_cursor"));
  Tensor t;
  root.read("rng", t);
  setRngState(t);
  return c;
}

void initFrom(const std::string& checkpoint, const MileConfig& cfg, MileModel& model) {
  if (!fs::is_regular_file(checkpoint))
    throw InputError("--init " + checkpoint + ": no such checkpoint (RUN/checkpoints/last.pt)");
  const RunModel src = loadRunModel(checkpoint);
  const std::vector<std::string> reads = policyReads(cfg), src_reads = policyReads(src.cfg);
  const bool grows = reads.size() > src_reads.size() &&
                     std::equal(src_reads.begin(), src_reads.end(), reads.begin());
  torch::NoGradGuard no_grad;
  const auto copy = [&](const torch::OrderedDict<std::string, Tensor>& to,
                        const torch::OrderedDict<std::string, Tensor>& from, const char* what) {
    for (const auto& item : to) {
      const Tensor* f = from.find(item.key());
      if (!f)
        throw InputError("--init " + checkpoint + ": has no " + what + " " + item.key() +
                         ": a model of another structure (its config.yaml)");
      Tensor dst = item.value();
      if (grows && item.key() == "policy.net.0.weight" && f->dim() == 2 &&
          f->size(0) == dst.size(0) && f->size(1) == src.cfg.policyInputSize() &&
          dst.size(1) == cfg.policyInputSize()) {
        dst.zero_();
        dst.slice(1, 0, f->size(1)).copy_(*f);
        spdlog::info(
            "--init: the policy's first layer takes {} input columns from {}, {} new ones "
            "start at zero",
            f->size(1), checkpoint, dst.size(1) - f->size(1));
        continue;
      }
      if (!f->sizes().equals(item.value().sizes()))
        throw InputError("--init " + checkpoint + ": " + what + " " + item.key() + " is " +
                         shapeText(*f) + ", this config's is " + shapeText(item.value()) +
                         ": a model of other sizes (its config.yaml)");
      dst.copy_(*f);
    }
    if (from.size() != to.size())
      throw InputError("--init " + checkpoint + ": " + std::to_string(from.size()) + " " + what +
                       "s, this config has " + std::to_string(to.size()));
  };
  copy(model->named_parameters(), src.model->named_parameters(), "parameter");
  copy(model->named_buffers(), src.model->named_buffers(), "buffer");
  model->train();
}

}  // namespace dt::mile
