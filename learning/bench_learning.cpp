#include "learning/bench_learning.h"

#include <torch/csrc/autograd/profiler_legacy.h>

#include <chrono>
#include <cmath>
#include <thread>
#include <vector>

#include "learning/autocast.h"
#include "learning/losses.h"
#include "learning/model/mile_model.h"
#include "world/util/input_error.h"

namespace dt {

using mile::Tensor;
using clk = std::chrono::steady_clock;

namespace {

double since(clk::time_point t0) { return std::chrono::duration<double>(clk::now() - t0).count(); }

MileConfig configOf(const std::string& preset, const std::vector<std::string>& overrides = {}) {
  try {
    return loadMileConfig(preset, overrides);
  } catch (const std::invalid_argument& e) {
    throw InputError(e.what());
  }
}

void setThreads(int threads) {
  torch::set_num_threads(threads > 0 ? threads
                                     : static_cast<int>(std::thread::hardware_concurrency()));
}

// The front camera (100 degrees, at (-1.5, 0, 2.0) m looking forward) at the
// preset's image size; camera-to-ego with OpenCV camera axes.
mile::Observation observation(const MileConfig& c, int64_t B, int64_t T) {
  const int64_t H = c.image.height, W = c.image.width;
  const double f = W / (2.0 * std::tan(50.0 * M_PI / 180.0));
  Tensor K = torch::tensor({f, 0.0, W / 2.0, 0.0, f, H / 2.0, 0.0, 0.0, 1.0}, torch::kFloat32)
                 .view({1, 1, 3, 3});
  Tensor E = torch::tensor({0.0, 0.0, 1.0, -1.5, -1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 2.0, 0.0, 0.0,
                            0.0, 1.0},
                           torch::kFloat32)
                 .view({1, 1, 4, 4});
  mile::Observation o;
  o.image = torch::rand({B, T, 1, 3, H, W});
  o.intrinsics = K.expand({B, 1, 3, 3}).contiguous();
  o.extrinsics = E.expand({B, 1, 4, 4}).contiguous();
  o.route = (torch::rand({B, T, 1, c.route.size, c.route.size}) > 0.9).to(torch::kFloat32);
  o.speed = torch::rand({B, T, 1}) * 8;
  return o;
}

mile::Targets targets(const MileConfig& c, int64_t B, int64_t T) {
  const int64_t S = c.bev.size;
  mile::Targets t;
  t.action = torch::rand({B, T, 2}) * 2 - 1;
  t.bev = torch::randint(0, 8, {B, T, S, S}, torch::kInt64);
  t.centre = torch::rand({B, T, 1, S, S});
  t.offset = torch::randn({B, T, 2, S, S});
  t.instance_mask = (torch::rand({B, T, 1, S, S}) > 0.95).to(torch::kFloat32);
  t.image = torch::rand({B, T, 3, c.image.height, c.image.width});
  if (c.supervisesDepth()) t.depth = torch::rand({B, T, 1, c.image.height, c.image.width}) * 40;
  return t;
}

double forwardFlops(mile::MileModel& model, const mile::Observation& obs, const Tensor& action) {
  namespace prof = torch::autograd::profiler;
  torch::NoGradGuard ng;
  prof::enableProfilerLegacy(torch::profiler::impl::ProfilerConfig(
      torch::profiler::impl::ProfilerState::CPU, /*report_input_shapes=*/true,
      /*profile_memory=*/false, /*with_stack=*/false, /*with_flops=*/true));
  model->forward(obs, action);
  const prof::thread_event_lists events = prof::disableProfilerLegacy();
  double flops = 0;
  for (const auto& list : events)
    for (const auto& e : list)
      flops += static_cast<double>(const_cast<prof::LegacyEvent&>(e).flops());
  return flops;
}

}  // namespace

TrainBench benchTrain(const std::string& preset, int steps, int threads,
                      const std::string& precision) {
  // The config checks the value (and names the valid ones).
  const MileConfig c =
      configOf(preset, precision.empty() ? std::vector<std::string>{}
                                         : std::vector<std::string>{"precision=" + precision});
  setThreads(threads);
  torch::manual_seed(0);
  TrainBench r;
  r.preset = preset;
  r.precision = c.precision;
  r.threads = torch::get_num_threads();
  r.batch = c.batch_size;
  r.length = c.sequence.length;
  r.steps = steps;
  mile::MileModel model(c);
  model->train();
  for (const auto& [name, n] : model->parameterCounts())
    if (name == "total") r.parameters = n;
  const mile::Observation obs = observation(c, r.batch, r.length);
  const mile::Targets tg = targets(c, r.batch, r.length);
  torch::optim::AdamW opt(model->parameters(), torch::optim::AdamWOptions(c.optimiser.lr));
  auto step = [&](const std::string& precision) {
    const mile::MileOutput out = [&] {
      const mile::AutocastScope autocast(precision);
      return model->forward(obs, tg.action);
    }();
    const mile::Losses l = mile::mileLosses(c, out, tg);
    opt.zero_grad();
    l.total.backward();
    opt.step();
  };
  // Seconds for `steps` steps after one that pays the allocations.
  auto timed = [&](const std::string& precision) {
    step(precision);
    const auto t0 = clk::now();
    for (int i = 0; i < steps; ++i) step(precision);
    return since(t0);
  };
  if (c.precision != "fp32") r.fp32_samples_per_s = steps * r.batch / timed("fp32");
  const double s = timed(c.precision);
  r.samples_per_s = steps * r.batch / s;
  r.forward_flops = forwardFlops(model, obs, tg.action);
  r.model_flops_per_s = 3.0 * r.forward_flops * steps / s;
  // The baseline: a large float matmul with the same threads.
  const int64_t n = 2048;
  const Tensor a = torch::randn({n, n}), b = torch::randn({n, n});
  Tensor cm = torch::mm(a, b);
  const int reps = 6;
  const auto g0 = clk::now();
  for (int i = 0; i < reps; ++i) cm = torch::mm(a, b);
  r.gemm_flops_per_s = 2.0 * n * n * n * reps / since(g0);
  r.ratio = r.model_flops_per_s / r.gemm_flops_per_s;
  return r;
}

InferBench benchInfer(const std::string& preset, int steps, int threads) {
  const MileConfig c = configOf(preset);
  setThreads(threads);
  torch::manual_seed(0);
  InferBench r;
  r.preset = preset;
  r.threads = torch::get_num_threads();
  r.length = c.sequence.length;
  r.steps = steps;
  mile::MileModel model(c);
  model->eval();
  torch::NoGradGuard ng;
  // Recurrent: one frame in, the state carried.
  const mile::Observation one = observation(c, 1, 1);
  mile::Observation frame = one;
  frame.image = one.image.select(1, 0);
  frame.intrinsics = one.intrinsics;
  frame.extrinsics = one.extrinsics;
  frame.route = one.route.select(1, 0);
  frame.speed = one.speed.select(1, 0);
  mile::MileState state;
  model->step(frame, state);
  auto t0 = clk::now();
  for (int i = 0; i < steps; ++i) model->step(frame, state);
  r.recurrent_hz = steps / since(t0);
  // Reset: for every action the last T frames again, encoded together, and the
  // RSSM run over them from a zero state (no BEV decoding: driving needs none).
  const mile::Observation seq = observation(c, 1, r.length);
  auto reset = [&] {
    const Tensor x = model->encoder(mile::flattenTime(seq));  // (T, embedding)
    if (!model->rssm) return model->policy(x.slice(0, r.length - 1));
    Tensor h = x.new_zeros({1, c.rssm.hidden}), s = x.new_zeros({1, c.rssm.state});
    Tensor a = x.new_zeros({1, 2});
    for (int t = 0; t < r.length; ++t) {
      h = model->rssm->transition(h, s, a);
      s = model->rssm->posterior(h, x.slice(0, t, t + 1)).mu;
      a = model->policy(torch::cat({h, s}, -1));
    }
    return a;
  };
  reset();
  const int reset_steps = std::max(3, steps / 5);
  t0 = clk::now();
  for (int i = 0; i < reset_steps; ++i) reset();
  r.reset_hz = reset_steps / since(t0);
  r.speedup = r.recurrent_hz / r.reset_hz;
  return r;
}

}  // namespace dt
