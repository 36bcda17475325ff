// Config files are read strictly: a key the reader does not know (a typo
// such as `vejicles`) is an error naming it, its line and the valid keys,
// never silently ignored; a value of the wrong type names its key.
#pragma once

#include <yaml-cpp/yaml.h>

#include <string>
#include <vector>

namespace dt {

// Throws InputError "WHERE: line L: unknown key 'K' (did you mean 'V'?); valid: ..."
// for the first key of the map `n` not in `valid`, or when `n` is not a map.
void checkYamlKeys(const YAML::Node& n, const std::vector<std::string>& valid,
                   const std::string& where);

// The closest of `valid` to `key` by edit distance, when within two edits
// (or a third of the key's length); empty when none is.
std::string closestKey(const std::string& key, const std::vector<std::string>& valid);

// n[key] as T; throws InputError "WHERE: KEY must be WHAT (line L)" when it is not.
template <class T>
T yamlValue(const YAML::Node& n, const std::string& key, const std::string& what,
            const std::string& where);

}  // namespace dt
