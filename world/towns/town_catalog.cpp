// The town catalogue: the named towns of the train / test split, and how a
// user's town spec (a name, a style, STYLE:SEED or an OpenDRIVE file)
// becomes a Town.
#include "world/towns/town_catalog.h"

#include <algorithm>
#include <cctype>
#include <memory>

#include "world/towns/opendrive_import.h"

namespace dt {

const std::vector<NamedTown>& namedTowns() {
  static const std::vector<NamedTown> t{
      {"Harbor", "grid", "train", "downtown grid with signalised crossings", 11},
      {"Maple", "village", "train", "village of narrow streets and stop signs", 23},
      {"Bayview", "suburb", "train", "suburb with a curved arterial and a roundabout", 37},
      {"Ringwood", "roundabout", "train", "roundabout centre inside a bowed loop", 41},
      {"Metro", "avenues", "test", "held-out multi-lane avenue downtown", 53},
      {"Orbit", "radial", "test", "held-out radial town with a ring road", 67},
  };
  return t;
}

std::string validTownNames() {
  std::string s;
  for (const auto& t : namedTowns()) s += (s.empty() ? "" : ", ") + t.name;
  s += "; or a style [";
  std::string st;
  for (const auto& x : townStyles()) st += (st.empty() ? "" : ", ") + x.name;
  return s + st + "] optionally with a seed as STYLE:SEED; or an OpenDRIVE file PATH.xodr";
}

std::vector<std::string> townsOfSplit(const std::string& split) {
  std::vector<std::string> out;
  for (const auto& t : namedTowns())
    if (t.split == split) out.push_back(t.name);
  return out;
}

std::string townSplit(const std::string& name) {
  for (const auto& t : namedTowns())
    if (t.name == name) return t.split;
  return "";
}

uint64_t parseSeed(const std::string& text, const std::string& what) {
  size_t used = 0;
  unsigned long long v = 0;
  bool ok = !text.empty() && std::all_of(text.begin(), text.end(), ::isdigit);
  if (ok) {
    try {
      v = std::stoull(text, &used);
    } catch (...) {
      ok = false;
    }
  }
  if (!ok || used != text.size())
    throw InputError(what + ": '" + text +
                     "' is not a valid seed (expected an integer in [0, 2^64))");
  return v;
}

std::optional<TownSpec> findTownSpec(const std::string& spec, const std::string& what) {
  if (isOpenDrivePath(spec)) return TownSpec{nullptr, "opendrive", std::nullopt};
  for (const auto& t : namedTowns())
    if (t.name == spec) return TownSpec{&t, t.style, std::nullopt};
  TownSpec out;
  const size_t colon = spec.find(':');
  out.style = spec.substr(0, colon);
  if (!isTownStyle(out.style)) return std::nullopt;
  if (colon != std::string::npos) out.seed = parseSeed(spec.substr(colon + 1), what + " " + spec);
  return out;
}

bool isOpenDrivePath(const std::string& spec) {
  return spec.size() > 5 && spec.compare(spec.size() - 5, 5, ".xodr") == 0;
}

TownPtr makeTown(const std::string& spec, std::optional<uint64_t> seed) {
  if (isOpenDrivePath(spec)) return std::make_shared<const Town>(odr::importOpenDrive(spec));
  const std::optional<TownSpec> t = findTownSpec(spec);
  if (!t) throw InputError("unknown town '" + spec + "'; valid: " + validTownNames());
  if (t->named) {
    const uint64_t s = seed.value_or(t->named->seed);
    return std::make_shared<const Town>(
        generateTown(t->style, s, seed ? t->style + ":" + std::to_string(s) : t->named->name));
  }
  return std::make_shared<const Town>(generateTown(t->style, seed.value_or(t->seed.value_or(1))));
}

}  // namespace dt
