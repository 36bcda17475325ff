// The MILE model: shapes for one and six cameras and the ablations, parameter
// counts against the thesis, the recurrent step against the sequence, the
// policy's reads, imagination, observation dropout and save/load. The modules
// alone (Lift-Splat geometry and kernel, the decoder, AdaIN) are in
// test_mile_modules.cpp.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>

#include "tests/learning/mile_support.h"
#include "world/bev.h"

using namespace dt;
using namespace dt::mile;
using dt::test::randomObservation;
using dt::test::randomTargets;

namespace {

struct TorchSetup : ::testing::Environment {
  void SetUp() override {
    torch::set_num_threads(2);
    torch::manual_seed(0);
  }
};
[[maybe_unused]] auto* const kTorchSetup = ::testing::AddGlobalTestEnvironment(new TorchSetup);

MileConfig tiny(const std::vector<std::string>& overrides = {}, const std::string& spec = "tiny") {
  return loadMileConfig(spec, overrides);
}

void expectShape(const Tensor& t, std::vector<int64_t> shape, const char* what) {
  ASSERT_TRUE(t.defined()) << what;
  EXPECT_EQ(t.sizes().vec(), shape) << what;
  EXPECT_TRUE(torch::isfinite(t).all().item<bool>()) << what;
}

void expectForwardShapes(const MileConfig& c, int64_t B, int64_t T, const std::string& rig) {
  MileModel model(c);
  const Observation obs = randomObservation(c, B, T, rig);
  const MileOutput out = model->forward(obs, torch::rand({B, T, 2}) * 2 - 1);
  const int64_t S = c.bev_decoder.outputSize();
  expectShape(out.action, {B, T, 2}, "action");
  EXPECT_LE(out.action.abs().max().item<float>(), 1.0f);
  if (c.hasBevDecoder()) {
    expectShape(out.bev.logits, {B, T, 8, S, S}, "bev logits");
    expectShape(out.bev.centre, {B, T, 1, S, S}, "bev centre");
    expectShape(out.bev.offset, {B, T, 2, S, S}, "bev offset");
    EXPECT_GE(out.bev.centre.min().item<float>(), 0.0f);
    EXPECT_LE(out.bev.centre.max().item<float>(), 1.0f);
  } else {
    EXPECT_FALSE(out.bev.logits.defined());
  }
  if (c.hasRssm()) {
    expectShape(out.prior.mu, {B, T, c.rssm.state}, "prior mu");
    expectShape(out.post.sigma, {B, T, c.rssm.state}, "posterior sigma");
    EXPECT_GE(out.post.sigma.min().item<float>(), c.rssm.min_std - 1e-6);
    expectShape(out.h, {B, T, c.rssm.hidden}, "h");
  } else {
    EXPECT_FALSE(out.prior.mu.defined());
  }
  if (c.hasImageDecoder())
    expectShape(out.image, {B, T, 3, c.image.height, c.image.width}, "image");
  // The losses accept every output the model gives.
  const Losses L = mileLosses(c, out, randomTargets(c, B, T));
  EXPECT_TRUE(std::isfinite(L.total.item<double>()));
}

// Steps the model through obs frame by frame and checks each action and h_t
// against the sequence's; with `fed` (B, T, 2), that action follows each step
// instead of the model's own.
void expectStepsMatch(MileModel& model, const Observation& obs, const MileOutput& seq,
                      const Tensor& fed = {}) {
  MileState state;
  for (int64_t t = 0; t < obs.image.size(1); ++t) {
    const Tensor a = model->step(frameOf(obs, t), state);
    EXPECT_TRUE(torch::allclose(a, seq.action.select(1, t), 1e-4, 1e-5)) << t;
    EXPECT_TRUE(torch::allclose(state.h, seq.h.select(1, t), 1e-4, 1e-5)) << t;
    if (fed.defined()) state.action = fed.select(1, t);
  }
}

}  // namespace

TEST(MileModel, TinyShapesOneCamera) { expectForwardShapes(tiny(), 2, 3, "front"); }

TEST(MileModel, TinyShapesSixCameras) { expectForwardShapes(tiny(), 1, 2, "surround6"); }

TEST(MileModel, AblationShapes) {
  expectForwardShapes(tiny({}, "tiny,single_frame"), 2, 1, "front");
  expectForwardShapes(tiny({}, "tiny,no_3d"), 1, 2, "surround6");
  expectForwardShapes(tiny({}, "tiny,no_kl"), 1, 2, "front");
  expectForwardShapes(tiny({}, "tiny,no_segmentation"), 1, 2, "front");
  expectForwardShapes(tiny({"loss.image=1"}), 1, 2, "front");
  // tiny decodes at half the label's resolution; a narrow decoder at the full one.
  EXPECT_EQ(tiny().bev_decoder.outputSize(), 96);
  expectForwardShapes(tiny({"bev_decoder.widths=[8, 8, 8, 8, 8, 8, 8]"}), 1, 2, "front");
}

// encoder.lift_stride 4 (not MILE): the features, depth and camera logits at
// 1/4, from one more skip of the aggregation in each of the two branches.
TEST(MileLift, StrideFourLiftsQuarterResolutionFeatures) {
  const MileConfig c =
      tiny({"encoder.lift_stride=4", "loss.depth=0.1", "loss.camera_segmentation=0.5"});
  expectForwardShapes(c, 1, 2, "front");
  MileModel model(c);
  const Observation obs = randomObservation(c, 1, 2, "front");
  const MileOutput out = model->forward(obs, torch::zeros({1, 2, 2}));
  const int64_t H = c.image.height / 4, W = c.image.width / 4;
  expectShape(out.depth, {1, 2, 1, c.depth.bins, H, W}, "depth logits at 1/4");
  expectShape(out.camera, {1, 2, 1, 7, H, W}, "camera logits at 1/4");
  // The stride-8 model's parameters plus the two skip4 convolutions.
  MileModel eight(tiny({"loss.depth=0.1", "loss.camera_segmentation=0.5"}));
  std::set<std::string> names8, extra;
  for (const auto& p : eight->named_parameters()) names8.insert(p.key());
  for (const auto& p : model->named_parameters())
    if (!names8.count(p.key())) extra.insert(p.key().substr(0, p.key().find(".skip4.") + 7));
  EXPECT_EQ(extra,
            (std::set<std::string>{"encoder.image.depth.skip4.", "encoder.image.features.skip4."}));
  EXPECT_THROW(tiny({"encoder.lift_stride=2"}), std::invalid_argument);
}

// The thesis's table of parameters (appendix, "Network Description") against
// ours for `full`; its per-layer tables give the same figures.
TEST(MileModel, FullParameterCountsMatchTheThesis) {
  MileModel model(loadMileConfig("full"));
  std::map<std::string, int64_t> n;
  std::printf("MILE full parameters:\n");
  for (const auto& [name, count] : model->parameterCounts()) {
    n[name] = count;
    std::printf("  %-28s %11lld  %6.2f M\n", name.c_str(), static_cast<long long>(count),
                count / 1e6);
  }
  const std::map<std::string, double> thesis = {
      {"encoder", 34.9e6},     {"posterior", 3.9e6}, {"prior", 2.1e6},  {"recurrent", 6.9e6},
      {"bev_decoder", 34.2e6}, {"policy", 5.9e6},    {"total", 87.9e6},  // the six rows' sum; the
                                                                         // text says "about 90 M"
  };
  for (const auto& [name, want] : thesis) {
    ASSERT_TRUE(n.count(name)) << name;
    EXPECT_NEAR(n[name] / want, 1.0, 0.1) << name << ": " << n[name];
  }
  // The sub-rows of the encoder's table.
  EXPECT_NEAR(n["encoder.image_backbone"] / 11.2e6, 1.0, 0.02);
  EXPECT_NEAR(n["encoder.feature_aggregation"] / 0.5e6, 1.0, 0.1);
  EXPECT_NEAR(n["encoder.depth"] / 0.5e6, 1.0, 0.1);
  EXPECT_NEAR(n["encoder.route"] / 11.2e6, 1.0, 0.02);
  EXPECT_EQ(n["encoder.speed"], 304);
  EXPECT_NEAR(n["encoder.compress"] / 11.5e6, 1.0, 0.02);

  MileModel small(loadMileConfig("tiny"));
  std::printf("MILE tiny parameters:\n");
  for (const auto& [name, count] : small->parameterCounts())
    std::printf("  %-28s %11lld  %6.3f M\n", name.c_str(), static_cast<long long>(count),
                count / 1e6);
}

TEST(MileModel, RecurrentStepsMatchTheSequence) {
  const MileConfig c = tiny();
  MileModel model(c);
  model->eval();
  torch::NoGradGuard no_grad;
  const int64_t B = 2, T = 3;
  const Observation obs = randomObservation(c, B, T);
  const Tensor actions = torch::rand({B, T, 2}) * 2 - 1;
  const MileOutput seq = model->forward(obs, actions);
  // The sequence is fed the expert's actions; the recurrent step its own.
  expectStepsMatch(model, obs, seq, actions);
}

// rssm.own_actions: the sequence ignores the expert's actions and feeds the
// policy's own back, so it matches the recurrent step left to its own actions;
// the expert's reach no output, and no gradient flows through the fed-back one.
TEST(MileModel, OwnActionsFeedThePolicysOutputBack) {
  const MileConfig c = tiny({"rssm.own_actions=true"});
  MileModel model(c);
  model->eval();
  const int64_t B = 2, T = 3;
  const Observation obs = randomObservation(c, B, T);
  const Tensor expert = torch::rand({B, T, 2}) * 2 - 1;
  {
    torch::NoGradGuard no_grad;
    const MileOutput seq = model->forward(obs, expert);
    const MileOutput other = model->forward(obs, expert.neg());
    EXPECT_TRUE(torch::equal(seq.action, other.action));
    EXPECT_TRUE(torch::equal(seq.h, other.h));
    expectStepsMatch(model, obs, seq);
    // With the expert's actions (the default) the same weights give other states.
    MileConfig expert_cfg = c;
    expert_cfg.rssm.own_actions = false;
    MileModel twin(expert_cfg);
    twin->eval();
    const auto from = model->named_parameters(), to = twin->named_parameters();
    for (const auto& p : from) to[p.key()].copy_(p.value());
    EXPECT_FALSE(torch::allclose(twin->forward(obs, expert).h.select(1, 2), seq.h.select(1, 2)));
  }
  // The action at step 0 reaches h_1 only as a value: the gradient of h_1 with
  // respect to the policy's last layer is zero.
  const MileOutput out = model->forward(obs, expert);
  model->zero_grad();
  out.h.select(1, 1).sum().backward();
  for (const auto& p : model->policy->named_parameters()) {
    if (!p.value().grad().defined()) continue;
    EXPECT_EQ(p.value().grad().abs().max().item<float>(), 0.0f) << p.key();
  }
}

// policy.reads_embedding: the policy reads x_t beside [h_t, s_t]; the recurrent
// step matches the sequence; imagined steps hold the last observed x_t.
TEST(MileModel, PolicyCanReadTheEmbedding) {
  const MileConfig c = tiny({"policy.reads_embedding=true"});
  ASSERT_EQ(c.policyInputSize(), c.rssm.hidden + c.rssm.state + c.embedding);
  MileModel model(c);
  model->eval();
  torch::NoGradGuard no_grad;
  const int64_t B = 2, T = 3;
  const Observation obs = randomObservation(c, B, T);
  const Tensor actions = torch::rand({B, T, 2}) * 2 - 1;
  const MileOutput seq = model->forward(obs, actions);
  expectShape(seq.x, {B, T, c.embedding}, "x_t");
  expectStepsMatch(model, obs, seq, actions);
  // The same latent with another x_t gives another action; without the option
  // x_t reaches the action only through s_t.
  const Tensor latent = torch::cat({seq.h, seq.s}, -1).select(1, 2);
  const Tensor x = seq.x.select(1, 2);
  EXPECT_FALSE(torch::allclose(model->act(latent, x), model->act(latent, x + 1)));
  EXPECT_TRUE(torch::allclose(model->act(latent, x), seq.action.select(1, 2), 1e-5, 1e-6));
  EXPECT_THROW(model->act(latent, Tensor()), c10::Error);
  MileModel plain(tiny());
  plain->eval();
  const Tensor plain_latent = latent.slice(-1, 0, tiny().stateSize());
  EXPECT_TRUE(torch::equal(plain->act(plain_latent, x), plain->act(plain_latent, x + 1)));
  // Imagination: one step holds the state's x_t; imagine() needs it.
  MileState state;
  model->step(frameOf(obs, 0), state);
  ASSERT_TRUE(state.x.defined());
  MileState next = state;
  const Tensor a = model->imagineStep(next);
  const Tensor h1 = model->rssm->transition(state.h, state.s, state.action);
  const Tensor s1 = model->rssm->prior(h1).mu;
  EXPECT_TRUE(torch::allclose(a, model->act(torch::cat({h1, s1}, -1), state.x), 1e-5, 1e-6));
  EXPECT_THROW(model->imagine(state.h, state.s, 2, 1), c10::Error);
  const Imagination im = model->imagine(state.h, state.s, 2, 3, state.x);
  expectShape(im.action, {B, 3, 2, 2}, "imagined actions");
}

// policy.reads_lifted (not MILE): the policy reads the lifted head's vehicle,
// pedestrian and red probabilities in a window 25.6 m ahead and 4 m either
// side, pooled to 8 x 5 cells, without gradient to the head.
TEST(MileModel, PolicyCanReadTheLiftedHeadAhead) {
  const MileConfig c = tiny({"loss.lifted=0.1", "policy.reads_lifted=true"});
  ASSERT_EQ(c.policyInputSize(), c.stateSize() + 120);
  EXPECT_THROW(tiny({"policy.reads_lifted=true"}), std::invalid_argument);
  EXPECT_THROW(tiny({"loss.lifted=0.1", "policy.reads_lifted=true"}, "tiny,single_frame"),
               std::invalid_argument);
  MileModel model(c);
  const int G = c.bev.featureSize();
  ASSERT_EQ(G, 48);
  // A grid cell holding (ego-frame metres) x forward, y left: label pixel
  // (160 - x / 0.2, 96 - y / 0.2), 4 label pixels a cell.
  const auto cellOf = [](double x, double y) {
    return std::pair<int64_t, int64_t>{static_cast<int64_t>((160.5 - x / 0.2) / 4),
                                       static_cast<int64_t>((96.5 - y / 0.2) / 4)};
  };
  const auto readWith = [&](double x, double y, int cls) {
    Tensor logits = torch::zeros({1, kBevClasses, G, G});
    const auto [r, col] = cellOf(x, y);
    logits[0][cls][r][col] = 20;
    return model->liftedRead(logits)[0];
  };
  const Tensor uniform = model->liftedRead(torch::zeros({1, kBevClasses, G, G}))[0];
  ASSERT_EQ(uniform.size(0), 120);
  EXPECT_TRUE(torch::allclose(uniform, torch::full({120}, 1.0 / kBevClasses)));
  // A car 10 m ahead in the ego's lane: vehicle channel, pooled row 4 of 8
  // (rows of 3.2 m from 25.6 m ahead), pooled column 2 of 5 (the middle).
  const Tensor ahead = readWith(10, 0, kBevVehicle);
  EXPECT_GT(ahead[4 * 5 + 2].item<float>(), 0.99f);
  // Nothing else changes: the other classes keep their pooled maximum.
  EXPECT_EQ((ahead - uniform).abs().gt(1e-6).sum().item<int64_t>(), 1);
  // 3 m to the left at 20 m: column 0 (left is the image's left), row 1.
  EXPECT_EQ(readWith(20, 3, kBevVehicle).slice(0, 0, 40).argmax().item<int64_t>(), 1 * 5 + 0);
  EXPECT_EQ(readWith(20, -3, kBevVehicle).slice(0, 0, 40).argmax().item<int64_t>(), 1 * 5 + 4);
  // A red light 5 m ahead: the red channel.
  EXPECT_GT(readWith(5, 0, kBevRed)[80 + 6 * 5 + 2].item<float>(), 0.99f);
  // Behind the ego, 6 m to the side, or beyond 25.6 m: not read.
  for (const auto& [x, y] :
       std::vector<std::pair<double, double>>{{-3, 0}, {10, 6}, {10, -6}, {28, 0}})
    EXPECT_TRUE(torch::allclose(readWith(x, y, kBevVehicle), uniform)) << x << " " << y;

  // The sequence's read is the head's window; the recurrent step matches it;
  // the action depends on it; no gradient reaches the head through it.
  const int64_t B = 2, T = 3;
  const Observation obs = randomObservation(c, B, T);
  const Tensor actions = torch::rand({B, T, 2}) * 2 - 1;
  model->train();
  const MileOutput train_out = model->forward(obs, actions);
  train_out.action.sum().backward();
  for (const auto& p : model->lifted_head->parameters())
    EXPECT_TRUE(!p.grad().defined() || p.grad().abs().max().item<float>() == 0.0f);
  model->eval();
  torch::NoGradGuard no_grad;
  const MileOutput seq = model->forward(obs, actions);
  expectShape(seq.read, {B, T, 120}, "read");
  EXPECT_TRUE(
      torch::allclose(seq.read, model->liftedRead(seq.lifted.flatten(0, 1)).view({B, T, 120})));
  expectStepsMatch(model, obs, seq, actions);
  const Tensor latent = torch::cat({seq.h, seq.s}, -1).select(1, 2);
  const Tensor read = seq.read.select(1, 2);
  EXPECT_TRUE(torch::allclose(model->act(latent, read), seq.action.select(1, 2), 1e-5, 1e-6));
  EXPECT_FALSE(torch::allclose(model->act(latent, read), model->act(latent, 1 - read)));
  MileState state;
  model->step(frameOf(obs, 0), state);
  ASSERT_TRUE(state.read.defined());
  EXPECT_TRUE(torch::allclose(state.read, seq.read.select(1, 0), 1e-4, 1e-5));
  EXPECT_THROW(model->imagine(state.h, state.s, 2, 1), c10::Error);
  expectShape(model->imagine(state.h, state.s, 2, 3, state.read).action, {B, 3, 2, 2},
              "imagined actions");
  // With x_t too: x_t first, then the window.
  const MileConfig both =
      tiny({"loss.lifted=0.1", "policy.reads_lifted=true", "policy.reads_embedding=true"});
  EXPECT_EQ(both.policyInputSize(), both.stateSize() + both.embedding + 120);
  MileModel m2(both);
  m2->eval();
  const MileOutput o2 = m2->forward(obs, actions);
  expectShape(o2.read, {B, T, both.embedding + 120}, "read with x_t");
  EXPECT_TRUE(torch::equal(o2.read.slice(-1, 0, both.embedding), o2.x));
}

TEST(MileModel, ImaginationRollsOutSeveralFutures) {
  const MileConfig c = tiny();
  MileModel model(c);
  model->eval();
  torch::NoGradGuard no_grad;
  const int64_t B = 2;
  const MileOutput out = model->forward(randomObservation(c, B, 2), torch::zeros({B, 2, 2}));
  const Imagination im = model->imagine(out.h.select(1, 1), out.s.select(1, 1), 4, 3);
  const int64_t S = c.bev_decoder.outputSize();
  expectShape(im.action, {B, 3, 4, 2}, "imagined actions");
  expectShape(im.bev.logits, {B, 3, 4, 8, S, S}, "imagined bev");
  expectShape(im.bev.offset, {B, 3, 4, 2, S, S}, "imagined offsets");
  // Samples from the prior differ.
  EXPECT_GT((im.bev.logits.select(1, 0) - im.bev.logits.select(1, 1)).abs().max().item<float>(),
            0.0f);
}

// With observation dropout near 1, s_1 comes from the prior and cannot see frame 1.
TEST(MileModel, ObservationDropoutSamplesThePrior) {
  for (const double p : {0.0, 0.999}) {
    const MileConfig c = tiny({"rssm.observation_dropout=" + std::to_string(p)});
    MileModel model(c);
    model->train();
    model->encoder->eval();  // batch statistics would mix the frames
    const Observation a = randomObservation(c, 1, 2);
    Observation b = a;
    b.image = a.image.clone();
    b.image.select(1, 1).uniform_();
    const Tensor act = torch::zeros({1, 2, 2});
    torch::manual_seed(7);
    const Tensor sa = model->forward(a, act).s.select(1, 1);
    torch::manual_seed(7);
    const Tensor sb = model->forward(b, act).s.select(1, 1);
    EXPECT_EQ(torch::equal(sa, sb), p > 0.5) << "dropout " << p;
  }
}

TEST(MileModel, SaveThenLoadGivesTheSameOutputs) {
  const MileConfig c = tiny();
  MileModel a(c), b(c);
  a->eval();
  b->eval();
  const auto path = std::filesystem::temp_directory_path() /
                    ("dt_mile_" + std::to_string(::getpid()) + "_model.pt");
  torch::save(a, path.string());
  torch::load(b, path.string());
  std::filesystem::remove(path);
  torch::NoGradGuard no_grad;
  const Observation obs = randomObservation(c, 1, 2);
  const MileOutput oa = a->forward(obs, torch::zeros({1, 2, 2}));
  const MileOutput ob = b->forward(obs, torch::zeros({1, 2, 2}));
  EXPECT_TRUE(torch::equal(oa.action, ob.action));
  EXPECT_TRUE(torch::equal(oa.bev.logits, ob.bev.logits));
  EXPECT_TRUE(torch::equal(oa.post.mu, ob.post.mu));
}

// One training step of tiny at its batch size, after a first one that pays
// for the allocations; prints the times (the machine may be busy).
TEST(MileModel, TinyBatchTiming) {
  const MileConfig c = tiny();
  MileModel model(c);
  model->train();
  const int64_t B = c.batch_size, T = c.sequence.length;
  const Observation obs = randomObservation(c, B, T);
  const Targets targets = randomTargets(c, B, T);
  const auto now = [] { return std::chrono::steady_clock::now(); };
  double fwd = 0, all = 0;
  for (int pass = 0; pass < 2; ++pass) {
    model->zero_grad();
    const auto t0 = now();
    const MileOutput out = model->forward(obs, targets.action);
    const auto t1 = now();
    const Losses L = mileLosses(c, out, targets);
    L.total.backward();
    const auto t2 = now();
    fwd = std::chrono::duration<double>(t1 - t0).count();
    all = std::chrono::duration<double>(t2 - t0).count();
    EXPECT_TRUE(std::isfinite(L.total.item<double>()));
  }
  std::printf("tiny, batch %lld x T %lld, %d threads: forward %.2f s, forward + backward %.2f s\n",
              static_cast<long long>(B), static_cast<long long>(T), torch::get_num_threads(), fwd,
              all);
}
