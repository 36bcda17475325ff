#include "agents/dataset.h"

#include <openssl/evp.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "world/bev.h"
#include "world/command.h"
#include "world/episode_file.h"
#include "world/plot.h"
#include "world/town_catalog.h"

namespace dt {

namespace fs = std::filesystem;
using json = nlohmann::json;

std::string sha256File(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("cannot read " + path);
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr);
  std::vector<char> buf(1 << 16);
  while (f) {
    f.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    if (f.gcount() > 0) EVP_DigestUpdate(ctx, buf.data(), static_cast<size_t>(f.gcount()));
  }
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  EVP_DigestFinal_ex(ctx, md, &len);
  EVP_MD_CTX_free(ctx);
  std::string hex;
  const char* digits = "0123456789abcdef";
  for (unsigned int i = 0; i < len; ++i) {
    hex += digits[md[i] >> 4];
    hex += digits[md[i] & 15];
  }
  return hex;
}

// ---------------------------------------------------------------------------
// Cleaning

uint64_t Cleaning::usableFrames() const {
  if (!discarded.empty()) return 0;
  return static_cast<uint64_t>(std::count(usable.begin(), usable.end(), uint8_t{1}));
}

std::vector<std::pair<uint64_t, uint64_t>> Cleaning::spans() const {
  std::vector<std::pair<uint64_t, uint64_t>> out;
  if (!discarded.empty()) return out;
  for (uint64_t i = 0; i < usable.size();) {
    if (!usable[i]) {
      ++i;
      continue;
    }
    uint64_t j = i;
    while (j < usable.size() && usable[j]) ++j;
    out.emplace_back(i, j);
    i = j;
  }
  return out;
}

Cleaning cleanEpisode(uint64_t frames, double hz, const std::vector<Infraction>& infractions,
                      const std::string& end_reason, const CleaningRule& rule) {
  Cleaning c;
  c.usable.assign(frames, 1);
  auto span = [&](double seconds) {
    return static_cast<uint64_t>(std::llround(std::max(0.0, seconds) * hz));
  };
  // Frame i shows the state after tick i + 1: an event at time t is frame t * hz - 1.
  auto frameAt = [&](double t) {
    const long long f = std::llround(t * hz) - 1;
    return static_cast<uint64_t>(std::clamp<long long>(f, 0, static_cast<long long>(frames)));
  };
  auto drop = [&](uint64_t from, uint64_t to, const std::string& why) {
    to = std::min<uint64_t>(to, frames);
    if (from >= to) return;
    std::fill(c.usable.begin() + static_cast<long>(from), c.usable.begin() + static_cast<long>(to),
              uint8_t{0});
    c.dropped.push_back({from, to, why});
  };
  for (const Infraction& inf : infractions) {
    const bool violation =
        inf.type.rfind("collision", 0) == 0 || inf.type == "red_light" || inf.type == "stop_sign";
    const uint64_t f = frameAt(inf.t);
    if (violation) {
      const uint64_t back = span(rule.before_violation_s);
      drop(f > back ? f - back : 0, f + 1 + span(rule.after_violation_s), inf.type);
    } else if (inf.type == "blocked" || inf.type == "timeout") {
      const uint64_t back = span(rule.blocked_s);
      drop(frames > back ? frames - back : 0, frames, inf.type);
    }
  }
  if (end_reason == "route deviation") {
    c.discarded = "route deviation";
  } else {
    const uint64_t n = static_cast<uint64_t>(std::count(c.usable.begin(), c.usable.end(), 1));
    const uint64_t need = span(rule.min_usable_s);
    if (n < need)
      c.discarded =
          "too few usable frames (" + std::to_string(n) + " < " + std::to_string(need) + ")";
  }
  return c;
}

// ---------------------------------------------------------------------------
// Manifest

json manifestEntry(const std::string& dir, const std::string& file, int episode) {
  const std::string path = (fs::path(dir) / file).string();
  EpisodeReader r(path);
  const uint64_t ticks = r.shape("/ego/speed").at(0);
  // The file's verdict as a Cleaning, so the spans and counts are its own.
  Cleaning clean;
  clean.usable = r.read("/usable");
  clean.discarded = r.stringAttribute("discarded");
  json spans = json::array();
  for (const auto& [from, to] : clean.spans()) spans.push_back({from, to});
  const uint64_t n = clean.usableFrames();
  return {{"file", file},
          {"town", r.stringAttribute("town")},
          {"weather", r.stringAttribute("weather")},
          {"seed", static_cast<uint64_t>(r.numberAttribute("route_seed"))},
          {"episode", episode},
          {"ticks", ticks},
          {"hz", r.numberAttribute("hz")},
          {"rig", r.stringAttribute("rig")},
          {"planner", r.stringAttribute("planner")},
          {"role", r.stringAttribute("role")},
          {"vehicle", static_cast<int>(r.numberAttribute("vehicle"))},
          {"usable_frames", n},
          {"usable", spans},
          {"dropped", json::parse(r.stringAttribute("dropped"))},
          {"discarded", clean.discarded.empty() ? json(nullptr) : json(clean.discarded)},
          {"sha256", sha256File(path)}};
}

Manifest readManifest(const std::string& dir) {
  const std::string path = (fs::path(dir) / "manifest.json").string();
  if (!fs::exists(path)) throw InputError(path + ": no manifest (not a dreamtown dataset)");
  json j;
  try {
    std::ifstream(path) >> j;
    Manifest m;
    m.version = j.at("version").get<int>();
    m.settings = j.value("settings", json::object());
    for (const json& e : j.at("episodes")) {
      ManifestEpisode ep;
      ep.file = e.at("file").get<std::string>();
      ep.town = e.at("town").get<std::string>();
      ep.weather = e.at("weather").get<std::string>();
      ep.rig = e.at("rig").get<std::string>();
      ep.planner = e.at("planner").get<std::string>();
      ep.role = e.at("role").get<std::string>();
      ep.vehicle = e.at("vehicle").get<int>();
      ep.sha256 = e.at("sha256").get<std::string>();
      ep.seed = e.at("seed").get<uint64_t>();
      ep.ticks = e.at("ticks").get<uint64_t>();
      ep.episode = e.at("episode").get<int>();
      ep.hz = e.at("hz").get<double>();
      ep.usable_frames = e.at("usable_frames").get<uint64_t>();
      if (!e.at("discarded").is_null()) ep.discarded = e.at("discarded").get<std::string>();
      for (const json& s : e.at("usable"))
        ep.usable.emplace_back(s.at(0).get<uint64_t>(), s.at(1).get<uint64_t>());
      m.episodes.push_back(std::move(ep));
    }
    m.frames = j.at("frames").get<uint64_t>();
    return m;
  } catch (const json::exception& e) {
    throw InputError(path + ": not a dreamtown manifest (" + e.what() + ")");
  }
}

std::vector<std::string> datasetDirs(const std::string& dirs) {
  if (dirs.find(',') == std::string::npos || fs::is_directory(dirs)) return {dirs};
  std::vector<std::string> out;
  std::stringstream ss(dirs);
  std::string dir;
  while (std::getline(ss, dir, ',')) {
    if (dir.empty()) throw InputError("'" + dirs + "': an empty dataset name in the list");
    out.push_back(dir);
  }
  return out;
}

Manifest readManifests(const std::string& dirs) {
  const std::vector<std::string> list = datasetDirs(dirs);
  if (list.size() == 1) return readManifest(list[0]);
  Manifest all;
  all.settings = json::array();
  for (const std::string& dir : list) {
    Manifest m = readManifest(dir);
    if (all.version && m.version != all.version)
      throw InputError(dir + ": schema version " + std::to_string(m.version) + ", the first has " +
                       std::to_string(all.version));
    all.version = m.version;
    for (ManifestEpisode& e : m.episodes) {
      e.file = (fs::absolute(dir) / e.file).string();
      all.episodes.push_back(std::move(e));
    }
    all.frames += m.frames;
    all.settings.push_back(m.settings);
  }
  return all;
}

// ---------------------------------------------------------------------------
// verify

namespace {

struct Expect {
  const char* name;
  Dtype type;
  std::vector<size_t> frame;
};

const std::vector<Expect>& perTick() {
  const size_t B = kBevSize, R = kRouteSize;
  static const std::vector<Expect> e = {{"/bev/label", Dtype::U8, {B, B}},
                                        {"/bev/centre", Dtype::F32, {B, B}},
                                        {"/bev/offset", Dtype::F32, {B, B, 2}},
                                        {"/bev/flow", Dtype::F32, {B, B, 2}},
                                        {"/route_map", Dtype::U8, {R, R}},
                                        {"/ego/pose", Dtype::F64, {6}},
                                        {"/ego/velocity", Dtype::F32, {3}},
                                        {"/ego/speed", Dtype::F32, {}},
                                        {"/expert/action", Dtype::F32, {2}},
                                        {"/expert/control", Dtype::F32, {3}},
                                        {"/expert/command", Dtype::U8, {}},
                                        {"/actors/first", Dtype::U32, {}},
                                        {"/actors/count", Dtype::U32, {}},
                                        {"/infractions", Dtype::U8, {}},
                                        {"/reward", Dtype::F32, {}},
                                        {"/usable", Dtype::U8, {}}};
  return e;
}

std::string shapeText(const std::vector<size_t>& s) {
  std::string out = "(";
  for (size_t i = 0; i < s.size(); ++i) out += (i ? ", " : "") + std::to_string(s[i]);
  return out + ")";
}

// Reads every frame of a per-tick dataset (so every chunk is decoded) in
// blocks, and names the first non-finite value of a float one ("frame F").
std::string readAllFrames(const EpisodeReader& r, const std::string& name) {
  const Dtype t = r.dtype(name);
  const size_t n = r.shape(name).at(0);
  constexpr size_t kBlock = 32;
  for (size_t f0 = 0; f0 < n; f0 += kBlock) {
    const size_t k = std::min(kBlock, n - f0);
    const std::vector<uint8_t> b = r.frames(name, f0, k);
    const size_t per = b.size() / k;
    auto bad = [&](size_t byte) { return "frame " + std::to_string(f0 + byte / per); };
    if (t == Dtype::F32) {
      for (size_t i = 0; i + 4 <= b.size(); i += 4) {
        float v;
        std::memcpy(&v, b.data() + i, 4);
        if (!std::isfinite(v)) return bad(i);
      }
    } else if (t == Dtype::F64) {
      for (size_t i = 0; i + 8 <= b.size(); i += 8) {
        double v;
        std::memcpy(&v, b.data() + i, 8);
        if (!std::isfinite(v)) return bad(i);
      }
    }
  }
  return "";
}

// Every problem of one episode file against its manifest entry, "" when none.
std::string checkEpisode(const std::string& path, const ManifestEpisode& m) {
  std::vector<std::string> why;
  if (!fs::exists(path)) return "missing";
  if (sha256File(path) != m.sha256) why.push_back("sha256 differs from the manifest");
  try {
    EpisodeReader r(path);
    const double schema = r.numberAttribute("schema_version");
    if (schema != kEpisodeSchemaVersion)
      throw std::runtime_error("schema version " + std::to_string(static_cast<int>(schema)) +
                               ", expected " + std::to_string(kEpisodeSchemaVersion));
    const std::vector<std::string> names = r.datasets();
    const std::set<std::string> have(names.begin(), names.end());
    const size_t T = m.ticks;
    auto expectShape = [&](const std::string& name, Dtype type, std::vector<size_t> frame) {
      if (!have.count(name)) throw std::runtime_error("no dataset " + name);
      frame.insert(frame.begin(), T);
      if (r.shape(name) != frame)
        throw std::runtime_error(name + " has shape " + shapeText(r.shape(name)) + ", expected " +
                                 shapeText(frame));
      if (r.dtype(name) != type) throw std::runtime_error(name + " has the wrong element type");
    };
    for (const Expect& e : perTick()) expectShape(e.name, e.type, e.frame);
    // Since 0.x (DAgger): datasets collected before it lack it.
    if (have.count("/ego/applied_action")) expectShape("/ego/applied_action", Dtype::F32, {2});
    // Cameras: every camera of the rig with its four images of one size.
    int cameras = 0;
    for (const std::string& n : names) {
      const std::string suffix = "/intrinsics";
      if (n.rfind("/cameras/", 0) != 0 || n.size() < suffix.size() ||
          n.compare(n.size() - suffix.size(), suffix.size(), suffix) != 0)
        continue;
      ++cameras;
      const std::string base = n.substr(0, n.size() - suffix.size());
      if (r.shape(n) != std::vector<size_t>{3, 3} || !have.count(base + "/extrinsics") ||
          r.shape(base + "/extrinsics") != std::vector<size_t>{4, 4})
        throw std::runtime_error(base + ": intrinsics / extrinsics missing or misshapen");
      if (!have.count(base + "/rgb")) throw std::runtime_error("no dataset " + base + "/rgb");
      const std::vector<size_t> rgb = r.shape(base + "/rgb");
      if (rgb.size() != 4 || rgb[3] != 3)
        throw std::runtime_error(base + "/rgb has shape " + shapeText(rgb));
      expectShape(base + "/rgb", Dtype::U8, {rgb[1], rgb[2], 3});
      expectShape(base + "/depth_mm", Dtype::U16, {rgb[1], rgb[2]});
      expectShape(base + "/semantic", Dtype::U8, {rgb[1], rgb[2]});
      expectShape(base + "/instance", Dtype::U32, {rgb[1], rgb[2]});
    }
    if (cameras == 0) throw std::runtime_error("no cameras");
    // Actor rows indexed per tick by (first, count).
    const std::vector<uint8_t> fb = r.read("/actors/first"), cb = r.read("/actors/count");
    uint64_t rows = 0;
    for (size_t i = 0; i < T; ++i) {
      uint32_t first, count;
      std::memcpy(&first, fb.data() + 4 * i, 4);
      std::memcpy(&count, cb.data() + 4 * i, 4);
      if (first != rows)
        throw std::runtime_error("/actors/first at frame " + std::to_string(i) +
                                 " does not follow the counts");
      rows += count;
    }
    const size_t have_rows = have.count("/actors/rows") ? r.shape("/actors/rows").at(0) : 0;
    if (have_rows != rows)
      throw std::runtime_error("/actors/rows has " + std::to_string(have_rows) +
                               " rows, the counts say " + std::to_string(rows));
    // Every chunk decodes, and no float is NaN or infinite.
    for (const std::string& n : names) {
      if (r.shape(n).empty() || r.shape(n)[0] == 0) continue;
      const std::string at = readAllFrames(r, n);
      if (!at.empty()) throw std::runtime_error("NaN or infinity in " + n + " " + at);
    }
    Cleaning clean;
    clean.usable = r.read("/usable");
    clean.discarded = r.stringAttribute("discarded");
    const uint64_t n = clean.usableFrames();
    if (n != m.usable_frames)
      throw std::runtime_error(std::to_string(n) + " usable frames, the manifest says " +
                               std::to_string(m.usable_frames));
  } catch (const std::exception& e) {
    why.push_back(e.what());
  }
  std::string out;
  for (const std::string& w : why) out += (out.empty() ? "" : "; ") + w;
  return out;
}

}  // namespace

VerifyResult verifyDataset(const std::string& dir) {
  const Manifest m = readManifest(dir);
  VerifyResult res;
  std::set<std::string> listed;
  for (const ManifestEpisode& e : m.episodes) {
    listed.insert(e.file);
    const std::string why = checkEpisode((fs::path(dir) / e.file).string(), e);
    ++res.episodes;
    if (!why.empty()) {
      res.bad.emplace_back(e.file, why);
      continue;
    }
    res.frames += e.usable_frames;
  }
  std::vector<std::string> strays;
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.path().extension() == ".h5" && !listed.count(entry.path().filename().string()))
      strays.push_back(entry.path().filename().string());
  std::sort(strays.begin(), strays.end());
  for (const std::string& s : strays)
    res.bad.emplace_back(s, "not in the manifest (rerun the collect command to list it)");
  return res;
}

// ---------------------------------------------------------------------------
// stats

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
  PlotPanel panel(const std::string& title, const std::string& xlabel) const {
    PlotPanel p;
    p.kind = PlotPanel::Kind::Bars;
    p.title = title;
    p.xlabel = xlabel;
    p.ylabel = "frames";
    PlotSeries s;
    for (size_t i = 0; i < counts.size(); ++i) {
      char buf[24];
      std::snprintf(buf, sizeof buf, "%g",
                    lo + (hi - lo) * static_cast<double>(i) / static_cast<double>(counts.size()));
      p.categories.push_back(buf);
      s.y.push_back(static_cast<double>(counts[i]));
    }
    p.series.push_back(s);
    return p;
  }
};

template <typename T>
T at(const std::vector<uint8_t>& b, size_t i) {
  T v;
  std::memcpy(&v, b.data() + i * sizeof(T), sizeof(T));
  return v;
}

PlotPanel barsOf(const std::string& title, const std::string& ylabel,
                 const std::vector<std::pair<std::string, double>>& kv) {
  PlotPanel p;
  p.kind = PlotPanel::Kind::Bars;
  p.title = title;
  p.ylabel = ylabel;
  PlotSeries s;
  for (const auto& [k, v] : kv) {
    p.categories.push_back(k);
    s.y.push_back(v);
  }
  p.series.push_back(s);
  return p;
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
  std::vector<uint64_t> commands = std::vector<uint64_t>(6, 0);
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

json datasetStats(const std::string& dir, const std::string& plots_dir) {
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
  std::vector<std::pair<std::string, double>> class_kv, cmd_kv, town_kv, weather_kv;
  for (int k = 0; k < kBevClasses; ++k) {
    const double f = st.classes.share(k);
    classes[bevClassName(k)] = f;
    class_kv.emplace_back(bevClassName(k), f);
  }
  for (size_t c = 0; c < st.commands.size(); ++c) {
    const char* name = commandName(static_cast<Command>(c));
    cmds[name] = st.commands[c];
    cmd_kv.emplace_back(name, static_cast<double>(st.commands[c]));
  }
  for (const auto& [k, v] : per_town) town_kv.emplace_back(k, static_cast<double>(v));
  for (const auto& [k, v] : per_weather) weather_kv.emplace_back(k, static_cast<double>(v));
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
  if (!plots_dir.empty()) {
    fs::create_directories(plots_dir);
    std::vector<PlotPanel> panels = {
        barsOf("usable frames per town", "frames", town_kv),
        barsOf("usable frames per weather", "frames", weather_kv),
        barsOf("BEV class frequency (share of pixels)", "share", class_kv),
        st.speed.panel("speed", "m/s"),
        st.steer.panel("steering", "steer"),
        st.accel.panel("acceleration (throttle > 0, brake < 0)", "action"),
        barsOf("high-level commands", "frames", cmd_kv)};
    writePlots((fs::path(plots_dir) / "stats.png").string(), panels, 3);
    out["plots"] = (fs::path(plots_dir) / "stats.png").string();
  }
  return out;
}

}  // namespace dt
