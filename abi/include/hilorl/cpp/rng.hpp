// hilorl ABI helper: a small seeded generator (splitmix64) with portable output, for plugins and
// the core alike (std distributions differ across standard libraries). Header-only.
#pragma once
#include <cmath>
#include <cstdint>

namespace hilorl::sdk {

class Rng {
 public:
  Rng(uint64_t seed = 0) : s_(seed) {}  // NOLINT: implicit, so Rng{seed} and Rng r = seed both work
  uint64_t next() {  // splitmix64
    uint64_t z = (s_ += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  double uniform() { return (next() >> 11) * (1.0 / 9007199254740992.0); }  // [0, 1)
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  double normal() {  // Box-Muller, one value per call
    double u1 = 1.0 - uniform(), u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }
  uint64_t state() const { return s_; }
  void set_state(uint64_t s) { s_ = s; }
  // A seed for the i-th stream derived from this seed, for independent sub-generators.
  static uint64_t derive(uint64_t seed, uint64_t i) {
    Rng r(seed ^ (0xd1b54a32d192ed03ull * (i + 1)));
    return r.next();
  }

 private:
  uint64_t s_;
};

}  // namespace hilorl::sdk
