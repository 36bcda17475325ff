// The named towns (train / test split) and the procedural styles behind them
// (town_styles.cpp), and how a user's town spec becomes a Town (town_catalog.cpp).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "world/town.h"
#include "world/util/input_error.h"

namespace dt {

struct TownStyle {
  std::string name, description;
};
struct NamedTown {
  std::string name, style, split, description;
  uint64_t seed;
};

const std::vector<TownStyle>& townStyles();
// Whether `name` is a procedural style that generateTown builds.
bool isTownStyle(const std::string& name);
const std::vector<NamedTown>& namedTowns();
std::string validTownNames();  // for error messages
// The named towns of a split ("train" or "test"), in the catalogue's order.
std::vector<std::string> townsOfSplit(const std::string& split);

// Generates a town from a style and seed.
Town generateTown(const std::string& style, uint64_t seed, const std::string& name = "");

// A user's town spec read without generating the town: a named town
// ("Harbor"), a style ("grid"), "style:seed" or an OpenDRIVE file ("a/b.xodr",
// style "opendrive"; the file is read when the town is made).
struct TownSpec {
  const NamedTown* named = nullptr;  // set for a named town
  std::string style;
  std::optional<uint64_t> seed;  // the seed after the colon, if any
};
// nullopt when the name is neither a named town nor a style; throws InputError
// (naming `what` and the spec) when the seed after the colon is malformed.
std::optional<TownSpec> findTownSpec(const std::string& spec, const std::string& what = "--town");

// Whether a town spec names an OpenDRIVE file (ends in .xodr).
bool isOpenDrivePath(const std::string& spec);

// Resolves a user's town spec (see TownSpec). `seed` overrides the seed of
// either. Throws InputError.
TownPtr makeTown(const std::string& spec, std::optional<uint64_t> seed = std::nullopt);

// "train", "test" or "" for a procedural town.
std::string townSplit(const std::string& name);

// Parses a non-negative integer seed; throws InputError naming `what`.
uint64_t parseSeed(const std::string& text, const std::string& what = "--seed");

}  // namespace dt
