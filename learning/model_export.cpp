#include "learning/model_export.h"

#include <filesystem>

#include "learning/run_model.h"
#include "world/util/input_error.h"

namespace dt {

ExportResult exportModel(const std::string& checkpoint, const std::string& out_dir) {
  namespace fs = std::filesystem;
  if (!fs::is_regular_file(checkpoint))
    throw InputError("--checkpoint " + checkpoint + ": no such file (RUN/checkpoints/last.pt)");
  const fs::path run = fs::path(checkpoint).parent_path().parent_path(), out(out_dir);
  if (fs::exists(out) && fs::equivalent(run, out))
    throw InputError("--out " + out_dir + ": is the run itself; give another directory");
  const mile::RunModel m = mile::loadRunModel(checkpoint);  // the run's config, data and weights
  ExportResult r;
  {
    torch::serialize::InputArchive src;
    src.load_from(checkpoint);
    torch::Tensor t;
    if (src.try_read("step", t)) r.step = t.item<int64_t>();
  }
  fs::create_directories(out / "checkpoints");
  for (const char* f : {"config.yaml", "dataset.json"}) {
    const fs::path to = out / f, partial = to.string() + ".partial";
    fs::copy_file(run / f, partial, fs::copy_options::overwrite_existing);
    fs::rename(partial, to);
  }
  torch::serialize::OutputArchive root, w;
  m.model->save(w);
  root.write("model", w);
  root.write("step", torch::tensor(r.step, torch::kInt64));
  r.checkpoint = (out / "checkpoints" / "last.pt").string();
  root.save_to(r.checkpoint + ".partial");
  fs::rename(r.checkpoint + ".partial", r.checkpoint);
  r.bytes = static_cast<uint64_t>(fs::file_size(r.checkpoint));
  return r;
}

}  // namespace dt
