// What is built from a Town alone (a World's static collision shapes, the
// traffic's junction conflicts), once per Town and shared while anything
// holds it: forks and episodes of one town then cost no rebuild. Held
// weakly, so it goes when its last user does.
#pragma once

#include <map>
#include <memory>
#include <mutex>

#include "world/town.h"

namespace dt {

// `build()` makes a std::shared_ptr<T> for `town`; each call site (each
// `build` type) keeps its own cache.
template <class T, class Build>
std::shared_ptr<T> sharedForTown(const Town& town, Build&& build) {
  static std::mutex mutex;
  static std::map<const Town*, std::weak_ptr<T>> cache;
  std::lock_guard<std::mutex> lock(mutex);
  for (auto it = cache.begin(); it != cache.end();)
    it = it->second.expired() ? cache.erase(it) : std::next(it);
  std::shared_ptr<T> held = cache[&town].lock();
  if (!held) {
    held = build();
    cache[&town] = held;
  }
  return held;
}

}  // namespace dt
