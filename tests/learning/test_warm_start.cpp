// `train --init`: a new run starts from another run's weights (fine-tuning,
// DAgger rounds), and a checkpoint of other sizes is refused by name.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "learning/run_model.h"
#include "tests/learning/micro_run.h"

using namespace dt;
namespace fs = std::filesystem;
using dt::test::kMicroModel;
using dt::test::microCheckpoint;
using dt::test::microDir;
using dt::test::sh;

namespace {

// The largest difference between two models' parameters of the same names.
double largestDifference(const mile::MileModel& a, const mile::MileModel& b) {
  double worst = 0;
  const auto pb = b->named_parameters();
  for (const auto& item : a->named_parameters()) {
    const torch::Tensor* other = pb.find(item.key());
    EXPECT_NE(other, nullptr) << item.key();
    if (other) worst = std::max(worst, (item.value() - *other).abs().max().item<double>());
  }
  return worst;
}

std::string train(const std::string& out, const std::string& args) {
  const std::string d = microDir().string();
  return std::string(DT_BINARY) + " train --data " + d + "/data --out " + d + "/" + out +
         " --steps 1" + kMicroModel + " " + args + " > " + d + "/" + out + ".log 2>&1";
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

}  // namespace

TEST(WarmStart, InitStartsFromTheOtherRunsWeights) {
  const std::string ck = microCheckpoint();
  ASSERT_FALSE(ck.empty()) << "collect or train failed";
  // One step at lr 1e-9 moves no weight measurably; another seed draws other
  // initial weights, so a run that ignored --init would differ by far more.
  ASSERT_EQ(sh(train("warm", "--init " + ck + " --set optimiser.lr=1e-9 --set seed=5")), 0)
      << slurp(microDir() / "warm.log");
  ASSERT_EQ(sh(train("cold", "--set optimiser.lr=1e-9 --set seed=5")), 0);
  const mile::RunModel src = mile::loadRunModel(ck),
                       warm =
                           mile::loadRunModel((microDir() / "warm/checkpoints/last.pt").string()),
                       cold =
                           mile::loadRunModel((microDir() / "cold/checkpoints/last.pt").string());
  EXPECT_LT(largestDifference(src.model, warm.model), 1e-6);
  EXPECT_GT(largestDifference(src.model, cold.model), 1e-2);
  // The run records what it started from; the metrics start at step 1.
  const auto ds = nlohmann::json::parse(slurp(microDir() / "warm/dataset.json"));
  EXPECT_EQ(ds.at("init").get<std::string>(), fs::absolute(ck).lexically_normal().string());
  EXPECT_EQ(nlohmann::json::parse(slurp(microDir() / "warm/metrics.jsonl")).at("step"), 1);
}

TEST(WarmStart, InitRefusesACheckpointOfOtherSizesOrNone) {
  const std::string ck = microCheckpoint();
  ASSERT_FALSE(ck.empty()) << "collect or train failed";
  EXPECT_EQ(sh(train("wide", "--init " + ck + " --set rssm.hidden=24")), 2);
  const std::string wide = slurp(microDir() / "wide.log");
  EXPECT_NE(wide.find("this config's is"), std::string::npos) << wide;
  EXPECT_NE(wide.find("rssm"), std::string::npos) << wide;
  EXPECT_FALSE(fs::exists(microDir() / "wide/checkpoints/last.pt"));
  EXPECT_EQ(sh(train("none", "--init " + microDir().string() + "/nothing.pt")), 2);
  EXPECT_NE(slurp(microDir() / "none.log").find("no such checkpoint"), std::string::npos);
  EXPECT_EQ(sh(train("both", "--init " + ck + " --resume")), 2);
}

// A run whose policy reads more beside [h_t, s_t] (policy.reads_lifted added)
// starts from another run's weights with the new inputs' columns at zero, so
// from the other's actions; the other way round is refused.
TEST(WarmStart, InitGrowsThePolicysInputForANewRead) {
  ASSERT_FALSE(microCheckpoint().empty()) << "collect or train failed";
  const std::string lifted = " --set loss.lifted=0.1";
  ASSERT_EQ(sh(train("lifted", lifted + " --set seed=3")), 0) << slurp(microDir() / "lifted.log");
  const std::string src_ck = (microDir() / "lifted/checkpoints/last.pt").string();
  ASSERT_EQ(sh(train("grown", "--init " + src_ck + lifted +
                                  " --set policy.reads_lifted=true --set optimiser.lr=1e-9")),
            0)
      << slurp(microDir() / "grown.log");
  const mile::RunModel src = mile::loadRunModel(src_ck),
                       grown =
                           mile::loadRunModel((microDir() / "grown/checkpoints/last.pt").string());
  ASSERT_TRUE(grown.cfg.readsLifted());
  const auto sp = src.model->named_parameters(), gp = grown.model->named_parameters();
  for (const auto& item : sp) {
    const torch::Tensor* g = gp.find(item.key());
    ASSERT_NE(g, nullptr) << item.key();
    if (item.key() == "policy.net.0.weight") {
      const int64_t n = item.value().size(1);
      ASSERT_EQ(g->size(1), n + 120);
      EXPECT_LT((g->slice(1, 0, n) - item.value()).abs().max().item<double>(), 1e-6);
      EXPECT_LT(g->slice(1, n).abs().max().item<double>(), 1e-6);
    } else {
      EXPECT_LT((*g - item.value()).abs().max().item<double>(), 1e-6) << item.key();
    }
  }
  EXPECT_EQ(
      sh(train("shrunk", "--init " + (microDir() / "grown/checkpoints/last.pt").string() + lifted)),
      2);
  EXPECT_NE(slurp(microDir() / "shrunk.log").find("policy.net.0.weight"), std::string::npos);
}

// `export-model`: the weights alone beside the run's config and dataset
// description, loading as the same model, smaller than the training
// checkpoint (no optimiser state); the run itself as --out is refused.
TEST(ExportModel, WritesTheWeightsAloneInTheLayoutMileLoads) {
  const std::string ck = microCheckpoint();
  ASSERT_FALSE(ck.empty()) << "collect or train failed";
  const fs::path out = microDir() / "shipped";
  const std::string bin = DT_BINARY;
  ASSERT_EQ(sh(bin + " export-model --checkpoint " + ck + " --out " + out.string() + " > " +
               (microDir() / "export.log").string() + " 2>&1"),
            0)
      << slurp(microDir() / "export.log");
  const fs::path exported = out / "checkpoints" / "last.pt";
  ASSERT_TRUE(fs::is_regular_file(exported));
  EXPECT_FALSE(fs::exists(exported.string() + ".partial"));
  const fs::path run = fs::path(ck).parent_path().parent_path();
  EXPECT_EQ(slurp(out / "config.yaml"), slurp(run / "config.yaml"));
  EXPECT_EQ(slurp(out / "dataset.json"), slurp(run / "dataset.json"));
  EXPECT_LT(fs::file_size(exported), fs::file_size(ck) * 2 / 3);
  const mile::RunModel a = mile::loadRunModel(ck), b = mile::loadRunModel(exported.string());
  EXPECT_EQ(largestDifference(a.model, b.model), 0.0);
  EXPECT_EQ(a.rig, b.rig);
  EXPECT_NE(slurp(microDir() / "export.log").find("step 3"), std::string::npos)
      << slurp(microDir() / "export.log");
  EXPECT_EQ(
      sh(bin + " export-model --checkpoint " + ck + " --out " + run.string() + " > /dev/null 2>&1"),
      2);
}
