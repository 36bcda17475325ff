#include "agents/dataset/dataset.h"

#include <openssl/evp.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "world/bev.h"
#include "world/episode_file.h"
#include "world/util/input_error.h"
#include "world/util/json_value.h"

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
  if (end_reason == "route deviation" && rule.discard_deviation) {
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
  json e = {{"file", file},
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
  if (e["role"] == "branch") {
    e["parent"] = r.stringAttribute("parent");
    e["fork_tick"] = static_cast<uint64_t>(r.numberAttribute("fork_tick"));
    e["branch"] = r.stringAttribute("branch");
    e["lead_frames"] = static_cast<uint64_t>(r.numberAttribute("lead_frames"));
  }
  return e;
}

Manifest readManifest(const std::string& dir) {
  const std::string path = (fs::path(dir) / "manifest.json").string();
  if (!fs::exists(path)) throw InputError(path + ": no manifest (not a dreamtown dataset)");
  json j;
  try {
    std::ifstream(path) >> j;
    Manifest m;
    m.version = jsonValue<int>(j.at("version"), path + ": 'version'");
    m.settings = j.value("settings", json::object());
    for (const json& e : j.at("episodes")) {
      ManifestEpisode ep;
      ep.file = e.at("file").get<std::string>();
      ep.town = e.at("town").get<std::string>();
      ep.weather = e.at("weather").get<std::string>();
      ep.rig = e.at("rig").get<std::string>();
      ep.planner = e.at("planner").get<std::string>();
      ep.role = e.at("role").get<std::string>();
      ep.vehicle = jsonValue<int>(e.at("vehicle"), path + ": 'vehicle'");
      ep.sha256 = e.at("sha256").get<std::string>();
      ep.seed = jsonValue<uint64_t>(e.at("seed"), path + ": 'seed'");
      ep.ticks = jsonValue<uint64_t>(e.at("ticks"), path + ": 'ticks'");
      ep.episode = jsonValue<int>(e.at("episode"), path + ": 'episode'");
      ep.hz = e.at("hz").get<double>();
      ep.usable_frames = jsonValue<uint64_t>(e.at("usable_frames"), path + ": 'usable_frames'");
      if (!e.at("discarded").is_null()) ep.discarded = e.at("discarded").get<std::string>();
      if (ep.role == "branch") {
        ep.parent = e.at("parent").get<std::string>();
        ep.branch = e.at("branch").get<std::string>();
        ep.fork_tick = jsonValue<uint64_t>(e.at("fork_tick"), path + ": 'fork_tick'");
        ep.lead_frames = jsonValue<uint64_t>(e.at("lead_frames"), path + ": 'lead_frames'");
      }
      for (const json& s : e.at("usable"))
        ep.usable.emplace_back(jsonValue<uint64_t>(s.at(0), path + ": 'usable'"),
                               jsonValue<uint64_t>(s.at(1), path + ": 'usable'"));
      m.episodes.push_back(std::move(ep));
    }
    m.frames = jsonValue<uint64_t>(j.at("frames"), path + ": 'frames'");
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
  const std::vector<int> looks = rendererVersions(all);
  if (looks.size() > 1)
    spdlog::warn(
        "{}: the datasets' images come from {} renderer versions ({} and {}): two looks "
        "are mixed",
        dirs, looks.size(), looks.front(), looks.back());
  return all;
}

std::vector<int> rendererVersions(const Manifest& m) {
  std::vector<int> out;
  const auto add = [&](const json& s) {
    const int v = s.is_object() ? s.value("renderer_version", 1) : 1;
    if (std::find(out.begin(), out.end(), v) == out.end()) out.push_back(v);
  };
  if (m.settings.is_array())
    for (const json& s : m.settings) add(s);
  else
    add(m.settings);
  return out;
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
}  // namespace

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

namespace {

// What is wrong with a branch beside its parent (both whole): the parent
// must be listed and long enough, and the branch's lead-in must be the
// parent's frames before the fork (the ego's pose and BEV label), as a
// deterministic fork makes them.
std::string checkBranch(const std::string& dir, const ManifestEpisode& b,
                        const std::map<std::string, const ManifestEpisode*>& by_file) {
  const auto it = by_file.find(b.parent);
  if (it == by_file.end()) return "its parent " + b.parent + " is not in the manifest";
  const ManifestEpisode& p = *it->second;
  if (b.lead_frames > b.fork_tick || b.fork_tick > p.ticks || b.lead_frames > b.ticks)
    return "fork_tick " + std::to_string(b.fork_tick) + " and lead_frames " +
           std::to_string(b.lead_frames) + " do not fit its parent's " + std::to_string(p.ticks) +
           " frames and its own " + std::to_string(b.ticks);
  if (b.lead_frames == 0) return "";
  EpisodeReader rb((fs::path(dir) / b.file).string()), rp((fs::path(dir) / p.file).string());
  const size_t from = b.parentFrame(0);
  for (const char* field : {"/ego/pose", "/bev/label"})
    if (rb.frames(field, 0, b.lead_frames) != rp.frames(field, from, b.lead_frames))
      return std::string("its first ") + std::to_string(b.lead_frames) + " frames' " + field +
             " differ from its parent's frames " + std::to_string(from) + "-" +
             std::to_string(b.fork_tick - 1);
  return "";
}

}  // namespace

VerifyResult verifyDataset(const std::string& dir) {
  const Manifest m = readManifest(dir);
  VerifyResult res;
  std::map<std::string, const ManifestEpisode*> by_file;
  std::map<std::string, std::string> why;  // by file: what is wrong with it, if anything
  for (const ManifestEpisode& e : m.episodes) {
    by_file[e.file] = &e;
    why[e.file] = checkEpisode((fs::path(dir) / e.file).string(), e);
  }
  for (const ManifestEpisode& e : m.episodes) {
    std::string bad = why[e.file];
    if (bad.empty() && e.role == "branch")
      bad = why.count(e.parent) && !why[e.parent].empty() ? "its parent " + e.parent + " is bad"
                                                          : checkBranch(dir, e, by_file);
    ++res.episodes;
    if (!bad.empty()) {
      res.bad.emplace_back(e.file, bad);
      continue;
    }
    res.frames += e.usable_frames;
  }
  std::vector<std::string> strays;
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.path().extension() == ".h5" && !by_file.count(entry.path().filename().string()))
      strays.push_back(entry.path().filename().string());
  std::sort(strays.begin(), strays.end());
  for (const std::string& s : strays)
    res.bad.emplace_back(s, "not in the manifest (rerun the collect command to list it)");
  return res;
}

}  // namespace dt
