// Data-parallel training over Gloo: two `dreamtown train` processes on
// localhost, each with half of every batch, end with the same weights as one
// process with the whole (doubled) batch; the ranks' RNG and the per-rank
// batch-norm statistics are the only differences, so the 2-rank weights must
// lie much nearer the doubled batch's than a run on half the data does.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "learning/model/mile_model.h"
#include "tests/learning/shell.h"

using namespace dt;
using namespace dt::mile;
namespace fs = std::filesystem;

namespace {

const std::string kBin = DT_BINARY;

using dt::test::sh;

std::vector<Tensor> weights(const std::string& run, const MileConfig& c) {
  torch::serialize::InputArchive root, m;
  root.load_from(run + "/checkpoints/last.pt");
  root.read("model", m);
  MileModel model(c);
  model->load(m);
  std::vector<Tensor> w;
  for (const Tensor& p : model->parameters()) w.push_back(p.detach().clone());
  return w;
}

double distance(const std::vector<Tensor>& a, const std::vector<Tensor>& b) {
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i) sum += (a[i] - b[i]).pow(2).sum().item<double>();
  return std::sqrt(sum);
}

}  // namespace

TEST(DataParallel, TwoRanksMatchOneRankWithTheDoubledBatch) {
  const fs::path dir = fs::temp_directory_path() / ("dt_ddp_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string d = dir.string();
  ASSERT_EQ(
      sh(kBin + " collect --towns Maple --weathers ClearNoon --episodes 1 --max-ticks 130 --out " +
         d + "/data > " + d + "/collect.log 2>&1"),
      0);
  // single_frame: no RSSM, so no noise that the ranks draw differently; no
  // offset term, which is normalised by a rank's own count of instance pixels.
  const std::vector<std::string> sets = {"image.height=40", "image.width=104", "loss.offset=0"};
  std::string common = " train --preset tiny,single_frame --data " + d +
                       "/data --steps 4 --picture-every 0 --log-every 1";
  for (const std::string& s : sets) common += " --set " + s;
  const std::string port = std::to_string(20000 + getpid() % 20000);
  const std::string ranks = "WORLD_SIZE=2 MASTER_ADDR=127.0.0.1 MASTER_PORT=" + port;
  ASSERT_EQ(sh("(RANK=0 " + ranks + " " + kBin + common + " --set batch_size=2 --out " + d +
               "/two > " + d + "/rank0.log 2>&1 & RANK=1 " + ranks + " " + kBin + common +
               " --set batch_size=2 --out " + d + "/two > " + d +
               "/rank1.log 2>&1; r1=$?; wait $!; " + "r0=$?; exit $((r0 | r1)))"),
            0)
      << "see " << d << "/rank0.log";
  ASSERT_EQ(
      sh(kBin + common + " --set batch_size=4 --out " + d + "/one4 > " + d + "/one4.log 2>&1"), 0);
  ASSERT_EQ(
      sh(kBin + common + " --set batch_size=2 --out " + d + "/one2 > " + d + "/one2.log 2>&1"), 0);
  EXPECT_TRUE(fs::exists(dir / "two" / "checkpoints" / "rng.rank1.pt"));

  std::vector<std::string> o = sets;
  const MileConfig c = loadMileConfig("tiny,single_frame", o);
  const auto two = weights(d + "/two", c), one4 = weights(d + "/one4", c),
             one2 = weights(d + "/one2", c);
  const double dp = distance(two, one4), half = distance(one2, one4);
  std::printf("weights: |2 ranks x 2 - 1 rank x 4| = %.4g, |1 rank x 2 - 1 rank x 4| = %.4g\n", dp,
              half);
  EXPECT_LT(dp, 0.25 * half);
  // The logged loss is both ranks' mean: rank 0's log has every step.
  std::ifstream m(d + "/two/metrics.jsonl");
  int lines = 0;
  for (std::string l; std::getline(m, l);) lines += !l.empty();
  EXPECT_EQ(lines, 4);
  fs::remove_all(dir);
}
