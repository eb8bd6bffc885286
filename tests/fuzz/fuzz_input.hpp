// Reading structured values out of a fuzz input (libFuzzer's FuzzedDataProvider is clang-only;
// the targets also build with GCC to replay their corpora).
#pragma once

#include <cstdint>
#include <cstring>
#include <string>

namespace hilorl::fuzz {

class Input {
 public:
  Input(const uint8_t* data, size_t size) : p_(data), left_(size) {}
  // The next sizeof(T) bytes (zeros once the input is used up).
  template <class T>
  T take() {
    T v{};
    const size_t n = left_ < sizeof(T) ? left_ : sizeof(T);
    if (n) std::memcpy(&v, p_, n);
    p_ += n;
    left_ -= n;
    return v;
  }
  // A string of up to `max` bytes, its length from the input.
  std::string string(size_t max) {
    size_t n = take<uint8_t>() % (max + 1);
    if (n > left_) n = left_;
    std::string s(reinterpret_cast<const char*>(p_), n);
    p_ += n;
    left_ -= n;
    return s;
  }
  std::string rest() {
    std::string s(reinterpret_cast<const char*>(p_), left_);
    p_ += left_;
    left_ = 0;
    return s;
  }

 private:
  const uint8_t* p_;
  size_t left_;
};

}  // namespace hilorl::fuzz
