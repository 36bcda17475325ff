// Runs agents over a suite: every (town, weather, route) entry, each
// repetition, every agent on the identical episode (same route, same seeds),
// through the one Episode loop with the route monitor and the reward as sinks.
#pragma once

#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "agents/agent.h"
#include "agents/episode.h"
#include "agents/monitors.h"
#include "agents/reward.h"
#include "agents/scenario.h"
#include "eval/bev_iou.h"
#include "eval/leaderboard.h"
#include "eval/suites.h"
#include "planners/route.h"

namespace dt {

struct EpisodeRecord {
  std::string suite, agent, town, weather;
  std::string cell;  // the grid's tt, tn, nt or nn; empty outside a grid
  // Its place in the unsharded run's order (entry, repetition, agent): what
  // sharded runs are merged back by.
  uint64_t index = 0;
  int repetition = 0;
  uint64_t route_seed = 0;
  RouteLog log;
  RouteScore score;
  double reward = 0, normalized_reward = 0;
  uint64_t ticks = 0;
  double wall_s = 0;
  std::string end_reason;
  int parked = 0;                  // standing cars placed on the route
  int vehicles = 0, walkers = 0;   // traffic
  std::vector<double> plan_times;  // s, each OMPL plan the agent made
  std::string video;               // the episode's MP4 (--video)
  BevIou bev;                      // --bev-iou, for an agent with a decoded BEV (ticks > 0)
  SpeedStats speed;                // how fast it drove (not scored)
  std::string error;               // the agent's error that ended the episode (AgentError)
  std::string member;              // which of a pooled agent's specs drove it; empty if not pooled
};

struct AgentSummary {
  std::string agent;
  int episodes = 0;
  MeanStd driving_score, route_completion, infraction_penalty, reward,
      normalized_reward;  // over repetitions
  std::map<std::string, double> infractions_per_km;
  double km_driven = 0, step_hz = 0;
  double mean_speed_mps = 0;  // over all its ticks
  double max_speed_mps = 0;   // over all its episodes
  double over_limit_s = 0;    // summed over its episodes
  BevIou bev;                 // summed over the agent's episodes
  // A pooled agent (poolMembers): each member summarised alone. The pooled
  // figures' mean and ci95 are over every member's episodes, their std the
  // spread of the members' means (across training seeds).
  std::vector<AgentSummary> members;
};

// The specs one agent spec pools: "mile:runA/checkpoints/last.pt|runB/checkpoints/last.pt"
// is two checkpoints (training seeds) that each drive every episode and are
// reported as one agent. A member without a "kind:" prefix takes the first
// one's. {spec} for a spec without '|'.
std::vector<std::string> poolMembers(const std::string& spec);

// Agents from outside eval/ (learning/'s MILE holds torch; Python's agents
// an interpreter): `matches` says whether a spec is of this kind, `check`
// validates it (throws InputError), `make` builds its agent for one episode
// (`scenario` may be null outside evaluation, e.g. a DAgger learner).
struct AgentKind {
  std::string usage;  // how a spec of this kind is written, for error messages
  std::function<bool(const std::string& spec)> matches;
  std::function<void(const std::string& spec)> check;
  std::function<std::unique_ptr<Agent>(const std::string& spec, const TownPtr& town,
                                       const Route& route, Scenario* scenario)>
      make;
};
struct LearnedAgents {
  std::vector<AgentKind> kinds;
  const AgentKind* find(const std::string& spec) const;
};

// Agent specs: expert:<planner>, or a learned agent's prefix; each may pool
// several (poolMembers). Throws InputError for unknown specs.
std::vector<std::string> parseAgentSpecs(const std::string& specs,
                                         const LearnedAgents& learned = {});
// One running episode's parts, handed to EvalOutputs::on_tick.
struct EpisodeParts {
  const ScenarioSpec& spec;
  const TownPtr& town;
  Scenario& scenario;
  Episode& episode;
  Agent& agent;
  RouteMonitor& monitor;
  RewardMonitor& reward;
  const std::string& driver;  // the agent's spec
};

struct EvalOutputs {
  // Each episode also becomes an MP4 here (eval/video.h), named
  // <agent index>_<town>_<weather>_r<repetition>_<route>.mp4.
  std::string video_dir;
  // The name a spec gets in the records and summaries (default: the spec).
  std::map<std::string, std::string> names;
  // Learned agents' decoded BEV against the ground truth, every tick
  // (eval/bev_iou.h); decoding costs them time, so step Hz drops.
  bool bev_iou = false;
  // This process runs the episodes k (in the unsharded order) with
  // episodeShard(k, drivers, shards) == shard.
  int shard = 0, shards = 1;
  // Episodes an earlier, interrupted run of the same evaluation finished (a
  // resumed run): each is taken as it stands, not driven again, when its
  // index, agent, member, town, weather, repetition, route and traffic are
  // this run's; one that is not throws InputError (they are of another
  // evaluation). Episodes of other shards are ignored.
  std::vector<EpisodeRecord> finished;
  // Called with each episode this process drives, as soon as it ends.
  std::function<void(const EpisodeRecord&)> on_episode;
  // Sinks every episode also gets (a soak's checks), after the monitors.
  std::vector<EpisodeSink*> sinks;
  // Called after every tick of every episode (imagine's forks); it may read
  // and fork the episode, never change it. `begin` is called before the first.
  std::function<void(EpisodeParts&)> on_begin, on_tick;
};
// The shard of episode k (in the unsharded order: entry, repetition, then
// driver, a pooled agent's members each one) when `drivers` drive every
// episode: (k / drivers + k % drivers) % shards, so that every shard gets
// every driver's share (k % shards would give agent A's episodes all to one
// shard and B's to the other when two agents meet two shards).
uint64_t episodeShard(uint64_t k, uint64_t drivers, uint64_t shards);

// Every entry's route is drawn before any episode is driven: a suite that
// cannot be routed throws InputError at once, naming the entry and the route
// lengths its town offers.
std::vector<EpisodeRecord> evaluate(const Suite& suite, const std::vector<std::string>& agents,
                                    int repetitions, const LearnedAgents& learned = {},
                                    const EvalOutputs& outputs = {});
std::vector<AgentSummary> summariseAgents(const std::vector<EpisodeRecord>& eps, int repetitions);

nlohmann::json episodeJson(const EpisodeRecord& e);
// The inverse of episodeJson, for merging sharded runs (`score --summary`);
// throws InputError naming `where` and the field.
EpisodeRecord episodeFromJson(const std::string& line, const std::string& where);
// Episodes as episodes.jsonl holds them (one episodeJson a line), and back
// from such text (blank lines skipped; errors name `where`:line).
std::string episodesJsonl(const std::vector<EpisodeRecord>& eps);
std::vector<EpisodeRecord> episodesFromJsonl(const std::string& text, const std::string& where);
// Episodes of one suite from several logs (shards) in the unsharded run's
// order, and its repetition count; throws InputError on an episode given
// twice or a mix of suites.
std::vector<EpisodeRecord> mergeEpisodes(std::vector<EpisodeRecord> eps, int* repetitions);
nlohmann::json summaryJson(const std::string& suite, const std::vector<AgentSummary>& s);
// What `eval --json` writes for these episodes: summaryJson of every agent
// and, for a grid, `cells` (each cell's agent summaries) and `gaps` (per
// agent, the driving score of tt minus tn, nt and nn: what a new weather, a
// new town and both cost). `markdown` (may be null) gets the tables.
// `all` is summariseAgents(eps, repetitions).
nlohmann::json evalSummary(const std::string& suite, const std::vector<EpisodeRecord>& eps,
                           const std::vector<AgentSummary>& all, int repetitions,
                           std::string* markdown);
std::string summaryMarkdown(const std::string& suite, const std::vector<AgentSummary>& s);

}  // namespace dt
