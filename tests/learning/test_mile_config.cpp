// MILE's config: presets, files, overrides and the errors on bad ones.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "learning/config/mile_config.h"

using namespace dt;

namespace {

std::string errorOf(const std::string& spec, const std::vector<std::string>& overrides = {}) {
  try {
    loadMileConfig(spec, overrides);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

std::string tempFile(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("dt_mile_" + std::to_string(::getpid()) + "_" + name);
  std::ofstream(path) << text;
  return path.string();
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

}  // namespace

TEST(MileConfig, CompiledInTextIsTheSourceFile) {
  std::ifstream in(DT_MILE_YAML_PATH);
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(mileConfigText(), ss.str());
}

TEST(MileConfig, FullIsTheThesis) {
  const MileConfig c = loadMileConfig("full");
  EXPECT_EQ(c.image.height, 320);
  EXPECT_EQ(c.image.width, 832);
  EXPECT_EQ(c.sequence.length, 12);
  EXPECT_DOUBLE_EQ(c.sequence.frequency_hz, 5.0);
  EXPECT_EQ(c.batch_size, 64);
  EXPECT_EQ(c.encoder.features, 64);
  EXPECT_EQ(c.encoder.widths, (std::vector<int>{64, 128, 256, 512}));
  EXPECT_EQ(c.depth.bins, 37);
  EXPECT_DOUBLE_EQ(c.depth.min, 1.0);
  EXPECT_DOUBLE_EQ(c.depth.max, 38.0);
  EXPECT_EQ(c.bev.size, 192);
  EXPECT_DOUBLE_EQ(c.bev.resolution, 0.2);
  EXPECT_DOUBLE_EQ(c.bev.ego_row, 160);
  EXPECT_DOUBLE_EQ(c.bev.ego_col, 96);
  EXPECT_EQ(c.bev.featureSize(), 48);
  EXPECT_EQ(c.route.features, 16);
  EXPECT_EQ(c.speed.features, 16);
  EXPECT_EQ(c.embedding, 512);
  EXPECT_EQ(c.rssm.hidden, 1024);
  EXPECT_EQ(c.rssm.state, 512);
  EXPECT_EQ(c.rssm.action_latent, 64);
  EXPECT_DOUBLE_EQ(c.rssm.observation_dropout, 0.25);
  EXPECT_EQ(c.bev_decoder.constant_size, 3);
  EXPECT_EQ(c.bev_decoder.widths.front(), 512);
  EXPECT_EQ(c.bev_decoder.outputSize(), 192);
  EXPECT_DOUBLE_EQ(c.loss.action, 1.0);
  EXPECT_DOUBLE_EQ(c.loss.segmentation, 0.1);
  EXPECT_DOUBLE_EQ(c.loss.top_k, 0.25);
  EXPECT_EQ(c.loss.class_weights, (std::vector<double>{1, 1, 1, 2, 3, 1, 1, 1}));
  EXPECT_DOUBLE_EQ(c.loss.instance, 0.1);
  EXPECT_DOUBLE_EQ(c.loss.centre, 200.0);
  EXPECT_DOUBLE_EQ(c.loss.offset, 0.1);
  EXPECT_DOUBLE_EQ(c.loss.kl, 1e-3);
  EXPECT_DOUBLE_EQ(c.loss.kl_balancing, 0.75);
  EXPECT_DOUBLE_EQ(c.loss.image, 0.0);
  EXPECT_DOUBLE_EQ(c.optimiser.lr, 1e-4);
  EXPECT_DOUBLE_EQ(c.optimiser.weight_decay, 0.01);
  EXPECT_DOUBLE_EQ(c.optimiser.beta1, 0.9);
  EXPECT_DOUBLE_EQ(c.optimiser.beta2, 0.999);
  EXPECT_DOUBLE_EQ(c.optimiser.eps, 1e-8);
  EXPECT_DOUBLE_EQ(c.optimiser.pct_start, 0.2);
  EXPECT_FALSE(c.ablation.single_frame || c.ablation.no_3d || c.ablation.no_kl ||
               c.ablation.no_segmentation);
  EXPECT_TRUE(c.hasRssm() && c.hasBevDecoder() && !c.hasImageDecoder());
  EXPECT_EQ(c.applied, (std::vector<std::string>{"full"}));
}

TEST(MileConfig, TinyKeepsTheStructureAndShrinks) {
  const MileConfig full = loadMileConfig("full"), tiny = loadMileConfig("tiny");
  EXPECT_LT(tiny.image.height * tiny.image.width, full.image.height * full.image.width);
  EXPECT_LT(tiny.rssm.hidden, full.rssm.hidden);
  EXPECT_EQ(tiny.encoder.widths.size(), 4u);
  EXPECT_EQ(tiny.depth.bins, full.depth.bins);
  EXPECT_EQ(tiny.bev.size, 192);
  // The policy's first layer reads [h, s] at full width, as in the thesis.
  EXPECT_EQ(tiny.policy.widths.front(), tiny.rssm.hidden + tiny.rssm.state);
  EXPECT_EQ(full.policy.widths.front(), full.rssm.hidden + full.rssm.state);
  const auto names = milePresetNames();
  for (const char* n :
       {"full", "tiny", "single_frame", "no_3d", "no_kl", "no_segmentation", "reads_embedding"})
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
  // reads_embedding widens only the policy's input, by x_t.
  const MileConfig x = loadMileConfig("tiny,reads_embedding");
  EXPECT_FALSE(tiny.readsEmbedding());
  EXPECT_TRUE(x.readsEmbedding());
  EXPECT_EQ(x.policyInputSize(), tiny.policyInputSize() + tiny.embedding);
  EXPECT_EQ(x.stateSize(), tiny.stateSize());
  // With single_frame the policy reads x_t already: nothing is added.
  EXPECT_EQ(loadMileConfig("tiny,single_frame,reads_embedding").policyInputSize(), tiny.embedding);
}

TEST(MileConfig, PresetsCombineAndOverridesApplyLast) {
  const MileConfig c = loadMileConfig(
      "tiny, no_3d", {"encoder.features=32", "encoder.widths=[8, 16, 32, 64]",
                      "ablation.no_kl=true", "loss.class_weights=[1,1,1,1,1,1,1,5]"});
  EXPECT_EQ(c.image.height, loadMileConfig("tiny").image.height);
  EXPECT_TRUE(c.ablation.no_3d);
  EXPECT_TRUE(c.ablation.no_kl);
  EXPECT_EQ(c.encoder.features, 32);
  EXPECT_EQ(c.encoder.widths, (std::vector<int>{8, 16, 32, 64}));
  EXPECT_DOUBLE_EQ(c.loss.class_weights[7], 5);
  EXPECT_EQ(c.applied, (std::vector<std::string>{"tiny", "no_3d"}));
  const MileConfig s = loadMileConfig("tiny,single_frame");
  EXPECT_TRUE(s.ablation.single_frame);
  EXPECT_EQ(s.sequence.length, 1);
  EXPECT_FALSE(s.hasRssm());
  EXPECT_EQ(s.stateSize(), s.embedding);
}

TEST(MileConfig, FileWithNestedAndDottedKeys) {
  const std::string f = tempFile("run.yaml",
                                 "rssm:\n  hidden: 96\nembedding: 48\n"
                                 "optimiser.lr: 3.0e-4\nablation: {no_segmentation: true}\n");
  const MileConfig c = loadMileConfig("tiny," + f);
  EXPECT_EQ(c.rssm.hidden, 96);
  EXPECT_EQ(c.embedding, 48);
  EXPECT_DOUBLE_EQ(c.optimiser.lr, 3e-4);
  EXPECT_TRUE(c.ablation.no_segmentation);
  EXPECT_EQ(c.image.width, loadMileConfig("tiny").image.width);
  std::filesystem::remove(f);
}

// Found by fuzz_mile_config: a key that is a list escaped as yaml-cpp's
// bad-conversion error (exit 1) instead of naming the file and line.
TEST(MileConfig, AKeyThatIsNotANameIsNamedWithItsLine) {
  const std::string f =
      tempFile("listkey.yaml", "embedding: 64\ncompress: {widths: 16, [32, 64]: 1}\n");
  const std::string e = errorOf("tiny," + f);
  EXPECT_TRUE(contains(e, f + ", line 2") && contains(e, "under 'compress' is not a name")) << e;
  std::filesystem::remove(f);
}

TEST(MileConfig, ResolvedYamlReadsBackTheSame) {
  const MileConfig c = loadMileConfig("tiny,no_kl", {"optimiser.lr=0.000123", "depth.min=0.5"});
  const std::string yaml = mileConfigYaml(c);
  EXPECT_TRUE(contains(yaml, "lr: 0.000123")) << yaml;
  const std::string f = tempFile("resolved.yaml", yaml);
  const MileConfig back = loadMileConfig(f);
  // Same settings; only the record of what was applied differs.
  const auto body = [](const std::string& y) { return y.substr(y.find('\n')); };
  EXPECT_EQ(body(mileConfigYaml(back)), body(yaml));
  std::filesystem::remove(f);
}

TEST(MileConfig, ErrorsNameTheKeyAndWhatIsValid) {
  std::string e = errorOf("tiny", {"encoder.feature=32"});
  EXPECT_TRUE(contains(e, "'encoder.feature'")) << e;
  EXPECT_TRUE(contains(e, "encoder.widths, encoder.features")) << e;

  e = errorOf("tiny", {"encoder.features=abc"});
  EXPECT_TRUE(contains(e, "'encoder.features'")) << e;
  EXPECT_TRUE(contains(e, "a positive integer")) << e;

  e = errorOf("tiny", {"encoder.widths=[8, 16, 32]"});
  EXPECT_TRUE(contains(e, "'encoder.widths'") && contains(e, "4 positive integers")) << e;

  e = errorOf("tiny", {"ablation.no_3d=maybe"});
  EXPECT_TRUE(contains(e, "'ablation.no_3d'") && contains(e, "true or false")) << e;

  e = errorOf("tiny", {"precision=fp16"});
  EXPECT_TRUE(contains(e, "'precision'") && contains(e, "fp32 or bf16")) << e;
  EXPECT_EQ(loadMileConfig("tiny").precision, "fp32");
  EXPECT_EQ(loadMileConfig("tiny", {"precision=bf16"}).precision, "bf16");

  e = errorOf("tiny", {"rssm.observation_dropout=1.5"});
  EXPECT_TRUE(contains(e, "[0, 1)")) << e;

  e = errorOf("tiny", {"nonsense=1"});
  EXPECT_TRUE(contains(e, "'nonsense'") && contains(e, "image.height")) << e;

  e = errorOf("tiny", {"encoder.features"});
  EXPECT_TRUE(contains(e, "key=value")) << e;

  e = errorOf("small");
  EXPECT_TRUE(contains(e, "'small'") && contains(e, "full, tiny")) << e;

  e = errorOf("tiny,");
  EXPECT_TRUE(contains(e, "empty preset")) << e;

  // Cross-key rules name the keys involved.
  e = errorOf("tiny", {"bev_decoder.widths=[8, 8, 8, 8, 8, 8, 8, 8]"});
  EXPECT_TRUE(contains(e, "bev_decoder.widths") && contains(e, "bev.size")) << e;
  e = errorOf("tiny,no_3d", {"loss.depth=1"});
  EXPECT_TRUE(contains(e, "loss.depth") && contains(e, "no_3d")) << e;
  EXPECT_TRUE(loadMileConfig("tiny", {"loss.depth=1"}).supervisesDepth());
  e = errorOf("tiny,no_3d", {"loss.lifted=1"});
  EXPECT_TRUE(contains(e, "loss.lifted") && contains(e, "no_3d")) << e;
  EXPECT_TRUE(loadMileConfig("tiny", {"loss.lifted=1"}).supervisesLifted());
  e = errorOf("tiny", {"loss.lifted=-1"});
  EXPECT_TRUE(contains(e, "loss.lifted")) << e;
  EXPECT_FALSE(loadMileConfig("tiny").supervisesDepth());
  EXPECT_TRUE(loadMileConfig("tiny", {"loss.camera_segmentation=0.5"}).supervisesCamera());
  EXPECT_FALSE(loadMileConfig("tiny").supervisesCamera());
  e = errorOf("tiny", {"loss.camera_class_weights=[1,1,1]"});
  EXPECT_TRUE(contains(e, "loss.camera_class_weights") && contains(e, "7 numbers")) << e;
  e = errorOf("tiny", {"loss.camera_segmentation=-1"});
  EXPECT_TRUE(contains(e, "loss.camera_segmentation")) << e;
  EXPECT_TRUE(loadMileConfig("tiny", {"loss.obstacle_gap=1"}).supervisesGap());
  EXPECT_FALSE(loadMileConfig("tiny").supervisesGap());
  e = errorOf("tiny", {"loss.obstacle_gap=-1"});
  EXPECT_TRUE(contains(e, "loss.obstacle_gap")) << e;

  e = errorOf("tiny", {"depth.max=0.5"});
  EXPECT_TRUE(contains(e, "depth.max")) << e;

  const std::string f = tempFile("bad.yaml", "encoder:\n  depth: 3\n");
  e = errorOf("tiny," + f);
  EXPECT_TRUE(contains(e, "'encoder.depth'") && contains(e, f)) << e;
  std::filesystem::remove(f);
}
