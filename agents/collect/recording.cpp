#include "agents/collect/recording.h"

#include <nlohmann/json.hpp>

#include "world/render/version.h"
#include "world/rig.h"

namespace dt {

CleaningRule cleaningRuleOf(const CollectOptions& o) {
  CleaningRule rule;
  rule.min_usable_s = o.min_usable_s;
  if (!o.learner.empty())
    rule.before_violation_s = 0;  // the learner's violations, the expert's labels
  return rule;
}

Recording::Recording(const Context& cx, std::string file_path, int vehicle, const std::string& role,
                     int route_index, const Route& route)
    : path(std::move(file_path)),
      id(vehicle),
      hz(cx.hz),
      rule(cleaningRuleOf(cx.o)),
      mon(cx.sc.world().town(), route),
      rew(cx.sc.world().town(), route, mon),
      out(path),
      rec(out, cx.renderer, cx.bev, cx.rig, route, mon, rew) {
  out.attribute("town", cx.ep.town);
  out.attribute("weather", cx.ep.weather);
  out.attribute("seed", static_cast<int64_t>(cx.o.seed));
  out.attribute("episode", static_cast<int64_t>(cx.ep.index));
  out.attribute("route_seed", static_cast<int64_t>(cx.ep.spec.route_seed));
  out.attribute("rig", cx.rig.name);
  out.attribute("planner", cx.o.planner);
  out.attribute("hz", cx.hz);
  out.attribute("dreamtown_version", std::string(DT_VERSION));
  out.attribute("schema_version", static_cast<int64_t>(kEpisodeSchemaVersion));
  out.attribute("renderer_version", static_cast<int64_t>(kRendererVersion));
  out.attribute("traffic_vehicles", static_cast<int64_t>(cx.sc.trafficVehicles()));
  out.attribute("walkers", static_cast<int64_t>(cx.ep.spec.walkers));
  out.attribute("parked_cars", static_cast<int64_t>(cx.sc.parkedCars()));
  out.attribute("role", role);
  out.attribute("vehicle", static_cast<int64_t>(vehicle));
  out.attribute("vehicle_route", static_cast<int64_t>(route_index));
}

void Recording::begin(const World& w, int) {
  mon.begin(w, id);
  rew.begin(w, id);
  rec.begin(w, id);
}

void Recording::tick(const World& w, int, const VehicleControl&) {
  const VehicleControl c = w.actor(id).control;
  mon.tick(w, id, c);
  rew.tick(w, id, c);
  rec.tick(w, id, c);
}

Cleaning Recording::close() {
  rec.finish();
  out.attribute("end_reason", endReason());
  std::vector<Infraction> own;
  const auto& all = mon.log().infractions;
  for (size_t i = first_infraction; i < all.size(); ++i) {
    own.push_back(all[i]);
    own.back().t -= t0_s;
  }
  const Cleaning clean = cleanEpisode(rec.frames(), hz, own, endReason(), rule);
  out.constant("usable", Dtype::U8, {clean.usable.size()}, clean.usable.data());
  nlohmann::json dropped = nlohmann::json::array();
  for (const DroppedSpan& d : clean.dropped)
    dropped.push_back({{"from", d.from}, {"to", d.to}, {"reason", d.reason}});
  out.attribute("dropped", dropped.dump());
  out.attribute("discarded", clean.discarded);
  out.finish();
  return clean;
}

}  // namespace dt
