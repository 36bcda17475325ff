// The bytes of a simulation's state (docs/world.md, "Forks"): a writer and a
// reader that share one member list per class, and the sealed envelope a
// state travels in. A class lists its state once, in
//
//   template <class A> void state(A& a) { a(x_, y_, z_); }
//
// and A is a StateWriter when saving, a StateReader when loading. Numbers and
// enums go as their bytes, strings, vectors, maps, optionals and pairs
// element by element, anything else through its own state(). The reader
// never reads past its end and never makes a container larger than the bytes
// left could fill, so a damaged state is one StateError, never a crash.
#pragma once

#include <array>
#include <cstdint>
#include <cstring>
#include <map>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "world/util/input_error.h"

namespace dt {

// A state that cannot be read: truncated, corrupted, of another build, or
// made for something else (InputError: exit 2, ValueError in Python).
struct StateError : InputError {
  using InputError::InputError;
};

namespace state_detail {
template <class T, class A, class = void>
struct HasState : std::false_type {};
template <class T, class A>
struct HasState<T, A, std::void_t<decltype(std::declval<T&>().state(std::declval<A&>()))>>
    : std::true_type {};
// Or a free stateOf(a, v), found by ADL (for a struct with a member named state).
template <class T, class A, class = void>
struct HasFreeState : std::false_type {};
template <class T, class A>
struct HasFreeState<T, A, std::void_t<decltype(stateOf(std::declval<A&>(), std::declval<T&>()))>>
    : std::true_type {};
// A fixed-size Eigen vector or matrix (Vec2), without including Eigen here.
template <class T, class = void>
struct IsFixedMatrix : std::false_type {};
template <class T>
struct IsFixedMatrix<T, std::void_t<decltype(T::SizeAtCompileTime), typename T::Scalar,
                                    decltype(std::declval<T&>().data())>>
    : std::bool_constant<(T::SizeAtCompileTime > 0)> {};
}  // namespace state_detail

class StateWriter {
 public:
  static constexpr bool kLoading = false;
  template <class... T>
  void operator()(const T&... v) {
    (put(v), ...);
  }
  // Bytes as they are in memory (a Bullet struct of this build).
  void raw(const void* p, size_t n) {
    if (n > 0) out_.append(static_cast<const char*>(p), n);  // an empty vector's data() may be null
  }
  const std::string& bytes() const { return out_; }
  std::string take() { return std::move(out_); }

 private:
  void count(size_t n) { put(static_cast<uint64_t>(n)); }
  template <class T>
  void put(const T& v) {
    if constexpr (std::is_arithmetic_v<T> || std::is_enum_v<T>) {
      raw(&v, sizeof v);
    } else if constexpr (state_detail::IsFixedMatrix<T>::value) {
      raw(v.data(), sizeof(typename T::Scalar) * T::SizeAtCompileTime);
    } else if constexpr (state_detail::HasState<T, StateWriter>::value) {
      const_cast<T&>(v).state(*this);  // state() only reads when A is a writer
    } else if constexpr (state_detail::HasFreeState<T, StateWriter>::value) {
      stateOf(*this, const_cast<T&>(v));
    } else {
      putOther(v);
    }
  }
  void putOther(const std::string& s) {
    count(s.size());
    raw(s.data(), s.size());
  }
  template <class T>
  void putOther(const std::vector<T>& v) {
    count(v.size());
    if constexpr (std::is_arithmetic_v<T> && !std::is_same_v<T, bool>)
      raw(v.data(), v.size() * sizeof(T));
    else
      for (const T& x : v) put(x);
  }
  void putOther(const std::vector<bool>& v) {
    count(v.size());
    for (bool x : v) put(x);
  }
  template <class K, class V>
  void putOther(const std::map<K, V>& m) {
    count(m.size());
    for (const auto& [k, v] : m) put(k), put(v);
  }
  template <class T>
  void putOther(const std::optional<T>& o) {
    put(o.has_value());
    if (o) put(*o);
  }
  void putOther(const std::mt19937_64& g) {
    std::ostringstream o;
    o << g;
    putOther(o.str());
  }
  template <class T, size_t N>
  void putOther(const std::array<T, N>& v) {
    for (const T& x : v) put(x);
  }
  template <class T, class U>
  void putOther(const std::pair<T, U>& p) {
    put(p.first), put(p.second);
  }
  std::string out_;
};

class StateReader {
 public:
  static constexpr bool kLoading = true;
  // `what` names the state in errors ("Env state").
  StateReader(const std::string& bytes, std::string what)
      : p_(bytes.data()), end_(bytes.data() + bytes.size()), what_(std::move(what)) {}
  StateReader(const char* data, size_t n, std::string what)
      : p_(data), end_(data + n), what_(std::move(what)) {}
  template <class... T>
  void operator()(T&... v) {
    (get(v), ...);
  }
  void raw(void* p, size_t n) {
    need(n);
    if (n == 0) return;  // an empty vector's data() may be null
    std::memcpy(p, p_, n);
    p_ += n;
  }
  size_t left() const { return static_cast<size_t>(end_ - p_); }
  // A size, checked against the bytes left: each element takes >= min_bytes.
  size_t count(size_t min_bytes = 1) {
    uint64_t n = 0;
    get(n);
    if (min_bytes > 0 && n > left() / min_bytes) fail("a count of " + std::to_string(n));
    return static_cast<size_t>(n);
  }
  // A value read must be one of n (an index, an enum); else the state is bad.
  void check(bool ok, const std::string& what) {
    if (!ok) fail(what);
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw StateError(what_ + " is damaged: " + what + " at byte " + std::to_string(consumed()) +
                     " does not fit");
  }
  // Throws unless every byte was read.
  void finish() const {
    if (p_ != end_)
      throw StateError(what_ + " is damaged: " + std::to_string(left()) +
                       " bytes left over after its end");
  }

 private:
  size_t consumed() const { return static_cast<size_t>(total_ - static_cast<size_t>(end_ - p_)); }
  void need(size_t n) const {
    if (n > left())
      throw StateError(what_ + " is truncated: " + std::to_string(n) +
                       " more bytes needed at byte " + std::to_string(consumed()));
  }
  template <class T>
  void get(T& v) {
    if constexpr (std::is_same_v<T, bool>) {
      uint8_t b = 0;
      raw(&b, 1);
      check(b <= 1, "a flag of " + std::to_string(b));
      v = b != 0;
    } else if constexpr (std::is_arithmetic_v<T>) {
      raw(&v, sizeof v);
    } else if constexpr (std::is_enum_v<T>) {
      raw(&v, sizeof v);  // the owner checks the range it knows
    } else if constexpr (state_detail::IsFixedMatrix<T>::value) {
      raw(v.data(), sizeof(typename T::Scalar) * T::SizeAtCompileTime);
    } else if constexpr (state_detail::HasState<T, StateReader>::value) {
      v.state(*this);
    } else if constexpr (state_detail::HasFreeState<T, StateReader>::value) {
      stateOf(*this, v);
    } else {
      getOther(v);
    }
  }
  void getOther(std::string& s) {
    s.resize(count(1));
    raw(s.data(), s.size());
  }
  template <class T>
  void getOther(std::vector<T>& v) {
    v.clear();
    if constexpr (std::is_arithmetic_v<T> && !std::is_same_v<T, bool>) {
      v.resize(count(sizeof(T)));
      raw(v.data(), v.size() * sizeof(T));
    } else {
      v.resize(count(1));
      for (auto& x : v) get(x);
    }
  }
  void getOther(std::vector<bool>& v) {
    v.assign(count(1), false);
    for (size_t i = 0; i < v.size(); ++i) {
      bool b = false;
      get(b);
      v[i] = b;
    }
  }
  template <class K, class V>
  void getOther(std::map<K, V>& m) {
    m.clear();
    const size_t n = count(2);
    for (size_t i = 0; i < n; ++i) {
      K k{};
      V v{};
      get(k), get(v);
      m.emplace_hint(m.end(), std::move(k), std::move(v));
    }
  }
  template <class T>
  void getOther(std::optional<T>& o) {
    bool has = false;
    get(has);
    if (!has) {
      o.reset();
      return;
    }
    T x{};
    get(x);
    o = std::move(x);
  }
  void getOther(std::mt19937_64& g) {
    std::string text;
    getOther(text);
    std::istringstream i(text);
    i >> g;
    check(!i.fail(), "a random generator's state");
  }
  template <class T, size_t N>
  void getOther(std::array<T, N>& v) {
    for (T& x : v) get(x);
  }
  template <class T, class U>
  void getOther(std::pair<T, U>& p) {
    get(p.first), get(p.second);
  }
  const char* p_;
  const char* end_;
  size_t total_ = static_cast<size_t>(end_ - p_);
  std::string what_;
};

// The envelope: a magic, this build's fingerprint, what the state is of
// (`kind`, e.g. "env"), the payload's length and checksum. open() checks
// each and names the first that does not fit.
std::string sealState(const std::string& kind, const std::string& payload);
// The payload of a sealed state of `kind`; `what` names it in errors.
std::string openState(const std::string& kind, const std::string& sealed, const std::string& what);
// What a state of this build carries as its fingerprint (version, compiler,
// the sizes of the physics structs it copies).
const std::string& stateBuild();

}  // namespace dt
