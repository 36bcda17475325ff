#include "eval/bev_iou.h"

#include "world/bev.h"

namespace dt {

BevIou::BevIou()
    : inter(bevScoredClasses().size(), 0),
      uni(bevScoredClasses().size(), 0),
      inter_imagined(bevScoredClasses().size(), 0),
      uni_imagined(bevScoredClasses().size(), 0) {}

void BevIou::add(const BevIou& o) {
  for (size_t k = 0; k < inter.size(); ++k) {
    inter[k] += o.inter[k];
    uni[k] += o.uni[k];
    inter_imagined[k] += o.inter_imagined[k];
    uni_imagined[k] += o.uni_imagined[k];
  }
  ticks += o.ticks;
  imagined_ticks += o.imagined_ticks;
}

std::vector<double> BevIou::iou(bool imagined_only) const {
  const auto& i = imagined_only ? inter_imagined : inter;
  const auto& u = imagined_only ? uni_imagined : uni;
  std::vector<double> out;
  for (size_t k = 0; k < i.size(); ++k) out.push_back(u[k] > 0 ? i[k] / u[k] : 0.0);
  return out;
}

struct BevIouSink::Impl {
  Agent& agent;
  BevRenderer bev;
  BevIou r;
  Impl(const TownPtr& t, Agent& a) : agent(a), bev(t) {}
};

BevIouSink::BevIouSink(const TownPtr& town, Agent& agent)
    : impl_(std::make_unique<Impl>(town, agent)) {
  agent.keepView();
}

BevIouSink::~BevIouSink() = default;

const BevIou& BevIouSink::result() const { return impl_->r; }

void BevIouSink::tick(const World& world, int ego, const VehicleControl&) {
  Impl& d = *impl_;
  const AgentView* v = d.agent.belief();
  if (!v || v->bev_size <= 0) return;
  const int S = v->bev_size;
  const std::vector<uint8_t> gt =
      bevClassMap(d.bev.label(world.snapshot(), poseOf(world.actor(ego)), ego), S);
  const auto& classes = bevScoredClasses();
  for (size_t k = 0; k < classes.size(); ++k) {
    double in = 0, un = 0;
    for (size_t i = 0; i < gt.size(); ++i) {
      const bool p = v->bev_classes[i] == classes[k], g = gt[i] == classes[k];
      in += p && g;
      un += p || g;
    }
    d.r.inter[k] += in;
    d.r.uni[k] += un;
    if (v->imagined) d.r.inter_imagined[k] += in, d.r.uni_imagined[k] += un;
  }
  ++d.r.ticks;
  if (v->imagined) ++d.r.imagined_ticks;
}

}  // namespace dt
