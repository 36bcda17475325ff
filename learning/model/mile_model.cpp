#include "learning/model/mile_model.h"

#include "learning/data/sequences.h"
#include "world/bev.h"

namespace dt::mile {

namespace {

// (B, T, ...) -> (B T, ...).
Tensor frames(const Tensor& x) { return x.flatten(0, 1); }
// (B T, ...) -> (B, T, ...).
Tensor unframe(const Tensor& x, int64_t B) {
  std::vector<int64_t> shape{B, x.size(0) / B};
  for (int64_t d = 1; d < x.dim(); ++d) shape.push_back(x.size(d));
  return x.view(shape);
}

BevPrediction unframe(const BevPrediction& p, int64_t B) {
  return {unframe(p.logits, B), unframe(p.centre, B), unframe(p.offset, B)};
}

// The not-MILE heads on feature maps: 3x3 conv, LeakyReLU, 1x1 conv to class logits.
torch::nn::Sequential classHead(int features, int classes) {
  return torch::nn::Sequential(
      torch::nn::Conv2d(torch::nn::Conv2dOptions(features, features, 3).padding(1)),
      torch::nn::LeakyReLU(torch::nn::LeakyReLUOptions().negative_slope(0.01)),
      torch::nn::Conv2d(torch::nn::Conv2dOptions(features, classes, 1)));
}

}  // namespace

Observation flattenTime(const Observation& obs) {
  const int64_t T = obs.image.size(1);
  const auto geometry = [&](const Tensor& g) {
    // (B, N, r, c): one per sequence; (B, T, N, r, c): one per frame.
    if (g.dim() == 4) return frames(g.unsqueeze(1).expand({g.size(0), T, -1, -1, -1}));
    return frames(g);
  };
  return {frames(obs.image), geometry(obs.intrinsics), geometry(obs.extrinsics), frames(obs.route),
          frames(obs.speed)};
}

Observation frameOf(const Observation& obs, int64_t t) {
  const auto geometry = [t](const Tensor& g) { return g.dim() == 5 ? g.select(1, t) : g; };
  return {obs.image.select(1, t), geometry(obs.intrinsics), geometry(obs.extrinsics),
          obs.route.select(1, t), obs.speed.select(1, t)};
}

MileModelImpl::MileModelImpl(const MileConfig& c) : config_(c) {
  encoder = register_module("encoder", ObservationEncoder(c));
  if (c.hasRssm()) rssm = register_module("rssm", Rssm(c));
  const int latent = c.stateSize();
  if (c.hasBevDecoder())
    bev_decoder = register_module(
        "bev_decoder",
        StyleDecoder(latent, c.bev_decoder.widths, c.bev_decoder.constant_size,
                     c.bev_decoder.constant_size, std::vector<int>{kBevClasses, 1, 2}));
  if (c.hasImageDecoder()) {
    const int up = 1 << (c.image_decoder.widths.size() - 1);
    image_decoder = register_module(
        "image_decoder", StyleDecoder(latent, c.image_decoder.widths, c.image.height / up,
                                      c.image.width / up, std::vector<int>{3}));
  }
  policy = register_module("policy", Policy(c.policyInputSize(), c.policy.widths));
  if (c.supervisesLifted()) {
    lifted_head = register_module("lifted_head", classHead(c.encoder.features, kBevClasses));
  }
  if (c.supervisesCamera()) {
    camera_head = register_module("camera_head", classHead(c.encoder.features, kCameraClasses));
  }
  if (c.supervisesGap()) {
    gap_head = register_module(
        "gap_head", torch::nn::Sequential(
                        torch::nn::Linear(c.policyInputSize(), 256),
                        torch::nn::LeakyReLU(torch::nn::LeakyReLUOptions().negative_slope(0.01)),
                        torch::nn::Linear(256, 2)));
  }
}

Tensor MileModelImpl::policyInput(const Tensor& latent, const Tensor& read) const {
  if (!config_.readsEmbedding() && !config_.readsLifted()) return latent;
  TORCH_CHECK(read.defined(),
              "policy.reads_embedding/reads_lifted: the policy needs the observation's read");
  return torch::cat({latent, read}, -1);
}

Tensor MileModelImpl::act(const Tensor& latent, const Tensor& read) {
  return policy(policyInput(latent, read));
}

Tensor MileModelImpl::policyRead(const Tensor& x, const Tensor& lifted_logits) const {
  std::vector<Tensor> parts;
  if (config_.readsEmbedding()) parts.push_back(x);
  if (config_.readsLifted()) {
    TORCH_CHECK(lifted_logits.defined(),
                "policy.reads_lifted: the lifted head's logits are needed");
    // Any leading dimensions: (..., classes, G, G) -> (..., R).
    std::vector<int64_t> shape = lifted_logits.sizes().slice(0, lifted_logits.dim() - 3).vec();
    shape.push_back(MileConfig::liftedReadSize());
    parts.push_back(liftedRead(lifted_logits.flatten(0, lifted_logits.dim() - 4)).view(shape));
  }
  if (parts.empty()) return {};
  return parts.size() == 1 ? parts[0] : torch::cat(parts, -1);
}

Tensor MileModelImpl::liftedRead(const Tensor& lifted_logits) const {
  const MileConfig::CellWindow w = config_.liftedReadWindow();
  const Tensor p =
      torch::softmax(lifted_logits.detach().to(torch::kFloat), 1)
          .index_select(
              1, torch::tensor(
                     {int64_t{kBevVehicle}, int64_t{kBevPedestrian}, int64_t{kBevRed}},
                     torch::TensorOptions().dtype(torch::kLong).device(lifted_logits.device())))
          .slice(2, w.row0, w.row1)
          .slice(3, w.col0, w.col1);
  return std::get<0>(torch::adaptive_max_pool2d(
                         p, {MileConfig::kLiftedReadRows, MileConfig::kLiftedReadCols}))
      .flatten(1);
}

BevPrediction MileModelImpl::decodeBev(const Tensor& latent) {
  auto out = bev_decoder(latent);
  return {out[0], torch::sigmoid(out[1]), out[2]};
}

MileOutput MileModelImpl::forward(const Observation& obs, const Tensor& action) {
  const int64_t B = obs.image.size(0), T = obs.image.size(1);
  MileOutput out;
  Tensor depth, grid, feat;
  const Tensor x = unframe(
      encoder->forward(flattenTime(obs), lifted_head ? &grid : nullptr,
                       config_.supervisesDepth() ? &depth : nullptr, camera_head ? &feat : nullptr),
      B);  // (B, T, embedding)
  if (depth.defined()) out.depth = unframe(depth, B);
  if (camera_head) {
    const Tensor logits = camera_head->forward(feat.flatten(0, 1));  // (M N, K, Hf, Wf)
    out.camera = unframe(
        logits.view({feat.size(0), feat.size(1), logits.size(1), logits.size(2), logits.size(3)}),
        B);
  }
  if (lifted_head) out.lifted = unframe(lifted_head->forward(grid), B);
  out.x = x;
  out.read = policyRead(x, out.lifted);
  Tensor latent;
  std::vector<Tensor> own;  // rssm.own_actions: the policy's output at each step
  if (!rssm) {
    latent = x;
  } else {
    const auto& r = config_.rssm;
    Tensor h = x.new_zeros({B, r.hidden}), s = x.new_zeros({B, r.state});
    Tensor a = x.new_zeros({B, 2});
    std::vector<Tensor> hs, ss, prior_mu, prior_sigma, post_mu, post_sigma;
    const bool dropout = is_training() && !config_.ablation.no_kl && r.observation_dropout > 0;
    for (int64_t t = 0; t < T; ++t) {
      h = rssm->transition(h, s, a);
      const Gaussian prior = rssm->prior(h);
      const Gaussian post = rssm->posterior(h, x.select(1, t));
      // One draw for the whole batch, as MILE; the first frame always observes.
      if (dropout && t > 0 && torch::rand({1}).item<double>() < r.observation_dropout)
        s = prior.sample();
      else
        s = is_training() ? post.sample() : post.mu;
      hs.push_back(h);
      ss.push_back(s);
      prior_mu.push_back(prior.mu);
      prior_sigma.push_back(prior.sigma);
      post_mu.push_back(post.mu);
      post_sigma.push_back(post.sigma);
      if (r.own_actions) {
        own.push_back(act(torch::cat({h, s}, -1), stepOf(out.read, t)));
        a = own.back().detach();
      } else {
        a = action.select(1, t);
      }
    }
    out.h = torch::stack(hs, 1);
    out.s = torch::stack(ss, 1);
    out.prior = {torch::stack(prior_mu, 1), torch::stack(prior_sigma, 1)};
    out.post = {torch::stack(post_mu, 1), torch::stack(post_sigma, 1)};
    latent = torch::cat({out.h, out.s}, -1);
  }
  out.action = own.empty() ? act(latent, out.read) : torch::stack(own, 1);
  if (gap_head) {
    const Tensor g = gap_head->forward(policyInput(latent, out.read));
    out.obstacle_logit = g.select(-1, 0);
    out.gap = torch::sigmoid(g.select(-1, 1));
  }
  if (bev_decoder) out.bev = unframe(decodeBev(frames(latent)), B);
  if (image_decoder) out.image = torch::sigmoid(unframe(image_decoder(frames(latent))[0], B));
  return out;
}

Tensor MileModelImpl::step(const Observation& obs, MileState& state) {
  Tensor grid;
  const Tensor x = encoder->forward(obs, config_.readsLifted() ? &grid : nullptr);
  const int64_t B = x.size(0);
  if (!rssm) return policy(x);
  if (!state.h.defined()) {
    state.h = x.new_zeros({B, config_.rssm.hidden});
    state.s = x.new_zeros({B, config_.rssm.state});
    state.action = x.new_zeros({B, 2});
  }
  state.h = rssm->transition(state.h, state.s, state.action);
  const Gaussian post = rssm->posterior(state.h, x);
  state.s = is_training() ? post.sample() : post.mu;
  state.x = x;
  state.read = policyRead(x, grid.defined() ? lifted_head->forward(grid) : grid);
  state.action = act(torch::cat({state.h, state.s}, -1), state.read);
  return state.action;
}

Tensor MileModelImpl::imagineStep(MileState& state) {
  if (!rssm || !state.h.defined())
    throw std::logic_error("imagineStep needs the RSSM and a state from step()");
  state.h = rssm->transition(state.h, state.s, state.action);
  state.s = rssm->prior(state.h).mu;
  state.action = act(torch::cat({state.h, state.s}, -1), state.read);
  return state.action;
}

Imagination MileModelImpl::imagine(const Tensor& h0, const Tensor& s0, int steps, int samples,
                                   const Tensor& read0) {
  TORCH_CHECK(rssm, "imagination needs the RSSM (not with single_frame)");
  const int64_t B = h0.size(0);
  Tensor h = h0.repeat_interleave(samples, 0), s = s0.repeat_interleave(samples, 0);
  const Tensor read = read0.defined() ? read0.repeat_interleave(samples, 0) : read0;
  std::vector<Tensor> hs, ss, as;
  for (int i = 0; i < steps; ++i) {
    const Tensor a = act(torch::cat({h, s}, -1), read);
    h = rssm->transition(h, s, a);
    s = rssm->prior(h).sample();
    hs.push_back(h);
    ss.push_back(s);
    as.push_back(a);
  }
  Imagination out;
  if (steps == 0) return out;
  const auto shape = [&](const Tensor& x) {
    std::vector<int64_t> d{B, samples, steps};
    for (int64_t k = 2; k < x.dim(); ++k) d.push_back(x.size(k));
    return x.reshape(d);
  };
  out.action = shape(torch::stack(as, 1));
  if (bev_decoder) {
    const Tensor latent = torch::cat({torch::stack(hs, 1), torch::stack(ss, 1)}, -1);
    const BevPrediction p = decodeBev(latent.flatten(0, 1));  // (B samples steps, ...)
    const auto back = [&](const Tensor& x) {
      std::vector<int64_t> d{B, samples, steps};
      for (int64_t k = 1; k < x.dim(); ++k) d.push_back(x.size(k));
      return x.view(d);
    };
    out.bev = {back(p.logits), back(p.centre), back(p.offset)};
  }
  return out;
}

Imagination MileModelImpl::imagineWith(const Tensor& h0, const Tensor& s0, const Tensor& actions) {
  TORCH_CHECK(rssm, "imagination needs the RSSM (not with single_frame)");
  const int64_t B = h0.size(0), steps = actions.size(1);
  Tensor h = h0, s = s0;
  std::vector<Tensor> latents;
  for (int64_t i = 0; i < steps; ++i) {
    h = rssm->transition(h, s, actions.select(1, i));
    s = rssm->prior(h).mu;
    latents.push_back(torch::cat({h, s}, -1));
  }
  Imagination out;
  if (steps == 0) return out;
  out.action = actions.unsqueeze(1);  // (B, 1, steps, 2)
  if (bev_decoder) {
    const BevPrediction p = decodeBev(torch::stack(latents, 1).flatten(0, 1));
    const auto back = [&](const Tensor& x) {
      std::vector<int64_t> d{B, 1, steps};
      for (int64_t k = 1; k < x.dim(); ++k) d.push_back(x.size(k));
      return x.view(d);
    };
    out.bev = {back(p.logits), back(p.centre), back(p.offset)};
  }
  return out;
}

std::vector<std::pair<std::string, int64_t>> MileModelImpl::parameterCounts() const {
  std::vector<std::pair<std::string, int64_t>> n;
  const auto& e = *encoder;
  int64_t image_depth = 0;
  if (e.image->depth)
    image_depth = parameterCount(*e.image->depth) + parameterCount(*e.image->depth_head);
  n.emplace_back("encoder.image_backbone", parameterCount(*e.image->backbone));
  n.emplace_back("encoder.feature_aggregation", parameterCount(*e.image->features));
  n.emplace_back("encoder.depth", image_depth);
  n.emplace_back("encoder.route", parameterCount(*e.route));
  n.emplace_back("encoder.speed", parameterCount(*e.speed));
  n.emplace_back("encoder.compress",
                 parameterCount(*e.compress) + (e.project ? parameterCount(*e.project) : 0));
  n.emplace_back("encoder", parameterCount(e));
  if (rssm) {
    n.emplace_back("posterior", parameterCount(*rssm->posterior_head));
    n.emplace_back("prior", parameterCount(*rssm->prior_head));
    n.emplace_back("recurrent", parameterCount(*rssm->action_layer) +
                                    parameterCount(*rssm->pre_gru) + parameterCount(*rssm->gru));
  }
  if (bev_decoder) n.emplace_back("bev_decoder", parameterCount(*bev_decoder));
  if (image_decoder) n.emplace_back("image_decoder", parameterCount(*image_decoder));
  n.emplace_back("policy", parameterCount(*policy));
  if (lifted_head) n.emplace_back("lifted_head", parameterCount(*lifted_head));
  if (camera_head) n.emplace_back("camera_head", parameterCount(*camera_head));
  if (gap_head) n.emplace_back("gap_head", parameterCount(*gap_head));
  n.emplace_back("total", parameterCount(*this));
  return n;
}

}  // namespace dt::mile
