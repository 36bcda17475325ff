#include "world/util/state_io.h"

namespace dt {

namespace {

constexpr char kMagic[8] = {'D', 'T', 'S', 'T', 'A', 'T', 'E', '\n'};
// Raised whenever what a state holds, or how, changes.
constexpr uint32_t kFormat = 1;

uint64_t fnv1a(const char* p, size_t n) {
  uint64_t h = 1469598103934665603ULL;
  for (size_t i = 0; i < n; ++i) {
    h ^= static_cast<unsigned char>(p[i]);
    h *= 1099511628211ULL;
  }
  return h;
}

}  // namespace

const std::string& stateBuild() {
  static const std::string s = std::string("dreamtown ") + DT_VERSION + " format " +
                               std::to_string(kFormat) + ", " + __VERSION__ + ", " +
                               std::to_string(8 * sizeof(void*)) + "-bit";
  return s;
}

std::string sealState(const std::string& kind, const std::string& payload) {
  StateWriter w;
  w.raw(kMagic, sizeof kMagic);
  w(stateBuild(), kind, static_cast<uint64_t>(payload.size()),
    fnv1a(payload.data(), payload.size()));
  w.raw(payload.data(), payload.size());
  return w.take();
}

std::string openState(const std::string& kind, const std::string& sealed, const std::string& what) {
  if (sealed.size() < sizeof kMagic || std::memcmp(sealed.data(), kMagic, sizeof kMagic) != 0)
    throw StateError(what + " is not a dreamtown state (it does not start as one)");
  StateReader r(sealed.data() + sizeof kMagic, sealed.size() - sizeof kMagic, what);
  std::string build, got_kind;
  r(build);
  if (build != stateBuild())
    throw StateError(what + " was saved by another build (" + build + "); this is " + stateBuild());
  r(got_kind);
  if (got_kind != kind)
    throw StateError(what + " is the state of a " + got_kind + ", not of a " + kind);
  uint64_t n = 0, sum = 0;
  r(n, sum);
  if (n != r.left())
    throw StateError(what + " is truncated or padded: its payload should be " + std::to_string(n) +
                     " bytes, " + std::to_string(r.left()) + " are there");
  std::string payload(r.left(), '\0');
  r.raw(payload.data(), payload.size());
  if (fnv1a(payload.data(), payload.size()) != sum)
    throw StateError(what + " is corrupted: its checksum does not match its bytes");
  return payload;
}

}  // namespace dt
