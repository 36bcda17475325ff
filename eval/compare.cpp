#include "eval/compare.h"

#include <cstdio>
#include <set>
#include <sstream>
#include <tuple>

#include "world/util/input_error.h"
#include "world/util/json_value.h"

namespace dt {

const std::vector<std::string>& comparedFigures() {
  static const std::vector<std::string> f{"driving_score", "route_completion", "infraction_penalty",
                                          "reward", "normalized_reward"};
  return f;
}

std::vector<EpisodeFigures> parseEpisodes(const std::string& text, const std::string& name) {
  std::vector<EpisodeFigures> out;
  std::istringstream in(text);
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::string where = name + ":" + std::to_string(n);
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(line);
    } catch (const nlohmann::json::exception& e) {
      throw InputError(where + ": not JSON (" + e.what() + ")");
    }
    EpisodeFigures e;
    const auto field = [&](const char* key) -> const nlohmann::json& {
      if (!j.is_object() || !j.contains(key))
        throw InputError(where + ": no '" + key + "' (is this an eval episodes.jsonl?)");
      return j.at(key);
    };
    try {
      // A pooled agent's episodes are paired by the member that drove them.
      e.agent = j.contains("member") ? j.at("member").get<std::string>()
                                     : field("agent").get<std::string>();
      e.town = field("town").get<std::string>();
      e.weather = field("weather").get<std::string>();
      e.route_seed = jsonValue<uint64_t>(field("route_seed"), where + ": 'route_seed'");
      e.repetition = jsonValue<int>(field("repetition"), where + ": 'repetition'");
      for (const std::string& f : comparedFigures()) e.figures[f] = field(f.c_str()).get<double>();
    } catch (const nlohmann::json::type_error& err) {
      throw InputError(where + ": a field has the wrong type (" + err.what() + ")");
    }
    out.push_back(std::move(e));
  }
  if (out.empty()) throw InputError(name + ": no episodes");
  return out;
}

namespace {

using Key = std::tuple<std::string, std::string, uint64_t, int>;

Key keyOf(const EpisodeFigures& e) { return {e.town, e.weather, e.route_seed, e.repetition}; }

std::string describe(const Key& k) {
  return std::get<0>(k) + " at " + std::get<1>(k) + ", route seed " +
         std::to_string(std::get<2>(k)) + ", repetition " + std::to_string(std::get<3>(k));
}

// The episodes of one agent of a log, by key.
std::map<Key, const EpisodeFigures*> pick(const std::vector<EpisodeFigures>& log,
                                          const std::string& agent, const char* which,
                                          std::string& chosen) {
  std::set<std::string> agents;
  for (const auto& e : log) agents.insert(e.agent);
  std::string list;
  for (const auto& a : agents) list += (list.empty() ? "" : ", ") + a;
  if (agent.empty() && agents.size() > 1)
    throw InputError(std::string("compare: log ") + which + " holds several agents (" + list +
                     "); pick one with --agent-" + which);
  chosen = agent.empty() ? *agents.begin() : agent;
  if (!agents.count(chosen))
    throw InputError(std::string("compare: no agent '") + chosen + "' in log " + which +
                     "; it holds " + list);
  std::map<Key, const EpisodeFigures*> out;
  for (const auto& e : log) {
    if (e.agent != chosen) continue;
    if (!out.emplace(keyOf(e), &e).second)
      throw InputError(std::string("compare: log ") + which + " has " + describe(keyOf(e)) +
                       " twice for " + chosen);
  }
  return out;
}

}  // namespace

Comparison compareEpisodes(const std::vector<EpisodeFigures>& a,
                           const std::vector<EpisodeFigures>& b, const std::string& agent_a,
                           const std::string& agent_b) {
  Comparison c;
  const auto ea = pick(a, agent_a, "a", c.agent_a), eb = pick(b, agent_b, "b", c.agent_b);
  for (const auto& [k, e] : ea)
    if (!eb.count(k))
      throw InputError("compare: " + describe(k) + " is in log a but not in log b: the logs " +
                       "must hold the same episodes (suite, repetitions)");
  for (const auto& [k, e] : eb)
    if (!ea.count(k))
      throw InputError("compare: " + describe(k) + " is in log b but not in log a: the logs " +
                       "must hold the same episodes (suite, repetitions)");
  std::map<std::tuple<std::string, std::string, uint64_t>, int> routes;
  std::vector<int> group;
  for (const auto& [k, e] : ea)
    group.push_back(routes
                        .emplace(std::make_tuple(std::get<0>(k), std::get<1>(k), std::get<2>(k)),
                                 static_cast<int>(routes.size()))
                        .first->second);
  c.pairs = ea.size();
  for (const std::string& f : comparedFigures()) {
    std::vector<double> va, vb;
    for (const auto& [k, e] : ea) {
      va.push_back(e->figures.at(f));
      vb.push_back(eb.at(k)->figures.at(f));
    }
    c.figures[f] = comparePaired(va, vb, group);
  }
  return c;
}

nlohmann::json comparisonJson(const Comparison& c) {
  nlohmann::json figs = nlohmann::json::object();
  for (const std::string& f : comparedFigures()) {
    const PairedDifference& d = c.figures.at(f);
    figs[f] = {{"a", d.mean_a},
               {"b", d.mean_b},
               {"difference", d.diff},
               {"ci95", intervalJson(d.ci95)},
               {"p_value", d.p}};
  }
  return {{"a", c.agent_a}, {"b", c.agent_b}, {"n_matched", c.pairs}, {"figures", figs}};
}

std::string comparisonMarkdown(const Comparison& c) {
  std::ostringstream o;
  o << "b - a over " << c.pairs << " paired episodes (a: " << c.agent_a << ", b: " << c.agent_b
    << "); 95 % bootstrap interval over routes, two-sided sign-flip permutation p\n\n"
    << "| figure | a | b | b - a | 95 % interval | p |\n|---|---|---|---|---|---|\n";
  char buf[256];
  for (const std::string& f : comparedFigures()) {
    const PairedDifference& d = c.figures.at(f);
    std::snprintf(buf, sizeof buf, "| %s | %.2f | %.2f | %+.2f | [%.2f, %.2f] | %.4f |\n",
                  f.c_str(), d.mean_a, d.mean_b, d.diff, d.ci95.lo, d.ci95.hi, d.p);
    o << buf;
  }
  return o.str();
}

}  // namespace dt
