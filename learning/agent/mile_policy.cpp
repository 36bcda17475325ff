#include "learning/agent/mile_policy.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <filesystem>
#include <sstream>

#include "agents/route_cursor.h"
#include "agents/world_model.h"
#include "learning/config/mile_config.h"
#include "learning/data/sequences.h"
#include "learning/model/mile_model.h"
#include "learning/run_model.h"
#include "world/bev.h"
#include "world/render/renderer.h"
#include "world/render/version.h"
#include "world/rig.h"
#include "world/util/input_error.h"

namespace dt {

namespace fs = std::filesystem;
using mile::Tensor;

MileSpec parseMileSpec(const std::string& spec) {
  if (spec.rfind("mile:", 0) != 0) throw InputError("'" + spec + "' is not a mile: agent");
  MileSpec m;
  m.spec = spec;
  const std::string rest = spec.substr(5);
  const size_t q = rest.find('?');
  m.checkpoint = rest.substr(0, q);
  if (q != std::string::npos) {
    std::stringstream ss(rest.substr(q + 1));
    std::string kv;
    while (std::getline(ss, kv, '&')) {
      const size_t eq = kv.find('=');
      const std::string k = kv.substr(0, eq), v = eq == std::string::npos ? "" : kv.substr(eq + 1);
      if (k == "mode") {
        if (v != "recurrent" && v != "reset")
          throw InputError("--agent " + spec + ": mode '" + v + "'; valid: recurrent, reset");
        m.mode = v;
      } else if (k == "imagine") {
        char* end = nullptr;
        m.imagine = std::strtod(v.c_str(), &end);
        if (v.empty() || *end != '\0' || !(m.imagine >= 0 && m.imagine <= 0.6))
          throw InputError("--agent " + spec + ": imagine '" + v +
                           "'; valid: a number in [0, 0.6]");
      } else {
        throw InputError("--agent " + spec + ": unknown option '" + k + "'; valid: mode, imagine");
      }
    }
  }
  if (m.mode == "reset" && m.imagine > 0)
    throw InputError(
        "--agent " + spec +
        ": imagine needs mode=recurrent (a reset step keeps no state to imagine from)");
  const fs::path run = fs::path(m.checkpoint).parent_path().parent_path();
  for (const fs::path& f : {fs::path(m.checkpoint), run / "config.yaml", run / "dataset.json"})
    if (!fs::is_regular_file(f))
      throw InputError("--agent " + spec + ": " + f.string() +
                       " does not exist (give RUN/checkpoints/last.pt of a `dreamtown train` run)");
  return m;
}

struct MileDriver::Impl {
  MileSpec spec;
  MileConfig cfg;
  mile::MileModel model{nullptr};
  Rig rig;
  double model_hz = 5;
  Tensor K, E;  // (1, N, 3, 3) at the model's image size, (1, N, 4, 4)
};

namespace {

class MilePolicy : public Agent, public WorldModel {
 public:
  MilePolicy(MileDriver::Impl& d, const TownPtr& town, const Route& route)
      : d_(d), town_(town), cursor_(route, *town) {}
  std::string name() const override { return d_.spec.spec; }

  // The world model (agents/world_model.h): the RSSM's prior rolled from the
  // belief of the last model step on given actions, each state's mean decoded.
  WorldModel* worldModel() override {
    return d_.model->rssm && d_.model->bev_decoder ? this : nullptr;
  }
  double modelHz() const override { return d_.model_hz; }
  int bevSize() const override {
    if (bev_size_ == 0) {
      torch::NoGradGuard ng;
      const int64_t L = d_.cfg.rssm.hidden + d_.cfg.rssm.state;
      bev_size_ = static_cast<int>(d_.model->decodeBev(torch::zeros({1, L})).logits.size(-1));
    }
    return bev_size_;
  }
  bool stepped() const override { return stepped_; }
  std::vector<ClassMap> imagine(const std::vector<ModelAction>& actions) override {
    torch::NoGradGuard ng;
    auto [h, s] = nextBelief();
    std::vector<Tensor> latents;
    for (const ModelAction& a : actions) {
      h = d_.model->rssm->transition(h, s, actionTensor(a.acceleration, a.steering));
      s = d_.model->rssm->prior(h).mu;
      latents.push_back(torch::cat({h, s}, -1));
    }
    std::vector<ClassMap> out;
    instances_.clear();
    if (latents.empty()) return out;
    const auto bev = d_.model->decodeBev(torch::cat(latents, 0));
    const Tensor cls = bev.logits.argmax(1).to(torch::kUInt8).contiguous();  // (T, S, S)
    const Tensor centre = bev.centre.to(torch::kFloat32).contiguous();       // (T, 1, S, S)
    const Tensor offset = bev.offset.to(torch::kFloat32).contiguous();       // (T, 2, S, S)
    for (int64_t t = 0; t < cls.size(0); ++t) {
      const Tensor m = cls[t], c = centre[t], o = offset[t];
      out.emplace_back(m.data_ptr<uint8_t>(), m.data_ptr<uint8_t>() + m.numel());
      instances_.push_back(
          {std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel()),
           std::vector<float>(o.data_ptr<float>(), o.data_ptr<float>() + o.numel())});
    }
    return out;
  }
  std::vector<Instances> imaginedInstances() const override { return instances_; }
  std::vector<ModelAction> plan(int steps) override {
    torch::NoGradGuard ng;
    auto [h, s] = nextBelief();
    std::vector<ModelAction> out;
    for (int k = 0; k < steps; ++k) {
      const Tensor a = d_.model->act(torch::cat({h, s}, -1), state_.read);
      const Tensor c = a.reshape({-1}).to(torch::kDouble);
      out.push_back(
          {std::clamp(c[0].item<double>(), -1.0, 1.0), std::clamp(c[1].item<double>(), -1.0, 1.0)});
      h = d_.model->rssm->transition(h, s, a);
      s = d_.model->rssm->prior(h).mu;
    }
    return out;
  }
  void keepView() override { keep_view_ = true; }
  const AgentView* belief() const override { return keep_view_ ? &view_ : nullptr; }

  VehicleControl act(const World& world, int vehicle) override {
    const ActorState& ego = world.actor(vehicle);
    cursor_.update(Vec2(ego.position[0], ego.position[1]));
    const int stride = ticksPerModelStep(world.config().tick_s, d_.model_hz);
    stepped_ = ticks_++ % stride == 0;
    if (!stepped_) return last_;
    torch::NoGradGuard ng;
    const int window = std::max(1, static_cast<int>(std::lround(2.0 * d_.model_hz)));
    const int observed =
        std::max(1, static_cast<int>(std::ceil((1.0 - d_.spec.imagine) * window - 1e-9)));
    const bool imagine = steps_ > 0 && d_.model->rssm &&
                         static_cast<int>(steps_ % static_cast<uint64_t>(window)) >= observed;
    ++steps_;
    Tensor a;
    if (imagine) {
      a = d_.model->imagineStep(state_);
    } else {
      const mile::Observation o = observe(world, vehicle, ego);
      if (d_.spec.mode == "recurrent" || !d_.model->rssm) {
        a = d_.model->step(o, state_);
      } else {
        history_.push_back(o);
        actions_.push_back(torch::zeros({1, 2}));
        if (static_cast<int>(history_.size()) > d_.cfg.sequence.length) history_.pop_front();
        a = resetStep();
      }
    }
    if (keep_view_ && d_.model->bev_decoder && state_.h.defined()) {
      const Tensor cls = d_.model->decodeBev(torch::cat({state_.h, state_.s}, -1))
                             .logits.argmax(1)[0]
                             .to(torch::kUInt8)
                             .contiguous();
      view_.bev_size = static_cast<int>(cls.size(0));
      view_.bev_classes.assign(cls.data_ptr<uint8_t>(), cls.data_ptr<uint8_t>() + cls.numel());
      view_.imagined = imagine;
      if (d_.model->rssm) updateFutures();
    }
    const Tensor c = a.reshape({-1}).to(torch::kDouble);
    double acc = c[0].item<double>(), steer = c[1].item<double>();
    if (!std::isfinite(acc) || !std::isfinite(steer)) acc = -1, steer = 0;  // brake on NaN
    last_ = VehicleControl::fromAction(acc, steer).clamped();
    return last_;
  }

  // The transition reads what moved the car (as ego/applied_action in
  // training): the control of a model step's tick replaces the policy's own.
  void drove(const VehicleControl& c) override {
    if (!stepped_) return;
    const Tensor a =
        torch::tensor({static_cast<float>(c.acceleration()), static_cast<float>(c.steer)})
            .reshape({1, 2});
    if (state_.action.defined()) state_.action = a;  // recurrent (and imagination)
    if (!actions_.empty()) actions_.back() = a;      // reset
  }

 private:
  mile::Observation observe(const World& world, int vehicle, const ActorState& ego) {
    const std::vector<CameraImage> images = sharedRenderer(town_).render(
        world, vehicle, d_.rig, world.config().weather, world.tickIndex());
    const int H = d_.cfg.image.height, W = d_.cfg.image.width;
    const int64_t N = static_cast<int64_t>(images.size());
    mile::Observation o;
    o.image = torch::empty({1, N, 3, H, W});
    for (int64_t c = 0; c < N; ++c) {
      const CameraImage& im = images[static_cast<size_t>(c)];
      modelImage(im.rgb.data(), im.height, im.width, H, W,
                 o.image.data_ptr<float>() + c * 3 * H * W);
    }
    o.intrinsics = d_.K;
    o.extrinsics = d_.E;
    const std::vector<uint8_t> route = renderRouteMap(cursor_.mapPoints(), poseOf(ego));
    o.route = torch::from_blob(const_cast<uint8_t*>(route.data()), {1, 1, kRouteSize, kRouteSize},
                               torch::kUInt8)
                  .to(torch::kFloat32)
                  .div(255.0);
    o.speed = torch::full({1, 1}, static_cast<float>(ego.speed));
    return o;
  }

  // Every imagination.steps model steps, roll several futures that long out of
  // the current state; until the next roll-out, the view shows each future's
  // prediction for the present step.
  void updateFutures() {
    const int steps = std::max(1, d_.cfg.imagination.steps);
    if (future_step_ > 0) {
      view_.futures.clear();
      for (const auto& sample : futures_)
        view_.futures.push_back(sample[static_cast<size_t>(future_step_ - 1)]);
      view_.future_age_s = future_step_ / d_.model_hz;
    }
    if (future_step_ == 0 || future_step_ >= steps) {
      const mile::Imagination im = d_.model->imagine(
          state_.h, state_.s, steps, std::max(1, d_.cfg.imagination.samples), state_.read);
      const Tensor cls = im.bev.logits.argmax(3)[0].to(torch::kUInt8).contiguous();  // (S, T, H, W)
      futures_.assign(static_cast<size_t>(cls.size(0)), {});
      for (int64_t k = 0; k < cls.size(0); ++k)
        for (int64_t t = 0; t < cls.size(1); ++t) {
          const Tensor m = cls[k][t];
          futures_[static_cast<size_t>(k)].emplace_back(m.data_ptr<uint8_t>(),
                                                        m.data_ptr<uint8_t>() + m.numel());
        }
      future_step_ = 0;
    }
    ++future_step_;
  }

  // The RSSM from a zero state over the last T observations and the actions
  // taken after each: the deployment that needs no memory between steps.
  Tensor resetStep() {
    const int64_t T = static_cast<int64_t>(history_.size());
    mile::Observation seq;
    std::vector<Tensor> im, rt, sp, ac;
    for (const auto& o : history_)
      im.push_back(o.image), rt.push_back(o.route), sp.push_back(o.speed);
    const size_t first = actions_.size() - static_cast<size_t>(T);
    for (size_t i = first; i < actions_.size(); ++i) ac.push_back(actions_[i]);
    seq.image = torch::stack(im, 1);
    seq.route = torch::stack(rt, 1);
    seq.speed = torch::stack(sp, 1);
    seq.intrinsics = d_.K;
    seq.extrinsics = d_.E;
    const mile::MileOutput out = d_.model->forward(seq, torch::stack(ac, 1));
    const Tensor a = out.action.select(1, T - 1);
    state_.h = out.h.select(1, T - 1);  // for the view only: the next step starts afresh
    state_.s = out.s.select(1, T - 1);
    state_.x = out.x.select(1, T - 1);
    state_.read = mile::stepOf(out.read, T - 1);
    actions_.back() = a;
    while (actions_.size() > static_cast<size_t>(d_.cfg.sequence.length)) actions_.pop_front();
    return a;
  }

  static Tensor actionTensor(double acceleration, double steering) {
    return torch::tensor({static_cast<float>(acceleration), static_cast<float>(steering)})
        .reshape({1, 2});
  }
  // The belief one model step on from the last one, imagined: the prior after
  // the control the car drives until the next step (the one applied).
  std::pair<Tensor, Tensor> nextBelief() const {
    if (!state_.h.defined())
      throw std::logic_error("MilePolicy::imagine: the model has not stepped yet");
    const Tensor h = d_.model->rssm->transition(state_.h, state_.s,
                                                actionTensor(last_.acceleration(), last_.steer));
    return {h, d_.model->rssm->prior(h).mu};
  }

  MileDriver::Impl& d_;
  TownPtr town_;
  RouteCursor cursor_;
  mile::MileState state_;
  std::deque<mile::Observation> history_;
  std::deque<Tensor> actions_;  // reset mode: the action chosen after each observation
  uint64_t ticks_ = 0, steps_ = 0;
  bool stepped_ = false;  // this tick's act() ran the model
  VehicleControl last_;
  std::vector<Instances> instances_;  // of the last imagine()
  bool keep_view_ = false;
  AgentView view_;
  std::vector<std::vector<std::vector<uint8_t>>> futures_;  // [sample][step] class maps
  int future_step_ = 0;  // model steps since the last roll-out; 0 before the first
  mutable int bev_size_ = 0;
};

}  // namespace

MileDriver::MileDriver(const MileSpec& spec) : impl_(std::make_unique<Impl>()) {
  Impl& d = *impl_;
  d.spec = spec;
  const mile::RunModel run = mile::loadRunModel(spec.checkpoint);
  d.cfg = run.cfg;
  d.model = run.model;
  d.rig = loadRig(run.rig);
  d.model_hz = d.cfg.sequence.frequency_hz;
  if (std::find(run.renderer_versions.begin(), run.renderer_versions.end(), kRendererVersion) ==
      run.renderer_versions.end())
    spdlog::warn(
        "{}: learnt from images of renderer version {}, and this build renders version {} "
        "(world/render/version.h): its scores here are not those of its own look",
        spec.checkpoint, run.renderer_versions.empty() ? 0 : run.renderer_versions.front(),
        kRendererVersion);
  std::vector<Tensor> K, E;
  for (const CameraSpec& cam : d.rig.cameras) {
    const Eigen::Matrix3d k = cam.intrinsics();
    const Eigen::Matrix4d e = cam.extrinsics();
    float kf[9], ef[16];
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) kf[r * 3 + c] = static_cast<float>(k(r, c));
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) ef[r * 4 + c] = static_cast<float>(e(r, c));
    scaleIntrinsics(kf, double(d.cfg.image.width) / cam.width,
                    double(d.cfg.image.height) / cam.height);
    K.push_back(torch::from_blob(kf, {3, 3}, torch::kFloat32).clone());
    E.push_back(torch::from_blob(ef, {4, 4}, torch::kFloat32).clone());
  }
  d.K = torch::stack(K).unsqueeze(0);
  d.E = torch::stack(E).unsqueeze(0);
}

MileDriver::~MileDriver() = default;

std::unique_ptr<Agent> MileDriver::agent(const TownPtr& town, const Route& route) {
  return std::make_unique<MilePolicy>(*impl_, town, route);
}

const MileSpec& MileDriver::spec() const { return impl_->spec; }

}  // namespace dt
