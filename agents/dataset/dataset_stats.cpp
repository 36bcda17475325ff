// `dataset stats`: what a dataset's usable frames hold, as JSON and charts.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "agents/dataset/dataset.h"
#include "world/bev.h"
#include "world/command.h"
#include "world/episode_file.h"
#include "world/util/chart.h"

namespace dt {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

struct Histogram {
  double lo, hi;
  std::vector<uint64_t> counts;
  double sum = 0;
  uint64_t n = 0;
  Histogram(double l, double h, int bins) : lo(l), hi(h), counts(static_cast<size_t>(bins), 0) {}
  void add(double v) {
    if (!std::isfinite(v)) return;
    const double u = (v - lo) / (hi - lo) * static_cast<double>(counts.size());
    const long i =
        std::clamp<long>(static_cast<long>(std::floor(u)), 0, static_cast<long>(counts.size()) - 1);
    ++counts[static_cast<size_t>(i)];
    sum += v;
    ++n;
  }
  json toJson() const {
    std::vector<double> edges;
    for (size_t i = 0; i <= counts.size(); ++i)
      edges.push_back(lo + (hi - lo) * static_cast<double>(i) / static_cast<double>(counts.size()));
    return {{"edges", edges}, {"counts", counts}, {"mean", n ? sum / static_cast<double>(n) : 0.0}};
  }
};

template <typename T>
T at(const std::vector<uint8_t>& b, size_t i) {
  T v;
  std::memcpy(&v, b.data() + i * sizeof(T), sizeof(T));
  return v;
}

// The expert's next control by the ego's speed: accelerating (> +0.2),
// braking (< -0.2) or holding between. Where both "go" and "slow down" are
// common in one band, an L1 policy that cannot tell which applies learns
// the median: it crawls (docs/results.md).
class ActionBySpeed {
 public:
  void add(float speed, float next) {
    size_t b = 0;
    while (b + 1 < kEdges.size() && speed >= kEdges[b + 1]) ++b;
    ++bands_[b].frames;
    if (next > kDeadBand) ++bands_[b].accelerating;
    if (next < -kDeadBand) ++bands_[b].braking;
  }
  json toJson() const {
    json by_speed = json::array();
    for (size_t b = 0; b < bands_.size(); ++b) {
      const Band& k = bands_[b];
      const double n = k.frames ? static_cast<double>(k.frames) : 1.0;
      by_speed.push_back(
          {{"from_mps", kEdges[b]},
           {"to_mps", b + 1 < kEdges.size() ? json(kEdges[b + 1]) : json(nullptr)},
           {"frames", k.frames},
           {"accelerating", static_cast<double>(k.accelerating) / n},
           {"braking", static_cast<double>(k.braking) / n},
           {"holding", static_cast<double>(k.frames - k.accelerating - k.braking) / n}});
    }
    return by_speed;
  }

 private:
  static constexpr double kDeadBand = 0.2;
  inline static const std::vector<double> kEdges = {0.0, 0.5, 2.0, 5.0};
  struct Band {
    uint64_t frames = 0, accelerating = 0, braking = 0;
  };
  std::vector<Band> bands_ = std::vector<Band>(kEdges.size());
};

// Each BEV class's share of the label pixels (classes overlap: bit-packed).
class BevClassShare {
 public:
  void add(const std::vector<uint8_t>& bits) {
    uint64_t count[256] = {};
    for (uint8_t b : bits) ++count[b];
    for (int v = 0; v < 256; ++v)
      for (int k = 0; k < kBevClasses; ++k)
        if ((v >> k) & 1) px_[static_cast<size_t>(k)] += static_cast<double>(count[v]);
    total_ += static_cast<double>(bits.size());
  }
  double share(int k) const { return total_ > 0 ? px_[static_cast<size_t>(k)] / total_ : 0.0; }

 private:
  std::vector<double> px_ = std::vector<double>(kBevClasses, 0);
  double total_ = 0;
};

// What the usable frames hold: speeds, actions, commands, BEV classes, and
// the frames with the ego at rest (speed <= 0.5 m/s) with those of them where
// the expert's next control accelerates: behaviour cloning's inertia in numbers.
struct FrameStats {
  Histogram speed{0, 15, 30}, steer{-1, 1, 40}, accel{-1, 1, 40};
  std::vector<uint64_t> commands = std::vector<uint64_t>(kCommands, 0);
  BevClassShare classes;
  ActionBySpeed by_speed;
  uint64_t rest = 0, rest_go = 0;

  void addSpan(const EpisodeReader& r, const std::vector<uint8_t>& sp,
               const std::vector<uint8_t>& act, const std::vector<uint8_t>& cmd, uint64_t from,
               uint64_t to) {
    for (uint64_t f = from; f < to; ++f) {
      speed.add(at<float>(sp, f));
      accel.add(at<float>(act, 2 * f));
      steer.add(at<float>(act, 2 * f + 1));
      const uint8_t c = cmd[f];
      if (c < commands.size()) ++commands[c];
      // Frame f holds the control applied for tick f; the one chosen from
      // frame f is stored at f + 1.
      const float v = at<float>(sp, f);
      const bool has_next = 2 * (f + 2) * sizeof(float) <= act.size();
      const float next = has_next ? at<float>(act, 2 * (f + 1)) : 0.0f;
      if (v <= 0.5f) {
        ++rest;
        if (has_next && next > 0) ++rest_go;
      }
      if (has_next) by_speed.add(v, next);
    }
    for (uint64_t f0 = from; f0 < to; f0 += 64)
      classes.add(r.frames("/bev/label", f0, std::min<uint64_t>(64, to - f0)));
  }
};

}  // namespace

namespace {

// collect --branches: per branch name, its files, usable frames, and how far
// its ego ended from where its parent's was at the same moment (the parent's
// frame, where the parent lasted that long): how different a future its
// actions made. Null without branches.
json branchStats(const std::string& dir, const Manifest& m) {
  std::map<std::string, const ManifestEpisode*> by_file;
  for (const ManifestEpisode& e : m.episodes) by_file[e.file] = &e;
  struct Per {
    uint64_t files = 0, frames = 0;
    std::vector<double> apart;
  };
  std::map<std::string, Per> per;
  std::set<std::pair<std::string, uint64_t>> forks;
  for (const ManifestEpisode& e : m.episodes) {
    if (e.role != "branch") continue;
    Per& p = per[e.branch];
    ++p.files;
    p.frames += e.usable_frames;
    forks.insert({e.parent, e.fork_tick});
    const auto parent = by_file.find(e.parent);
    if (parent == by_file.end() || e.ticks == 0) continue;
    const uint64_t same = e.parentFrame(e.ticks - 1);
    if (same >= parent->second->ticks) continue;
    const auto mine =
        EpisodeReader((fs::path(dir) / e.file).string()).frame("/ego/pose", e.ticks - 1);
    const auto theirs = EpisodeReader((fs::path(dir) / e.parent).string()).frame("/ego/pose", same);
    p.apart.push_back(std::hypot(at<double>(mine, 0) - at<double>(theirs, 0),
                                 at<double>(mine, 1) - at<double>(theirs, 1)));
  }
  if (per.empty()) return nullptr;
  json out = {{"forks", forks.size()}, {"per_branch", json::object()}};
  uint64_t files = 0, frames = 0;
  for (const auto& [name, p] : per) {
    files += p.files;
    frames += p.frames;
    double sum = 0;
    for (double d : p.apart) sum += d;
    out["per_branch"][name] = {
        {"files", p.files},
        {"frames", p.frames},
        {"end_apart_m", p.apart.empty() ? json(nullptr) : json(sum / p.apart.size())}};
  }
  out["files"] = files;
  out["frames"] = frames;
  return out;
}

}  // namespace

json datasetStats(const std::string& dir) {
  const Manifest m = readManifest(dir);
  std::map<std::string, uint64_t> per_town, per_weather;
  std::map<std::string, std::string> discarded;
  FrameStats st;
  uint64_t frames = 0, ticks = 0;
  for (const ManifestEpisode& e : m.episodes) {
    ticks += e.ticks;
    if (!e.discarded.empty()) {
      discarded[e.file] = e.discarded;
      continue;
    }
    EpisodeReader r((fs::path(dir) / e.file).string());
    const auto sp = r.read("/ego/speed"), act = r.read("/expert/action"),
               cmd = r.read("/expert/command");
    for (const auto& [from, to] : e.usable) st.addSpan(r, sp, act, cmd, from, to);
    per_town[e.town] += e.usable_frames;
    per_weather[e.weather] += e.usable_frames;
    frames += e.usable_frames;
  }
  json classes = json::object(), cmds = json::object();
  for (int k = 0; k < kBevClasses; ++k) classes[bevClassName(k)] = st.classes.share(k);
  for (size_t c = 0; c < st.commands.size(); ++c)
    cmds[commandName(static_cast<Command>(c))] = st.commands[c];
  json out = {
      {"episodes", m.episodes.size()},
      {"discarded", discarded},
      {"ticks", ticks},
      {"frames", frames},
      {"frames_per_town", per_town},
      {"frames_per_weather", per_weather},
      {"bev_class_frequency", classes},
      {"speed", st.speed.toJson()},
      {"steering", st.steer.toJson()},
      {"acceleration", st.accel.toJson()},
      {"commands", cmds},
      {"at_rest",
       {{"share", frames ? static_cast<double>(st.rest) / static_cast<double>(frames) : 0.0},
        {"frames", st.rest},
        {"accelerating", st.rest_go}}},
      {"acceleration_by_speed", st.by_speed.toJson()}};
  const json branches = branchStats(dir, m);
  if (!branches.is_null()) out["branches"] = branches;
  return out;
}

namespace {

ChartPanel bars(const std::string& title, const std::string& xlabel, const std::string& ylabel,
                const json& kv, const std::vector<std::string>& order = {}) {
  ChartPanel p{ChartPanel::Kind::Bars, title, xlabel, ylabel, {}, {}, {}, false};
  ChartSeries s;
  for (const std::string& k : order) {
    p.categories.push_back(k);
    s.y.push_back(kv.contains(k) ? kv.at(k).get<double>() : 0.0);
  }
  if (order.empty())
    for (const auto& [k, v] : kv.items()) {
      p.categories.push_back(k);
      s.y.push_back(v.get<double>());
    }
  p.series.push_back(s);
  return p;
}

ChartPanel histogram(const std::string& title, const std::string& xlabel, const json& h) {
  ChartPanel p{ChartPanel::Kind::Histogram, title, xlabel, "frames", {}, {}, {}, false};
  p.edges = h.at("edges").get<std::vector<double>>();
  ChartSeries s;
  s.y = h.at("counts").get<std::vector<double>>();
  p.series.push_back(s);
  return p;
}

}  // namespace

Chart datasetStatsChart(const json& stats, const std::string& stem) {
  std::vector<std::string> classes, commands;
  for (int k = 0; k < kBevClasses; ++k) classes.push_back(bevClassName(k));
  for (int c = 0; c < kCommands; ++c) commands.push_back(commandName(static_cast<Command>(c)));
  ChartPanel cls = bars("BEV class frequency", "BEV class", "share of pixels",
                        stats.at("bev_class_frequency"), classes);
  cls.log_y = true;
  for (int k = 0; k < kBevClasses; ++k) cls.series[0].colors.push_back(bevClassColor(k));
  return Chart{
      stem,
      3,
      {bars("usable frames per town", "town", "frames", stats.at("frames_per_town")),
       bars("usable frames per weather", "weather", "frames", stats.at("frames_per_weather")), cls,
       histogram("speed", "speed (m/s)", stats.at("speed")),
       histogram("steering", "steering (-1 to 1)", stats.at("steering")),
       histogram("acceleration", "acceleration (throttle > 0, brake < 0)",
                 stats.at("acceleration")),
       bars("high-level commands", "command", "frames", stats.at("commands"), commands)}};
}

}  // namespace dt
