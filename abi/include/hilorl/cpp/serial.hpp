// hilorl ABI helper: save blobs. An append-only byte writer and a bounds-checked reader: a
// truncated blob throws HLR_ERR_CORRUPT instead of reading past the end. A sealed blob ends in
// the FNV-1a 64 checksum of everything before it (Writer::seal, Reader::sealed), so a flipped
// byte or a cut is an error rather than a silently wrong state. Header-only.
#ifndef HILORL_CPP_SERIAL_HPP
#define HILORL_CPP_SERIAL_HPP

#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "hilorl/cpp/error.hpp"

namespace hilorl::sdk {

inline uint64_t fnv1a(const uint8_t* p, size_t n) {
  uint64_t h = 0xcbf29ce484222325ull;
  for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 0x100000001b3ull;
  return h;
}

class Writer {
 public:
  template <class V>
  void put(const V& v) {
    static_assert(std::is_trivially_copyable_v<V>);
    const auto* p = reinterpret_cast<const uint8_t*>(&v);
    bytes.insert(bytes.end(), p, p + sizeof(V));
  }
  template <class V>
  void put_vector(const std::vector<V>& v) {
    put<uint64_t>(v.size());
    const auto* p = reinterpret_cast<const uint8_t*>(v.data());
    bytes.insert(bytes.end(), p, p + v.size() * sizeof(V));
  }
  void put_string(const std::string& s) {
    put<uint64_t>(s.size());
    bytes.insert(bytes.end(), s.begin(), s.end());
  }
  // Append the checksum; the blob is complete.
  void seal() { put(fnv1a(bytes.data(), bytes.size())); }
  std::vector<uint8_t> bytes;
};

class Reader {
 public:
  Reader(const uint8_t* data, uint64_t size, std::string what) : p_(data), end_(data + size), what_(std::move(what)) {}
  // A reader over a sealed blob's body. expect_magic checks the checksum after the magic and
  // before the version: a foreign blob says "bad magic", a damaged one (its version field too)
  // "checksum mismatch", an intact one of another format version says so.
  static Reader sealed(const uint8_t* data, uint64_t size, std::string what) {
    if (!data || size < 8) return Reader(data, 0, std::move(what));  // expect_magic reports "truncated"
    uint64_t sum;
    std::memcpy(&sum, data + size - 8, 8);
    Reader r(data, size - 8, std::move(what));
    r.seal_ok_ = fnv1a(data, size - 8) == sum;
    return r;
  }
  template <class V>
  V get() {
    need(sizeof(V));
    V v;
    std::memcpy(&v, p_, sizeof(V));
    p_ += sizeof(V);
    return v;
  }
  template <class V>
  std::vector<V> get_vector(uint64_t max_count = UINT64_MAX) {
    uint64_t n = get<uint64_t>();
    if (n > max_count || n > static_cast<uint64_t>(end_ - p_) / sizeof(V)) fail("array length out of range");
    std::vector<V> v(n);
    if (n) std::memcpy(v.data(), p_, n * sizeof(V));
    p_ += n * sizeof(V);
    return v;
  }
  std::string get_string() {
    uint64_t n = get<uint64_t>();
    if (n > static_cast<uint64_t>(end_ - p_)) fail("string length out of range");
    std::string s(reinterpret_cast<const char*>(p_), n);
    p_ += n;
    return s;
  }
  void expect_magic(uint32_t magic, uint32_t version) {
    if (get<uint32_t>() != magic) fail("not a blob of this component (bad magic)");
    uint32_t v = get<uint32_t>();
    if (!seal_ok_) fail("checksum mismatch (the blob is truncated or corrupted)");
    if (v != version) fail("unsupported format version " + std::to_string(v) + " (expected " + std::to_string(version) + ")");
  }
  bool at_end() const { return p_ == end_; }
  void expect_end() {
    if (!at_end()) fail("trailing bytes after the state");
  }
  [[noreturn]] void fail(const std::string& why) const { throw Error(HLR_ERR_CORRUPT, what_ + ": " + why); }

 private:
  void need(size_t n) {
    if (static_cast<size_t>(end_ - p_) < n) fail("truncated");
  }
  const uint8_t* p_;
  const uint8_t* end_;
  std::string what_;
  bool seal_ok_ = true;  // false: a sealed blob whose checksum does not match
};

}  // namespace hilorl::sdk

#endif
