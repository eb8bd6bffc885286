// Run-time selection of CPU-specific kernels (header-only; used by core/nn, planner_dlm and the
// highway simulation alike).
//
// A portable build compiles everything for plain x86-64, and a few hot "kernel" sources once per
// target below (cmake/hilorl_dispatch.cmake). Each compilation defines one table of function
// pointers, `<ns>::<target>::kernels`; the owner declares the three with HILORL_CPU_TABLES and
// calls the selected one. The target is chosen once per process: the best one the CPU supports,
// or the one named by the environment variable HILORL_CPU=baseline|avx2|avx512 (so tests and
// benchmarks can compare them on one machine). A native build (HILORL_NATIVE=ON) compiles only
// the baseline table, with -march=native; HILORL_CPU then has nothing to choose from.
#ifndef HILORL_CPU_DISPATCH_HPP
#define HILORL_CPU_DISPATCH_HPP

#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace hilorl::cpu {

enum class Target : int { baseline = 0, avx2 = 1, avx512 = 2 };
inline constexpr int kTargetCount = 3;

inline const char* name(Target t) {
  switch (t) {
    case Target::baseline: return "baseline";
    case Target::avx2: return "avx2";
    case Target::avx512: return "avx512";
  }
  return "?";
}

// Compiled into this build: the baseline always, the others only in a portable build.
inline bool built(Target t) {
#if HILORL_DISPATCH
  (void)t;
  return true;
#else
  return t == Target::baseline;
#endif
}

// The CPU (and the OS, which must save the wide registers) runs the target's code. The targets
// are the x86-64 micro-architecture levels: avx2 = x86-64-v3 (AVX2, FMA, BMI1/2, F16C, LZCNT,
// MOVBE), avx512 = x86-64-v4 (v3 plus AVX-512 F, BW, CD, DQ, VL).
inline bool supported(Target t) {
  switch (t) {
    case Target::baseline: return true;
    case Target::avx2: return __builtin_cpu_supports("x86-64-v3") != 0;
    case Target::avx512: return __builtin_cpu_supports("x86-64-v4") != 0;
  }
  return false;
}

inline bool usable(Target t) { return built(t) && supported(t); }

inline Target best() {
  for (int i = kTargetCount - 1; i > 0; --i)
    if (usable(static_cast<Target>(i))) return static_cast<Target>(i);
  return Target::baseline;
}

// The target in use, decided on first call. An unknown or unusable HILORL_CPU is reported on
// stderr once and the best usable target is used instead.
inline Target selected() {
  static const Target t = [] {
    const char* want = std::getenv("HILORL_CPU");
    if (!want || !*want || std::strcmp(want, "auto") == 0) return best();
    for (int i = 0; i < kTargetCount; ++i) {
      const Target c = static_cast<Target>(i);
      if (std::strcmp(want, name(c)) != 0) continue;
      if (usable(c)) return c;
      std::fprintf(stderr, "hilorl: HILORL_CPU=%s: %s; using %s\n", want,
                   built(c) ? "this CPU does not support it" : "not built (HILORL_NATIVE build)", name(best()));
      return best();
    }
    std::fprintf(stderr, "hilorl: HILORL_CPU=%s: expected auto, baseline, avx2 or avx512; using %s\n", want,
                 name(best()));
    return best();
  }();
  return t;
}

// The tables of one kernel set, by target.
template <class T>
class Tables {
 public:
  constexpr Tables(const T* baseline, const T* avx2, const T* avx512) : t_{baseline, avx2, avx512} {}
  // NULL when the target is not built or the CPU does not run it.
  const T* get(Target t) const { return usable(t) ? t_[static_cast<int>(t)] : nullptr; }
  const T& selected() const { return *get(cpu::selected()); }

 private:
  const T* t_[kTargetCount];
};

}  // namespace hilorl::cpu

// Declares the per-target tables `baseline::kernels`, `avx2::kernels`, `avx512::kernels` of type
// `Type` in the current namespace (the kernels' own, not an anonymous one: the tables are
// defined in the kernel objects) and a cpu::Tables<Type> named `var` over them.
#if HILORL_DISPATCH
#define HILORL_CPU_TABLES(Type, var)                                                       \
  namespace baseline { extern const Type kernels; }                                        \
  namespace avx2 { extern const Type kernels; }                                            \
  namespace avx512 { extern const Type kernels; }                                          \
  static constexpr ::hilorl::cpu::Tables<Type> var{&baseline::kernels, &avx2::kernels, &avx512::kernels}
#else
#define HILORL_CPU_TABLES(Type, var)                                                       \
  namespace baseline { extern const Type kernels; }                                        \
  static constexpr ::hilorl::cpu::Tables<Type> var{&baseline::kernels, nullptr, nullptr}
#endif

#endif
