// MILE's losses against hand-computed values, the KL against a Monte-Carlo
// estimate, and a tiny model overfitting one micro batch.
#include <ATen/autocast_mode.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "learning/autocast.h"
#include "tests/learning/mile_support.h"
#include "world/bev.h"

using namespace dt;
using namespace dt::mile;

namespace {

Tensor t1(std::vector<float> v, std::vector<int64_t> shape) {
  return torch::tensor(v).view(shape).clone();
}

double value(const Tensor& t) { return t.item<double>(); }

// Sum of |gradient| over a module's parameters (0 when none reached it).
double gradientSum(torch::nn::Module& m) {
  double n = 0;
  for (const auto& p : m.parameters())
    if (p.grad().defined()) n += p.grad().abs().sum().item<double>();
  return n;
}

}  // namespace

TEST(MileLosses, ActionIsL1SummedOverComponents) {
  const Tensor pred = t1({0.5f, -0.5f, 0.2f, 0.1f}, {1, 2, 2});
  const Tensor target = t1({0, 0, 0, 0.3f}, {1, 2, 2});
  EXPECT_NEAR(value(actionLoss(pred, target)), (1.0 + 0.4) / 2, 1e-6);
}

TEST(MileLosses, ActionWeightedPerFrame) {
  const Tensor pred = t1({0.5f, -0.5f, 0.2f, 0.1f}, {1, 2, 2});
  const Tensor target = t1({0, 0, 0, 0.3f}, {1, 2, 2});
  // Frame errors 1.0 and 0.4; the second counts three times.
  EXPECT_NEAR(value(actionLoss(pred, target, t1({1, 3}, {1, 2}))), (1.0 + 3 * 0.4) / 4, 1e-6);
  EXPECT_NEAR(value(actionLoss(pred, target, torch::ones({1, 2}))), value(actionLoss(pred, target)),
              1e-7);
}

// Pixels put one at a time into an otherwise empty road: which frames have an
// obstacle in the lane ahead (3-25.6 m ahead of the ego's centre, 2 m aside).
TEST(MileLosses, ObstacleAheadFramesLookInTheLaneAhead) {
  const MileConfig c = loadMileConfig("tiny");
  ASSERT_EQ(c.bev.size, kBevSize);
  Tensor bev = torch::full({2, 5, kBevSize, kBevSize}, int64_t{kBevRoad}, torch::kLong);
  // Metres ahead and to the left of the ego's centre -> that pixel.
  const auto put = [&](int b, int t, double ahead, double left, int cls) {
    const long row = std::lround(kBevEgoRow - ahead / kBevResolution),
               col = std::lround(kBevEgoCol - left / kBevResolution);
    bev[b][t][row][col] = cls;
  };
  put(0, 1, 10, 0, kBevVehicle);        // a car 10 m ahead in the lane
  put(0, 2, 20, 1.8, kBevPedestrian);   // a walker 20 m ahead, 1.8 m left
  put(0, 3, 25.4, -1.8, kBevVehicle);   // the far right corner
  put(0, 4, 3.2, 0, kBevVehicle);       // just ahead of the bonnet
  put(1, 0, 10, 3, kBevVehicle);        // the next lane
  put(1, 1, -3, 0, kBevVehicle);        // behind
  put(1, 1, 1, 0, kBevVehicle);         // under the ego's own footprint
  put(1, 2, 28, 0, kBevVehicle);        // beyond 25.6 m
  put(1, 3, 10, 0, kBevRed);            // a red light's band is no obstacle
  put(1, 4, 10, -2.4, kBevPedestrian);  // a walker on the kerb, right
  const Tensor got = obstacleAheadFrames(c, bev);
  const Tensor want = t1({0, 1, 1, 1, 1, 0, 0, 0, 0, 0}, {2, 5});
  EXPECT_TRUE(torch::equal(got, want)) << got;
  // Labels of another size are refused, naming the size wanted.
  EXPECT_THROW(obstacleAheadFrames(c, torch::zeros({1, 1, 96, 96}, torch::kLong)), c10::Error);
}

// Four pixels of one frame: 0 confidently right, 1 and 2 uniform over the 8
// classes (targets vehicle and pedestrian, weights 2 and 3), 3 confidently wrong.
TEST(MileLosses, TopKCrossEntropyTakesTheHardestPixels) {
  const std::vector<double> w{1, 1, 1, 2, 3, 1, 1, 1};
  Tensor logits = torch::zeros({1, 8, 1, 4});
  logits[0][0][0][0] = 2;   // target 0
  logits[0][1][0][3] = -1;  // target 1
  logits.requires_grad_(true);
  const Tensor target = torch::tensor({0, 3, 4, 1}, torch::kLong).view({1, 1, 4});
  const double l8 = std::log(8.0);
  const double p0 = std::log(1 + 7 * std::exp(-2.0)), p1 = 2 * l8, p2 = 3 * l8;
  const double p3 = std::log(1 + 7 * std::exp(1.0));
  EXPECT_NEAR(value(topKCrossEntropy(logits, target, w, 1.0)), (p0 + p1 + p2 + p3) / 4, 1e-5);
  EXPECT_NEAR(value(topKCrossEntropy(logits, target, w, 0.25)), p2, 1e-5);
  EXPECT_NEAR(value(topKCrossEntropy(logits, target, w, 0.1)), p2, 1e-5);  // at least one
  const Tensor half = topKCrossEntropy(logits, target, w, 0.5);
  EXPECT_NEAR(value(half), (p1 + p2) / 2, 1e-5);
  // Only the two hardest pixels get a gradient.
  half.backward();
  const Tensor g = logits.grad().abs().sum(1).view({4});
  EXPECT_EQ(g[0].item<float>(), 0.0f);
  EXPECT_GT(g[1].item<float>(), 0.0f);
  EXPECT_GT(g[2].item<float>(), 0.0f);
  EXPECT_EQ(g[3].item<float>(), 0.0f);
}

TEST(MileLosses, TopKIsPerFrame) {
  // Frame 0 is easy everywhere, frame 1 uniform: each frame keeps its own hardest pixel.
  Tensor logits = torch::zeros({2, 8, 1, 2});
  logits[0][0] = 5;
  const Tensor target = torch::zeros({2, 1, 2}, torch::kLong);
  const double easy = std::log(1 + 7 * std::exp(-5.0)), uniform = std::log(8.0);
  EXPECT_NEAR(value(topKCrossEntropy(logits, target, std::vector<double>(8, 1.0), 0.5)),
              (easy + uniform) / 2, 1e-5);
}

TEST(MileLosses, CentreIsL2AndOffsetIsMaskedL1) {
  const Tensor centre = torch::full({1, 1, 1, 2, 2}, 0.5f);
  EXPECT_NEAR(value(centreLoss(centre, t1({1, 0, 0.5f, 0}, {1, 1, 1, 2, 2}))), 0.75 / 4, 1e-6);
  const Tensor target = t1({1, 2, 0, 0, -1, 0, 0, 3}, {1, 1, 2, 2, 2});
  const Tensor mask = t1({1, 0, 0, 1}, {1, 1, 1, 2, 2});
  Tensor pred = torch::zeros({1, 1, 2, 2, 2}, torch::requires_grad());
  EXPECT_NEAR(value(offsetLoss(pred, target, mask)), (2.0 + 3.0) / 2, 1e-6);
  // No instance pixels: zero, and still differentiable.
  const Tensor none = offsetLoss(pred, target, torch::zeros_like(mask));
  EXPECT_EQ(value(none), 0.0);
  none.backward();
  EXPECT_EQ(pred.grad().abs().sum().item<float>(), 0.0f);
}

TEST(MileLosses, GaussianKlMatchesMonteCarlo) {
  const Gaussian q{torch::tensor({0.3, -1.0}, torch::kDouble),
                   torch::tensor({0.5, 2.0}, torch::kDouble)};
  const Gaussian p{torch::tensor({-0.2, 0.5}, torch::kDouble),
                   torch::tensor({1.2, 0.7}, torch::kDouble)};
  torch::manual_seed(3);
  const Tensor x = q.mu + q.sigma * torch::randn({400000, 2}, torch::kDouble);
  const auto logpdf = [](const Gaussian& g, const Tensor& v) {
    return -torch::log(g.sigma) - 0.5 * std::log(2 * M_PI) - 0.5 * ((v - g.mu) / g.sigma).pow(2);
  };
  const Tensor mc = (logpdf(q, x) - logpdf(p, x)).mean(0);
  const Tensor closed = gaussianKl(q, p);
  EXPECT_NEAR(closed[0].item<double>(), std::log(1.2 / 0.5) + (0.25 + 0.25) / (2 * 1.44) - 0.5,
              1e-12);
  for (int d = 0; d < 2; ++d)
    EXPECT_NEAR(closed[d].item<double>(), mc[d].item<double>(), 0.01) << d;
}

// KL balancing: the value is the plain KL; alpha of its gradient reaches the
// prior and 1 - alpha the posterior.
TEST(MileLosses, BalancedKlSplitsTheGradient) {
  const auto leaf = [](Tensor t) { return t.to(torch::kDouble).requires_grad_(true); };
  const Tensor qm = leaf(torch::randn({2, 3, 4})), qs = leaf(torch::rand({2, 3, 4}) + 0.5);
  const Tensor pm = leaf(torch::randn({2, 3, 4})), ps = leaf(torch::rand({2, 3, 4}) + 0.5);
  const double alpha = 0.75;
  const Tensor plain = gaussianKl({qm, qs}, {pm, ps}).sum(-1).mean();
  const auto grads = torch::autograd::grad({plain}, {qm, pm});
  const Tensor bal = balancedKl({qm, qs}, {pm, ps}, alpha);
  EXPECT_NEAR(value(bal), value(plain), 1e-12);
  const auto bg = torch::autograd::grad({bal}, {qm, pm});
  EXPECT_TRUE(torch::allclose(bg[0], (1 - alpha) * grads[0]));
  EXPECT_TRUE(torch::allclose(bg[1], alpha * grads[1]));
}

// Bins centred at 1, 2, 3 m; a 2 x 4 depth map over 1 x 2 feature cells.
TEST(MileLosses, DepthLossIsTheKlOfEachCellsHistogram) {
  const Tensor depth = t1({2.0f, 2.1f, 1.0f, 0.0f,  //
                           1.9f, 2.4f, 0.9f, 65.5f},
                          {1, 2, 4});
  // Uniform logits: cell 0 is all bin 1, cell 1 half bin 0 and half no bin
  // (depth 0, beyond the last bin): each KL = log 3.
  Tensor logits = torch::zeros({1, 3, 1, 2}, torch::requires_grad());
  Tensor loss = depthLoss(logits, depth, 1.0, 1.0);
  EXPECT_NEAR(value(loss), std::log(3.0), 1e-5);
  loss.backward();
  // d KL / d logit = q - p: cell 0 pulls bin 1 up, pushes bins 0 and 2 down.
  EXPECT_NEAR(logits.grad()[0][1][0][0].item<double>(), (1.0 / 3 - 1) / 2, 1e-5);
  EXPECT_NEAR(logits.grad()[0][0][0][0].item<double>(), 1.0 / 3 / 2, 1e-5);
  EXPECT_NEAR(logits.grad()[0][0][0][1].item<double>(), (1.0 / 3 - 1) / 2, 1e-5);
  // Logits that are the histograms: 0 (up to the softmax's tails).
  Tensor sharp = torch::full({1, 3, 1, 2}, -20.0);
  sharp.index_put_({0, 1, 0, 0}, 20.0);
  sharp.index_put_({0, 0, 0, 1}, 20.0);
  EXPECT_NEAR(value(depthLoss(sharp, depth, 1.0, 1.0)), 0.0, 1e-5);
  // A cell with under a quarter of its pixels in a bin is left out; none at all gives 0.
  const Tensor sky = t1({2.0f, 99.0f, 99.0f, 99.0f, 99.0f, 99.0f, 99.0f, 99.0f}, {1, 2, 4});
  const Tensor one_cell = torch::zeros({1, 3, 1, 2});
  const Tensor flat = torch::zeros({1, 3, 1, 1});
  EXPECT_NEAR(value(depthLoss(flat, sky, 1.0, 1.0)), 0.0, 1e-6);                // 1 of 8 pixels
  EXPECT_NEAR(value(depthLoss(one_cell, sky, 1.0, 1.0)), std::log(3.0), 1e-5);  // 1 of 4
}

TEST(MileLosses, BevClassIsTheHighestSetBit) {
  const Tensor bits =
      torch::tensor({0, 1, 0b10, 0b110, 0b1010, 0b11010, 0b10000010, 0xFF}, torch::kUInt8);
  const Tensor cls = bevClassFromBits(bits);
  EXPECT_EQ(cls.scalar_type(), torch::kLong);
  const std::vector<int64_t> got(cls.data_ptr<int64_t>(), cls.data_ptr<int64_t>() + 8);
  EXPECT_EQ(got, (std::vector<int64_t>{0, 0, 1, 2, 3, 4, 7, 7}));
}

TEST(MileLosses, DownsampledTargets) {
  Targets t;
  t.action = torch::zeros({1, 1, 2});
  t.bev = torch::tensor({1, 1, 0, 0,  //
                         1, 3, 0, 0,  //
                         2, 2, 1, 1,  //
                         2, 2, 1, 7},
                        torch::kLong)
              .view({1, 1, 4, 4});
  t.centre = torch::zeros({1, 1, 1, 4, 4});
  t.centre[0][0][0][1][1] = 0.9;
  t.instance_mask = torch::zeros({1, 1, 1, 4, 4});
  t.instance_mask[0][0][0][0][0] = t.instance_mask[0][0][0][0][1] = 1;
  t.offset = torch::zeros({1, 1, 2, 4, 4});
  t.offset[0][0][0][0][0] = 2;  // d_row of the two instance pixels: 2 and 4
  t.offset[0][0][0][0][1] = 4;
  const Targets d = downsampleTargets(t, 2);
  EXPECT_EQ(d.bev.sizes().vec(), (std::vector<int64_t>{1, 1, 2, 2}));
  const Tensor cls = d.bev.view({4});
  EXPECT_EQ(cls[0].item<int64_t>(), 3);
  EXPECT_EQ(cls[1].item<int64_t>(), 0);
  EXPECT_EQ(cls[2].item<int64_t>(), 2);
  EXPECT_EQ(cls[3].item<int64_t>(), 7);
  EXPECT_FLOAT_EQ(d.centre[0][0][0][0][0].item<float>(), 0.9f);
  EXPECT_FLOAT_EQ(d.instance_mask.sum().item<float>(), 1.0f);
  // Mean over the block's instance pixels, in coarse pixels: (2 + 4) / 2 / 2.
  EXPECT_FLOAT_EQ(d.offset[0][0][0][0][0].item<float>(), 1.5f);
  EXPECT_FLOAT_EQ(d.offset.abs().sum().item<float>(), 1.5f);
}

TEST(MileLosses, EveryTermByNameWithTheThesisWeights) {
  const auto check = [](const MileConfig& c, std::vector<std::pair<std::string, double>> want) {
    MileModel model(c);
    const MileOutput out =
        model->forward(test::randomObservation(c, 1, 2), torch::zeros({1, 2, 2}));
    const Losses L = mileLosses(c, out, test::randomTargets(c, 1, 2));
    ASSERT_EQ(L.terms.size(), want.size());
    double total = 0;
    for (size_t i = 0; i < want.size(); ++i) {
      EXPECT_EQ(L.terms[i].name, want[i].first);
      EXPECT_DOUBLE_EQ(L.terms[i].weight, want[i].second) << want[i].first;
      EXPECT_EQ(L.terms[i].value.dim(), 0) << want[i].first;
      total += L.terms[i].weight * value(L.terms[i].value);
      EXPECT_EQ(L.find(want[i].first), &L.terms[i]);
    }
    EXPECT_NEAR(value(L.total), total, 1e-4 * std::abs(total));
  };
  check(loadMileConfig("tiny"), {{"action", 1.0},
                                 {"bev_segmentation", 0.1},
                                 {"bev_centre", 0.1 * 200},
                                 {"bev_offset", 0.1 * 0.1},
                                 {"kl", 1e-3}});
  check(loadMileConfig("tiny,no_segmentation"), {{"action", 1.0}, {"kl", 1e-3}});
  check(loadMileConfig("tiny,no_kl", {"loss.image=0.5"}), {{"action", 1.0},
                                                           {"bev_segmentation", 0.1},
                                                           {"bev_centre", 20},
                                                           {"bev_offset", 0.01},
                                                           {"image", 0.5}});
  check(loadMileConfig("tiny", {"loss.depth=0.5"}), {{"action", 1.0},
                                                     {"bev_segmentation", 0.1},
                                                     {"bev_centre", 20},
                                                     {"bev_offset", 0.01},
                                                     {"kl", 1e-3},
                                                     {"depth", 0.5}});
  check(loadMileConfig("tiny", {"loss.lifted=0.3"}), {{"action", 1.0},
                                                      {"bev_segmentation", 0.1},
                                                      {"bev_centre", 20},
                                                      {"bev_offset", 0.01},
                                                      {"kl", 1e-3},
                                                      {"bev_lifted", 0.3}});
  check(loadMileConfig("tiny", {"loss.camera_segmentation=0.5"}), {{"action", 1.0},
                                                                   {"bev_segmentation", 0.1},
                                                                   {"bev_centre", 20},
                                                                   {"bev_offset", 0.01},
                                                                   {"kl", 1e-3},
                                                                   {"camera_segmentation", 0.5}});
  check(loadMileConfig("tiny,single_frame"),
        {{"action", 1.0}, {"bev_segmentation", 0.1}, {"bev_centre", 20}, {"bev_offset", 0.01}});
}

// loss.action_obstacle_weight: the action term weighs the frames with an
// obstacle ahead that many times; 1 leaves MILE's mean (and no share logged).
TEST(MileLosses, ObstacleFramesWeighMoreInTheActionTerm) {
  torch::manual_seed(5);
  const MileConfig mile = loadMileConfig("tiny", {"image.height=32", "image.width=64"});
  const MileConfig weighted = loadMileConfig(
      "tiny", {"image.height=32", "image.width=64", "loss.action_obstacle_weight=4"});
  MileModel model(mile);
  const MileOutput out =
      model->forward(test::randomObservation(mile, 1, 2), torch::zeros({1, 2, 2}));
  Targets t = test::randomTargets(mile, 1, 2);
  t.bev.fill_(int64_t{kBevRoad});
  t.bev[0][1][110][96] = int64_t{kBevVehicle};  // 10 m ahead in frame 1 only
  const Losses plain = mileLosses(mile, out, t), more = mileLosses(weighted, out, t);
  EXPECT_FALSE(plain.obstacle_frames.defined());
  EXPECT_NEAR(value(more.obstacle_frames), 0.5, 1e-7);
  EXPECT_NEAR(value(plain.find("action")->value), value(actionLoss(out.action, t.action)), 1e-7);
  EXPECT_NEAR(value(more.find("action")->value),
              value(actionLoss(out.action, t.action, t1({1, 4}, {1, 2}))), 1e-6);
  EXPECT_THROW(loadMileConfig("tiny", {"loss.action_obstacle_weight=0"}), std::invalid_argument);
}

// loss.lifted: the head reads the lifted grid (48 x 48 for tiny), its loss is
// the segmentation loss against the labels max-pooled to the grid, and its
// gradient trains the image encoder but not the BEV decoder, which reads x_t.
TEST(MileLosses, LiftedHeadIsScoredAtTheGridsSizeAndTrainsTheEncoder) {
  torch::manual_seed(3);
  const MileConfig c =
      loadMileConfig("tiny", {"loss.lifted=1", "image.height=32", "image.width=64"});
  MileModel model(c);
  const MileOutput out = model->forward(test::randomObservation(c, 1, 2), torch::zeros({1, 2, 2}));
  const int64_t G = c.bev.featureSize();
  ASSERT_EQ(out.lifted.sizes(), (std::vector<int64_t>{1, 2, int64_t{kBevClasses}, G, G}));
  const Targets t = test::randomTargets(c, 1, 2);
  const Losses L = mileLosses(c, out, t);
  const Targets g = downsampleTargets(t, c.bev.size / static_cast<int>(G));
  EXPECT_NEAR(value(L.find("bev_lifted")->value),
              value(topKCrossEntropy(out.lifted.flatten(0, 1), g.bev.flatten(0, 1),
                                     c.loss.class_weights, c.loss.top_k)),
              1e-5);
  model->zero_grad();
  L.find("bev_lifted")->value.backward();
  EXPECT_GT(gradientSum(*model->encoder->image), 0);
  EXPECT_GT(gradientSum(*model->lifted_head), 0);
  EXPECT_EQ(gradientSum(*model->bev_decoder), 0);
  EXPECT_EQ(gradientSum(*model->encoder->compress), 0);
  // Not built, nothing handed out, unless asked.
  MileModel plain(loadMileConfig("tiny", {"image.height=32", "image.width=64"}));
  EXPECT_FALSE(plain->lifted_head);
  EXPECT_FALSE(
      plain->forward(test::randomObservation(c, 1, 2), torch::zeros({1, 2, 2})).lifted.defined());
}

// The camera loss upsamples the 1/8 logits to the image and weights each
// pixel by its class: hand-computed on 1 x 2 logits over a 2 x 4 image.
TEST(MileLosses, CameraSegmentationIsAWeightedCrossEntropyAtTheImagesSize) {
  // Two classes; logits constant over the map, so upsampling keeps them.
  Tensor logits = torch::zeros({1, 2, 1, 2});
  logits[0][0] = 2.0;  // class 0 favoured by 2 everywhere
  const Tensor classes = torch::tensor({0, 0, 0, 1, 0, 0, 0, 1}, torch::kLong).view({1, 2, 4});
  const double nll0 = std::log(1 + std::exp(-2.0)), nll1 = std::log(1 + std::exp(2.0));
  EXPECT_NEAR(value(cameraSegmentationLoss(logits, classes, {1, 1})), (6 * nll0 + 2 * nll1) / 8,
              1e-5);
  // Weighted mean: class 1's two pixels count 3 times.
  EXPECT_NEAR(value(cameraSegmentationLoss(logits, classes, {1, 3})), (6 * nll0 + 6 * nll1) / 12,
              1e-5);
  // The right class by a wide margin: near 0. Logits vary along the row and
  // are interpolated: left half class 0, right half class 1.
  Tensor sharp = torch::zeros({1, 2, 1, 2});
  sharp[0][0][0][0] = 40;
  sharp[0][1][0][1] = 40;
  const Tensor halves = torch::tensor({0, 0, 1, 1, 0, 0, 1, 1}, torch::kLong).view({1, 2, 4});
  EXPECT_LT(value(cameraSegmentationLoss(sharp, halves, {1, 1})), 1e-3);
  EXPECT_GT(value(cameraSegmentationLoss(sharp, classes, {1, 1})), 1.0);
  EXPECT_THROW(cameraSegmentationLoss(logits, classes, {1, 1, 1}), c10::Error);
}

// loss.camera_segmentation: the head reads the image encoder's features, its
// gradient trains the image encoder and not the lifting's compression or
// the BEV decoder; not built unless asked.
TEST(MileLosses, CameraHeadReadsTheImageFeaturesAndTrainsTheEncoder) {
  torch::manual_seed(4);
  const MileConfig c =
      loadMileConfig("tiny", {"loss.camera_segmentation=1", "image.height=32", "image.width=64"});
  MileModel model(c);
  const MileOutput out = model->forward(test::randomObservation(c, 1, 2), torch::zeros({1, 2, 2}));
  ASSERT_EQ(out.camera.sizes(), (std::vector<int64_t>{1, 2, 1, 7, 32 / 8, 64 / 8}));
  const Targets t = test::randomTargets(c, 1, 2);
  const Losses L = mileLosses(c, out, t);
  EXPECT_NEAR(value(L.find("camera_segmentation")->value),
              value(cameraSegmentationLoss(out.camera.flatten(0, 2), t.semantic.flatten(0, 2),
                                           c.loss.camera_class_weights)),
              1e-5);
  model->zero_grad();
  L.find("camera_segmentation")->value.backward();
  EXPECT_GT(gradientSum(*model->encoder->image->backbone), 0);
  EXPECT_GT(gradientSum(*model->encoder->image->features), 0);
  EXPECT_GT(gradientSum(*model->camera_head), 0);
  EXPECT_EQ(gradientSum(*model->encoder->compress), 0);
  EXPECT_EQ(gradientSum(*model->bev_decoder), 0);
  MileModel plain(loadMileConfig("tiny", {"image.height=32", "image.width=64"}));
  EXPECT_FALSE(plain->camera_head);
  EXPECT_FALSE(
      plain->forward(test::randomObservation(c, 1, 2), torch::zeros({1, 2, 2})).camera.defined());
}

// loss.obstacle_gap: the head reads what the policy reads; it is told whether
// a vehicle or walker pixel is in the corridor ahead (cross-entropy) and the
// distance to the nearest over 25.6 m (L1, on the frames with one), and its
// gradient trains the encoder and the RSSM but not the BEV decoder; not
// built unless asked.
TEST(MileLosses, GapHeadRegressesTheDistanceToTheNearestObstacleAhead) {
  torch::manual_seed(6);
  const MileConfig c = loadMileConfig("tiny,reads_embedding",
                                      {"loss.obstacle_gap=1", "image.height=32", "image.width=64"});
  MileModel model(c);
  const MileOutput out = model->forward(test::randomObservation(c, 1, 3), torch::zeros({1, 3, 2}));
  ASSERT_EQ(out.gap.sizes(), (std::vector<int64_t>{1, 3}));
  ASSERT_EQ(out.obstacle_logit.sizes(), (std::vector<int64_t>{1, 3}));
  EXPECT_TRUE(out.gap.ge(0).all().item<bool>() && out.gap.le(1).all().item<bool>());
  Targets t = test::randomTargets(c, 1, 3);
  t.bev.fill_(int64_t{kBevRoad});
  t.bev[0][0][100][97] = int64_t{kBevPedestrian};  // 12 m ahead
  t.bev[0][1][60][96] = int64_t{kBevVehicle};      // 20 m ahead, and
  t.bev[0][1][110][96] = int64_t{kBevVehicle};     // 10 m ahead: the nearer counts
  t.bev[0][2][110][130] = int64_t{kBevVehicle};    // 10 m ahead, 6.8 m aside: not in the lane
  const Tensor gap = obstacleAheadGap(c, t.bev);
  ASSERT_EQ(gap.sizes(), (std::vector<int64_t>{1, 3}));
  EXPECT_NEAR(gap[0][0].item<double>(), 12.0 / kObstacleAheadTo, 1e-6);
  EXPECT_NEAR(gap[0][1].item<double>(), 10.0 / kObstacleAheadTo, 1e-6);
  EXPECT_NEAR(gap[0][2].item<double>(), 1.0, 1e-6);
  const Losses L = mileLosses(c, out, t);
  ASSERT_NE(L.find("obstacle_gap"), nullptr);
  ASSERT_NE(L.find("obstacle_ahead"), nullptr);
  // Frames 0 and 1 have one: the L1 is theirs alone.
  EXPECT_NEAR(value(L.find("obstacle_gap")->value),
              value((out.gap.slice(1, 0, 2) - gap.slice(1, 0, 2)).abs().mean()), 1e-6);
  const Tensor p = torch::sigmoid(out.obstacle_logit[0]);
  const double bce = -(std::log(p[0].item<double>()) + std::log(p[1].item<double>()) +
                       std::log(1 - p[2].item<double>())) /
                     3;
  EXPECT_NEAR(value(L.find("obstacle_ahead")->value), bce, 1e-5);
  for (const char* term : {"obstacle_ahead", "obstacle_gap"}) {
    model->zero_grad();
    L.find(term)->value.backward({}, /*retain_graph=*/true);
    EXPECT_GT(gradientSum(*model->gap_head), 0) << term;
    EXPECT_GT(gradientSum(*model->encoder->compress), 0) << term;
    EXPECT_GT(gradientSum(*model->rssm), 0) << term;
    EXPECT_EQ(gradientSum(*model->bev_decoder), 0) << term;
    EXPECT_EQ(gradientSum(*model->policy), 0) << term;
  }
  const MileConfig plain_cfg = loadMileConfig("tiny", {"image.height=32", "image.width=64"});
  MileModel plain(plain_cfg);
  EXPECT_FALSE(plain->gap_head);
  const MileOutput po =
      plain->forward(test::randomObservation(plain_cfg, 1, 2), torch::zeros({1, 2, 2}));
  EXPECT_FALSE(po.gap.defined());
  EXPECT_EQ(mileLosses(plain_cfg, po, test::randomTargets(plain_cfg, 1, 2)).find("obstacle_gap"),
            nullptr);
}

// A small tiny model learns one micro batch: the total loss falls, in float32
// and with the forward pass under bf16 autocast.
TEST(Precision, Bf16ArithmeticIsReadFromTheCpuFlags) {
  EXPECT_TRUE(cpuHasBf16("processor\t: 0\nflags\t\t: fpu avx2 avx512f avx512_bf16 fma\n"));
  EXPECT_TRUE(cpuHasBf16("flags : sse amx_bf16 amx_tile\n"));
  EXPECT_FALSE(cpuHasBf16("processor\t: 0\nflags\t\t: fpu avx avx2 fma\nbugs\t: avx512_bf16\n"));
  EXPECT_FALSE(cpuHasBf16("flags : avx512_bf16x\n"));
  EXPECT_FALSE(cpuHasBf16(""));
}

class OverfitIn : public ::testing::TestWithParam<std::string> {};
INSTANTIATE_TEST_SUITE_P(Precision, OverfitIn, ::testing::Values("fp32", "bf16"));

TEST_P(OverfitIn, OptimiserStepsOverfitAMicroBatch) {
  torch::manual_seed(1);
  const MileConfig c = loadMileConfig("tiny", {"image.height=32", "image.width=64"});
  MileModel model(c);
  model->train();
  const int64_t B = 2, T = 2, S = c.bev.size;
  const Observation obs = test::randomObservation(c, B, T);
  // Structured labels: a road band, a vehicle on it with its centre and offsets.
  Targets t;
  t.action = torch::tensor({0.5f, -0.2f}).expand({B, T, 2}).contiguous();
  t.bev = torch::zeros({B, T, S, S}, torch::kLong);
  t.bev.slice(3, 70, 122).fill_(1);
  t.bev.slice(2, 100, 120).slice(3, 86, 96).fill_(3);
  t.instance_mask = (t.bev == 3).to(torch::kFloat).unsqueeze(2);
  const Tensor rows = torch::arange(S).view({S, 1}).expand({S, S}).to(torch::kFloat);
  const Tensor cols = torch::arange(S).view({1, S}).expand({S, S}).to(torch::kFloat);
  t.centre = torch::exp(-((rows - 110).pow(2) + (cols - 91).pow(2)) / 18).expand({B, T, 1, S, S});
  t.offset = torch::stack({110 - rows, 91 - cols}).expand({B, T, 2, S, S}) * t.instance_mask;
  torch::optim::AdamW opt(model->parameters(), torch::optim::AdamWOptions(1e-3));
  std::vector<double> totals;
  for (int step = 0; step < 25; ++step) {
    const MileOutput out = [&] {
      const AutocastScope autocast(GetParam());
      return model->forward(obs, t.action);
    }();
    const Losses L = mileLosses(c, out, t);
    opt.zero_grad();
    L.total.backward();
    opt.step();
    totals.push_back(value(L.total));
  }
  std::printf("overfit (%s): total loss %.3f -> %.3f\n", GetParam().c_str(), totals.front(),
              totals.back());
  const double first = (totals[0] + totals[1]) / 2;
  const double last = (totals[totals.size() - 1] + totals[totals.size() - 2]) / 2;
  EXPECT_LT(last, 0.5 * first);
}

// bf16 autocast: convolutions and linear layers run in bfloat16, the losses
// and the gradients of the float32 weights stay float32, the losses come out
// close to float32's, and the scope leaves autocast as it found it.
TEST(MileLosses, Bf16AutocastKeepsWeightsAndLossesInFloat32) {
  const MileConfig c = loadMileConfig("tiny", {"image.height=32", "image.width=64"});
  torch::manual_seed(3);
  MileModel model(c);
  model->eval();  // the posterior's mean: the two passes see the same draws
  const Observation obs = test::randomObservation(c, 2, 3);
  const Targets t = test::randomTargets(c, 2, 3);
  const Losses l32 = mileLosses(c, model->forward(obs, t.action), t);
  EXPECT_FALSE(at::autocast::is_cpu_enabled());
  const MileOutput out = [&] {
    const AutocastScope autocast("bf16");
    EXPECT_TRUE(at::autocast::is_cpu_enabled());
    return model->forward(obs, t.action);
  }();
  EXPECT_FALSE(at::autocast::is_cpu_enabled());
  EXPECT_EQ(out.bev.logits.scalar_type(), torch::kBFloat16);
  const Losses l16 = mileLosses(c, out, t);
  ASSERT_EQ(l16.terms.size(), l32.terms.size());
  EXPECT_EQ(l16.total.scalar_type(), torch::kFloat32);
  for (size_t i = 0; i < l16.terms.size(); ++i) {
    const double a = value(l32.terms[i].value), b = value(l16.terms[i].value);
    std::printf("%s: fp32 %.5f, bf16 %.5f\n", l16.terms[i].name.c_str(), a, b);
    EXPECT_TRUE(std::isfinite(b)) << l16.terms[i].name;
    EXPECT_NEAR(b, a, 0.05 * std::abs(a) + 1e-3) << l16.terms[i].name;
  }
  l16.total.backward();
  int with_grad = 0;
  for (const Tensor& p : model->parameters()) {
    EXPECT_EQ(p.scalar_type(), torch::kFloat32);
    if (!p.grad().defined()) continue;
    ++with_grad;
    EXPECT_EQ(p.grad().scalar_type(), torch::kFloat32);
    EXPECT_TRUE(torch::isfinite(p.grad()).all().item<bool>());
  }
  EXPECT_GT(with_grad, 10);
  // fp32 is no scope at all.
  {
    const AutocastScope none("fp32");
    EXPECT_FALSE(at::autocast::is_cpu_enabled());
  }
}
