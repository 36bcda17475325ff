// splitmix64's step: a well-spread 64-bit number from any other, for seeds
// derived from (dataset seed, episode, fork, ...) by adding and mixing.
#pragma once

#include <cstdint>

namespace dt {

inline uint64_t mix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

}  // namespace dt
