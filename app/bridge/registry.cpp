#include "app/bridge/registry.h"

#include <cstdio>
#include <map>

#include "eval/suites.h"
#include "learning/config/mile_config.h"
#include "planners/motion.h"
#include "world/rig.h"
#include "world/towns/town_catalog.h"
#include "world/vehicle.h"
#include "world/weather.h"

namespace dt::app {

using nlohmann::json;

const std::vector<std::string>& registryNames() {
  static const std::vector<std::string> names{"towns",      "weathers", "styles",
                                              "blueprints", "rigs",     "planners",
                                              "agents",     "suites",   "presets"};
  return names;
}

json registryItems(const std::string& what) {
  json items = json::array();
  if (what == "towns") {
    for (const auto& t : namedTowns())
      items.push_back({{"name", t.name},
                       {"split", t.split},
                       {"description", t.description + " (style " + t.style + ")"}});
  } else if (what == "weathers") {
    for (const auto& w : weatherPresets())
      items.push_back({{"name", w.name}, {"split", w.split}, {"description", w.description}});
  } else if (what == "styles") {
    for (const auto& s : townStyles())
      items.push_back({{"name", s.name}, {"split", nullptr}, {"description", s.description}});
  } else if (what == "suites") {
    for (const auto& su : builtinSuites()) {
      // The towns' split: train*, test* and mile (held-out towns); none for smoke or the grid.
      const json split = su.name.rfind("train", 0) == 0                       ? json("train")
                         : su.name.rfind("test", 0) == 0 || su.name == "mile" ? json("test")
                                                                              : json(nullptr);
      items.push_back({{"name", su.name}, {"split", split}, {"description", su.description}});
    }
  } else if (what == "agents") {
    for (const auto& p : motionPlanners())
      items.push_back({{"name", "expert:" + p},
                       {"split", nullptr},
                       {"description", "privileged expert: route + OMPL " + p +
                                           " local plan + IDM + pure pursuit"}});
    items.push_back({{"name", "mile:RUN/checkpoints/last.pt[?mode=recurrent|reset][&imagine=R]"},
                     {"split", nullptr},
                     {"description",
                      "a `dreamtown train` checkpoint on its own cameras, route map and speed"}});
    items.push_back(
        {{"name", "python:FILE.py:Class"},
         {"split", nullptr},
         {"description", "your Python agent: act(obs) on the Env's observation (docs/python.md)"}});
  } else if (what == "planners") {
    const std::map<std::string, std::string> about{
        {"rrtconnect", "OMPL RRT-Connect, Reeds-Shepp SE(2): fast, first solution"},
        {"rrtstar",
         "OMPL RRT*, Reeds-Shepp SE(2): asymptotically optimal, stops within 20 % of the RS "
         "distance"},
        {"bitstar", "OMPL BIT* (batch informed trees), Reeds-Shepp SE(2)"},
        {"prmstar", "OMPL PRM*, Reeds-Shepp SE(2)"},
        {"sst",
         "OMPL SST in control space: a kinematic bicycle driven forwards (speed, steering), "
         "reaches a 1.5 m goal region"}};
    for (const auto& p : motionPlanners())
      items.push_back({{"name", p}, {"split", nullptr}, {"description", about.at(p)}});
  } else if (what == "presets") {
    const std::map<std::string, std::string> about{
        {"full",
         "the thesis's sizes: 320x832 images, T = 12 at 5 Hz, batch 64 (87.9 M parameters)"},
        {"tiny", "a CPU preset: 80x208 images, T = 6, batch 8, BEV decoded at 96x96"},
        {"single_frame", "ablation: no RSSM, one frame"},
        {"no_3d", "ablation: image features compressed without lifting to BEV"},
        {"no_kl", "ablation: no prior / posterior matching"},
        {"no_segmentation", "ablation: no BEV decoder"},
        {"reads_embedding", "not MILE: the policy also reads x_t beside [h_t, s_t]"}};
    for (const std::string& p : milePresetNames())
      items.push_back({{"name", p},
                       {"split", nullptr},
                       {"description", about.count(p) ? about.at(p) : "configs/mile.yaml"}});
  } else if (what == "rigs") {
    for (const auto& r : builtinRigs())
      items.push_back({{"name", r.name}, {"split", nullptr}, {"description", r.description}});
  } else if (what == "blueprints") {
    for (const auto& b : vehicleBlueprints()) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "%s: %.2f x %.2f x %.2f m, %.0f kg", b.description.c_str(),
                    b.length, b.width, b.height, b.mass);
      items.push_back({{"name", b.name}, {"split", nullptr}, {"description", buf}});
    }
  } else {
    std::string valid;
    for (const std::string& n : registryNames()) valid += (valid.empty() ? "" : ", ") + n;
    throw InputError("list: unknown registry '" + what + "'; valid: " + valid);
  }
  return items;
}

}  // namespace dt::app
