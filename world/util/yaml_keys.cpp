#include "world/util/yaml_keys.h"

#include <algorithm>
#include <cstdint>

#include "world/util/input_error.h"

namespace dt {

namespace {

size_t editDistance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diag = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

std::string lineOf(const YAML::Node& n) {
  const YAML::Mark m = n.Mark();
  return m.line >= 0 ? "line " + std::to_string(m.line + 1) : "";
}

}  // namespace

std::string closestKey(const std::string& key, const std::vector<std::string>& valid) {
  std::string best;
  size_t best_d = std::max<size_t>(2, key.size() / 3) + 1;
  for (const auto& v : valid) {
    const size_t d = editDistance(key, v);
    if (d < best_d) best_d = d, best = v;
  }
  return best;
}

void checkYamlKeys(const YAML::Node& n, const std::vector<std::string>& valid,
                   const std::string& where) {
  std::string list;
  for (const auto& v : valid) list += (list.empty() ? "" : ", ") + v;
  if (!n.IsMap())
    throw InputError(where + ": not a mapping of keys to values; valid keys: " + list);
  for (const auto& kv : n) {
    const std::string key = kv.first.as<std::string>();
    if (std::find(valid.begin(), valid.end(), key) != valid.end()) continue;
    const std::string near = closestKey(key, valid);
    const std::string line = lineOf(kv.first);
    throw InputError(where + ": " + (line.empty() ? "" : line + ": ") + "unknown key '" + key +
                     "'" + (near.empty() ? "" : " (did you mean '" + near + "'?)") +
                     "; valid: " + list);
  }
}

template <class T>
T yamlValue(const YAML::Node& n, const std::string& key, const std::string& what,
            const std::string& where) {
  const YAML::Node v = n[key];
  try {
    return v.as<T>();
  } catch (const YAML::Exception&) {
    const std::string line = lineOf(v);
    throw InputError(where + ": " + key + " must be " + what +
                     (line.empty() ? "" : " (" + line + ")"));
  }
}

template int yamlValue<int>(const YAML::Node&, const std::string&, const std::string&,
                            const std::string&);
template double yamlValue<double>(const YAML::Node&, const std::string&, const std::string&,
                                  const std::string&);
template uint64_t yamlValue<uint64_t>(const YAML::Node&, const std::string&, const std::string&,
                                      const std::string&);
template std::string yamlValue<std::string>(const YAML::Node&, const std::string&,
                                            const std::string&, const std::string&);
template std::vector<double> yamlValue<std::vector<double>>(const YAML::Node&, const std::string&,
                                                            const std::string&, const std::string&);
template std::vector<std::string> yamlValue<std::vector<std::string>>(const YAML::Node&,
                                                                      const std::string&,
                                                                      const std::string&,
                                                                      const std::string&);

}  // namespace dt
