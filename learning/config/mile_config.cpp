#include "learning/config/mile_config.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <stdexcept>

namespace dt {

namespace {

// One settable key: how to read it into a MileConfig and write it back out.
struct Field {
  std::string key;
  std::string valid;                                        // what a value must be, for the error
  std::function<bool(MileConfig&, const YAML::Node&)> set;  // false: a bad value
  std::function<YAML::Node(const MileConfig&)> get;
};

template <class T>
bool parse(const YAML::Node& n, T& out) {
  if (!n.IsScalar()) return false;
  try {
    out = n.as<T>();
  } catch (const YAML::Exception&) {
    return false;
  }
  return true;
}

template <class T>
bool parse(const YAML::Node& n, std::vector<T>& out) {
  if (!n.IsSequence()) return false;
  out.clear();
  for (const auto& e : n) {
    T v{};
    if (!parse(e, v)) return false;
    out.push_back(v);
  }
  return true;
}

// Numbers as the shortest text that reads back the same.
YAML::Node toNode(double v) {
  char buf[32];
  for (int digits = 6; digits <= 17; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return YAML::Node(std::string(buf));
}
YAML::Node toNode(int v) { return YAML::Node(v); }
YAML::Node toNode(bool v) { return YAML::Node(v); }
YAML::Node toNode(const std::string& v) { return YAML::Node(v); }
template <class T>
YAML::Node toNode(const std::vector<T>& v) {
  YAML::Node n(YAML::NodeType::Sequence);
  for (const T& x : v) n.push_back(toNode(x));
  return n;
}

// `ref` is a generic lambda giving the member of a (const or not) MileConfig.
template <class T, class Ref, class Check>
Field field(std::string key, std::string valid, Ref ref, Check ok) {
  Field f;
  f.key = std::move(key);
  f.valid = std::move(valid);
  f.set = [ref, ok](MileConfig& c, const YAML::Node& n) {
    T v{};
    if (!parse(n, v) || !ok(v)) return false;
    ref(c) = v;
    return true;
  };
  f.get = [ref](const MileConfig& c) { return toNode(ref(c)); };
  return f;
}

bool positive(int v) { return v > 0; }
bool positiveD(double v) { return v > 0; }
bool nonNegative(int v) { return v >= 0; }
bool nonNegativeD(double v) { return v >= 0; }
bool any(bool) { return true; }
bool unit(double v) { return v >= 0 && v < 1; }
bool openUnit(double v) { return v > 0 && v < 1; }
bool halfOpenUnit(double v) { return v > 0 && v <= 1; }
bool finite(double v) { return std::isfinite(v); }
bool precisionName(const std::string& v) { return v == "fp32" || v == "bf16"; }
bool stages(const std::vector<int>& v) {
  if (v.size() != 4) return false;
  for (int x : v)
    if (x <= 0) return false;
  return true;
}
bool widths(const std::vector<int>& v) {
  for (int x : v)
    if (x <= 0) return false;
  return true;
}
bool nonEmptyWidths(const std::vector<int>& v) { return !v.empty() && widths(v); }
// Per-class weights: exactly n numbers, each >= 0.
auto classWeights(size_t n) {
  return [n](const std::vector<double>& v) {
    if (v.size() != n) return false;
    for (double x : v)
      if (!(x >= 0)) return false;
    return true;
  };
}

const char* kPos = "a positive integer";
const char* kPosD = "a positive number";
const char* kNonNeg = "an integer >= 0";
const char* kNonNegD = "a number >= 0";
const char* kBool = "true or false";
const char* kStages = "a list of 4 positive integers";

#define DT_REF(member) \
  [](auto& c) -> auto& { return c.member; }

const std::vector<Field>& fields() {
  static const std::vector<Field> f = {
      field<int>("image.height", "a positive multiple of 8", DT_REF(image.height),
                 [](int v) { return v > 0 && v % 8 == 0; }),
      field<int>("image.width", "a positive multiple of 8", DT_REF(image.width),
                 [](int v) { return v > 0 && v % 8 == 0; }),
      field<int>("sequence.length", kPos, DT_REF(sequence.length), positive),
      field<double>("sequence.frequency_hz", kPosD, DT_REF(sequence.frequency_hz), positiveD),
      field<double>("sequence.standstill_keep", "a number in (0, 1]",
                    DT_REF(sequence.standstill_keep), halfOpenUnit),
      field<double>("sequence.standstill_speed", kNonNegD, DT_REF(sequence.standstill_speed),
                    nonNegativeD),
      field<int>("batch_size", kPos, DT_REF(batch_size), positive),
      field<std::vector<int>>("encoder.widths", kStages, DT_REF(encoder.widths), stages),
      field<int>("encoder.features", kPos, DT_REF(encoder.features), positive),
      field<int>("encoder.lift_stride", "8 or 4", DT_REF(encoder.lift_stride),
                 [](int v) { return v == 8 || v == 4; }),
      field<int>("depth.bins", kPos, DT_REF(depth.bins), positive),
      field<double>("depth.min", kPosD, DT_REF(depth.min), positiveD),
      field<double>("depth.max", kPosD, DT_REF(depth.max), positiveD),
      field<int>("bev.size", kPos, DT_REF(bev.size), positive),
      field<double>("bev.resolution", kPosD, DT_REF(bev.resolution), positiveD),
      field<double>("bev.ego_row", "a number", DT_REF(bev.ego_row), finite),
      field<double>("bev.ego_col", "a number", DT_REF(bev.ego_col), finite),
      field<int>("bev.feature_downsample", kPos, DT_REF(bev.feature_downsample), positive),
      field<double>("bev.z_min", "a number", DT_REF(bev.z_min), finite),
      field<double>("bev.z_max", "a number", DT_REF(bev.z_max), finite),
      field<int>("route.size", kPos, DT_REF(route.size), positive),
      field<std::vector<int>>("route.widths", kStages, DT_REF(route.widths), stages),
      field<int>("route.features", kPos, DT_REF(route.features), positive),
      field<int>("speed.features", kPos, DT_REF(speed.features), positive),
      field<double>("speed.normalisation", kPosD, DT_REF(speed.normalisation), positiveD),
      field<std::vector<int>>("compress.widths", kStages, DT_REF(compress.widths), stages),
      field<int>("embedding", kPos, DT_REF(embedding), positive),
      field<int>("rssm.hidden", kPos, DT_REF(rssm.hidden), positive),
      field<int>("rssm.state", kPos, DT_REF(rssm.state), positive),
      field<int>("rssm.action_latent", kPos, DT_REF(rssm.action_latent), positive),
      field<double>("rssm.min_std", kPosD, DT_REF(rssm.min_std), positiveD),
      field<double>("rssm.observation_dropout", "a number in [0, 1)",
                    DT_REF(rssm.observation_dropout), unit),
      field<bool>("rssm.own_actions", kBool, DT_REF(rssm.own_actions), any),
      field<int>("bev_decoder.constant_size", kPos, DT_REF(bev_decoder.constant_size), positive),
      field<std::vector<int>>("bev_decoder.widths", "a non-empty list of positive integers",
                              DT_REF(bev_decoder.widths), nonEmptyWidths),
      field<std::vector<int>>("image_decoder.widths", "a non-empty list of positive integers",
                              DT_REF(image_decoder.widths), nonEmptyWidths),
      field<std::vector<int>>("policy.widths", "a list of positive integers", DT_REF(policy.widths),
                              widths),
      field<bool>("policy.reads_embedding", kBool, DT_REF(policy.reads_embedding), any),
      field<bool>("policy.reads_lifted", kBool, DT_REF(policy.reads_lifted), any),
      field<int>("imagination.steps", kNonNeg, DT_REF(imagination.steps), nonNegative),
      field<int>("imagination.samples", kPos, DT_REF(imagination.samples), positive),
      field<double>("loss.action", kNonNegD, DT_REF(loss.action), nonNegativeD),
      field<double>("loss.action_obstacle_weight", kPosD, DT_REF(loss.action_obstacle_weight),
                    positiveD),
      field<double>("loss.segmentation", kNonNegD, DT_REF(loss.segmentation), nonNegativeD),
      field<double>("loss.top_k", "a number in (0, 1]", DT_REF(loss.top_k), halfOpenUnit),
      field<std::vector<double>>("loss.class_weights", "a list of 8 numbers >= 0",
                                 DT_REF(loss.class_weights), classWeights(8)),
      field<double>("loss.instance", kNonNegD, DT_REF(loss.instance), nonNegativeD),
      field<double>("loss.centre", kNonNegD, DT_REF(loss.centre), nonNegativeD),
      field<double>("loss.offset", kNonNegD, DT_REF(loss.offset), nonNegativeD),
      field<double>("loss.kl", kNonNegD, DT_REF(loss.kl), nonNegativeD),
      field<double>("loss.kl_balancing", "a number in [0, 1]", DT_REF(loss.kl_balancing),
                    [](double v) { return v >= 0 && v <= 1; }),
      field<double>("loss.image", kNonNegD, DT_REF(loss.image), nonNegativeD),
      field<double>("loss.depth", kNonNegD, DT_REF(loss.depth), nonNegativeD),
      field<double>("loss.lifted", kNonNegD, DT_REF(loss.lifted), nonNegativeD),
      field<double>("loss.camera_segmentation", kNonNegD, DT_REF(loss.camera_segmentation),
                    nonNegativeD),
      field<std::vector<double>>("loss.camera_class_weights", "a list of 7 numbers >= 0",
                                 DT_REF(loss.camera_class_weights), classWeights(7)),
      field<double>("loss.obstacle_gap", kNonNegD, DT_REF(loss.obstacle_gap), nonNegativeD),
      field<double>("optimiser.lr", kPosD, DT_REF(optimiser.lr), positiveD),
      field<double>("optimiser.weight_decay", kNonNegD, DT_REF(optimiser.weight_decay),
                    nonNegativeD),
      field<double>("optimiser.beta1", "a number in [0, 1)", DT_REF(optimiser.beta1), unit),
      field<double>("optimiser.beta2", "a number in [0, 1)", DT_REF(optimiser.beta2), unit),
      field<double>("optimiser.eps", kPosD, DT_REF(optimiser.eps), positiveD),
      field<double>("optimiser.pct_start", "a number in (0, 1)", DT_REF(optimiser.pct_start),
                    openUnit),
      field<double>("optimiser.grad_clip", "a number >= 0 (0 = off)", DT_REF(optimiser.grad_clip),
                    nonNegativeD),
      field<int>("optimiser.steps", kPos, DT_REF(optimiser.steps), positive),
      field<bool>("ablation.single_frame", kBool, DT_REF(ablation.single_frame), any),
      field<bool>("ablation.no_3d", kBool, DT_REF(ablation.no_3d), any),
      field<bool>("ablation.no_kl", kBool, DT_REF(ablation.no_kl), any),
      field<bool>("ablation.no_segmentation", kBool, DT_REF(ablation.no_segmentation), any),
      field<int>("seed", kNonNeg, DT_REF(seed), nonNegative),
      field<std::string>("precision", "fp32 or bf16", DT_REF(precision), precisionName),
  };
  return f;
}

#undef DT_REF

const Field* findField(const std::string& key) {
  for (const auto& f : fields())
    if (f.key == key) return &f;
  return nullptr;
}

std::string validKeys(const std::string& key) {
  // The keys of the group the unknown key names, when there is one.
  const std::string group = key.substr(0, key.find('.'));
  std::string in_group, all;
  for (const auto& f : fields()) {
    all += (all.empty() ? "" : ", ") + f.key;
    if (key.find('.') != std::string::npos && f.key.rfind(group + ".", 0) == 0)
      in_group += (in_group.empty() ? "" : ", ") + f.key;
  }
  return in_group.empty() ? all : in_group;
}

std::string show(const YAML::Node& n) {
  YAML::Emitter e;
  e.SetSeqFormat(YAML::Flow);
  e.SetMapFormat(YAML::Flow);
  e << n;
  return e.c_str();
}

void setKey(MileConfig& c, const std::string& key, const YAML::Node& value,
            const std::string& source) {
  const Field* f = findField(key);
  if (!f)
    throw std::invalid_argument("MILE config: unknown key '" + key + "' (" + source +
                                "); valid: " + validKeys(key));
  if (!f->set(c, value))
    throw std::invalid_argument("MILE config: key '" + key + "' (" + source + ") is " +
                                show(value) + "; valid: " + f->valid);
}

// Dotted keys of every leaf; nested maps and dotted names mix freely.
void flatten(const YAML::Node& n, const std::string& prefix,
             std::vector<std::pair<std::string, YAML::Node>>& out, const std::string& source) {
  for (const auto& kv : n) {
    // A key that is a list or a mapping (`{widths: 16, [32, 64]: ...}`) names nothing.
    if (!kv.first.IsScalar())
      throw std::invalid_argument("MILE config: " + source + ", line " +
                                  std::to_string(kv.first.Mark().line + 1) + ": a key under '" +
                                  (prefix.empty() ? std::string("the top level") : prefix) +
                                  "' is not a name");
    const std::string key = (prefix.empty() ? "" : prefix + ".") + kv.first.Scalar();
    if (kv.second.IsMap())
      flatten(kv.second, key, out, source);
    else
      out.emplace_back(key, kv.second);
  }
}

void apply(MileConfig& c, const YAML::Node& n, const std::string& source) {
  if (!n || n.IsNull()) return;
  if (!n.IsMap())
    throw std::invalid_argument("MILE config: " + source + " is not a mapping of keys to values");
  std::vector<std::pair<std::string, YAML::Node>> leaves;
  flatten(n, "", leaves, source);
  for (const auto& [key, value] : leaves) setKey(c, key, value, source);
}

bool powerOfTwo(int v) { return v > 0 && (v & (v - 1)) == 0; }

void check(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("MILE config: " + what);
}

// What no single key can say about itself.
void validate(const MileConfig& c) {
  check(c.depth.max > c.depth.min, "depth.max must be > depth.min");
  check(c.bev.z_max > c.bev.z_min, "bev.z_max must be > bev.z_min");
  check(c.bev.size % c.bev.feature_downsample == 0,
        "bev.feature_downsample must divide bev.size (" + std::to_string(c.bev.size) + ")");
  if (c.hasBevDecoder()) {
    const int out = c.bev_decoder.outputSize();
    check(out <= c.bev.size && c.bev.size % out == 0 && powerOfTwo(c.bev.size / out),
          "bev_decoder.constant_size x 2^(len(bev_decoder.widths) - 1) = " + std::to_string(out) +
              " must be bev.size (" + std::to_string(c.bev.size) + ") / a power of two");
  }
  if (c.hasImageDecoder()) {
    const int up = 1 << (c.image_decoder.widths.size() - 1);
    check(c.image.height % up == 0 && c.image.width % up == 0,
          "image.height and image.width must be multiples of 2^(len(image_decoder.widths) - 1) "
          "= " +
              std::to_string(up) + " when loss.image > 0");
  }
  check(!(c.supervisesDepth() && c.ablation.no_3d),
        "loss.depth > 0 needs the lifting's depth distribution, which ablation.no_3d removes");
  check(!(c.supervisesLifted() && c.ablation.no_3d),
        "loss.lifted > 0 needs the lifted BEV feature grid, which ablation.no_3d removes");
  check(!c.policy.reads_lifted || c.supervisesLifted(),
        "policy.reads_lifted needs the lifted grid's head: set loss.lifted > 0");
  check(!c.policy.reads_lifted || c.hasRssm(),
        "policy.reads_lifted reads beside [h_t, s_t], which ablation.single_frame removes");
  const MileConfig::CellWindow w = c.liftedReadWindow();
  const long G = c.bev.featureSize();
  check(
      !c.policy.reads_lifted || (w.row0 >= 0 && w.row1 <= G && w.col0 >= 0 && w.col1 <= G),
      "policy.reads_lifted's window (25.6 m ahead, 4 m either side) must lie inside the BEV grid");
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  size_t from = 0;
  while (true) {
    const size_t at = s.find(sep, from);
    std::string item = s.substr(from, at == std::string::npos ? std::string::npos : at - from);
    const size_t a = item.find_first_not_of(" \t"), b = item.find_last_not_of(" \t");
    out.push_back(a == std::string::npos ? "" : item.substr(a, b - a + 1));
    if (at == std::string::npos) return out;
    from = at + 1;
  }
}

const YAML::Node& root() {
  static const YAML::Node r = YAML::Load(mileConfigText());
  return r;
}

std::string validPresets() {
  std::string s;
  for (const auto& p : milePresetNames()) s += (s.empty() ? "" : ", ") + p;
  return s + ", or a YAML file";
}

}  // namespace

MileConfig::CellWindow MileConfig::liftedReadWindow() const {
  // The ego's centre in the lifted grid's cells (edges at integers).
  const double cell = bev.resolution * bev.feature_downsample;  // metres
  const double row = (bev.ego_row + 0.5) / bev.feature_downsample,
               col = (bev.ego_col + 0.5) / bev.feature_downsample;
  return {std::lround(row - kLiftedReadAhead / cell), std::lround(row),
          std::lround(col - kLiftedReadHalfWidth / cell),
          std::lround(col + kLiftedReadHalfWidth / cell)};
}

std::vector<std::string> milePresetNames() {
  std::vector<std::string> names;
  for (const auto& kv : root()) {
    const std::string name = kv.first.as<std::string>();
    if (name != "defaults") names.push_back(name);
  }
  return names;
}

MileConfig loadMileConfig(const std::string& spec, const std::vector<std::string>& overrides) {
  MileConfig c;
  {
    std::vector<std::pair<std::string, YAML::Node>> leaves;
    flatten(root()["defaults"], "", leaves, "defaults");
    apply(c, root()["defaults"], "defaults");
    for (const auto& f : fields()) {
      bool found = false;
      for (const auto& l : leaves) found = found || l.first == f.key;
      if (!found) throw std::logic_error("configs/mile.yaml: defaults lack '" + f.key + "'");
    }
  }
  for (const std::string& item : split(spec, ',')) {
    if (item.empty())
      throw std::invalid_argument("MILE config: empty preset in '" + spec +
                                  "'; valid: " + validPresets());
    if (item != "defaults" && root()[item]) {
      apply(c, root()[item], "preset " + item);
    } else if (std::filesystem::is_regular_file(item)) {
      YAML::Node file;
      try {
        file = YAML::LoadFile(item);
      } catch (const YAML::Exception& e) {
        throw std::invalid_argument("MILE config: file " + item + ": " + e.what());
      }
      apply(c, file, "file " + item);
    } else {
      throw std::invalid_argument("MILE config: unknown preset '" + item +
                                  "'; valid: " + validPresets());
    }
    c.applied.push_back(item);
  }
  for (const std::string& o : overrides) {
    const size_t eq = o.find('=');
    if (eq == std::string::npos || eq == 0)
      throw std::invalid_argument("MILE config: override '" + o + "' is not key=value");
    YAML::Node value;
    try {
      value = YAML::Load(o.substr(eq + 1));
    } catch (const YAML::Exception& e) {
      throw std::invalid_argument("MILE config: override '" + o + "': " + e.what());
    }
    setKey(c, o.substr(0, eq), value, "override " + o);
  }
  validate(c);
  return c;
}

std::string mileConfigYaml(const MileConfig& c) {
  YAML::Node out(YAML::NodeType::Map);
  for (const auto& f : fields()) {
    const std::vector<std::string> path = split(f.key, '.');
    // yaml-cpp nodes are references: walk down by reassigning a handle.
    YAML::Node at = out;
    for (size_t i = 0; i + 1 < path.size(); ++i) {
      YAML::Node next = at[path[i]];
      at.reset(next);
    }
    at[path.back()] = f.get(c);
  }
  YAML::Emitter e;
  e.SetSeqFormat(YAML::Flow);
  e << out;
  return std::string("# MILE config resolved from: ") +
         [&] {
           std::string s;
           for (const auto& a : c.applied) s += (s.empty() ? "" : ",") + a;
           return s.empty() ? std::string("defaults") : s;
         }() +
         "\n" + e.c_str() + "\n";
}

}  // namespace dt
