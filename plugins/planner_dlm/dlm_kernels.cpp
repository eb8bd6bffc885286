// The DLM's row loops, compiled once per CPU target: HILORL_TARGET names the target's namespace
// (cmake/hilorl_dispatch.cmake); everything but the table is local to this object. The loops are
// written to vectorise (branch-free, omp simd reductions) without -ffast-math; the results are
// the same on every run of one target, and within rounding across targets (FMA, sum order).
#include <bit>
#include <cmath>

#include "dlm_kernels.hpp"

namespace hilorl::dlm::HILORL_TARGET {

namespace {

// Chris Wellons' lowbias32 integer hash.
inline uint32_t mix32(uint32_t x) {
  x ^= x >> 16;
  x *= 0x7feb352du;
  x ^= x >> 15;
  x *= 0x846ca68bu;
  x ^= x >> 16;
  return x;
}

// log for positive normal floats: exponent plus 2 atanh((m - 1) / (m + 1)), m in [0.707, 1.414).
inline float fast_log(float x) {
  uint32_t b = std::bit_cast<uint32_t>(x);
  int e = static_cast<int>(b >> 23) - 127;
  float m = std::bit_cast<float>((b & 0x007FFFFFu) | 0x3F800000u);
  const bool big = m > 1.41421356f;
  m = big ? m * 0.5f : m;
  e += big ? 1 : 0;
  const float t = (m - 1.0f) / (m + 1.0f), t2 = t * t;
  const float s = 1.0f + t2 * (1.0f / 3 + t2 * (1.0f / 5 + t2 * (1.0f / 7 + t2 * (1.0f / 9))));
  return 2.0f * t * s + static_cast<float>(e) * 0.693147181f;
}

inline float fast_exp(float x) {
  const bool tiny = x < -87.0f;  // below float's normal range: 0
  x = tiny ? -87.0f : x;
  x = x > 88.0f ? 88.0f : x;
  // Round to nearest with the 1.5 * 2^23 trick (branch-free, vectorises).
  const float n = (x * 1.44269504f + 12582912.0f) - 12582912.0f;
  const float r = x - n * 0.693359375f + n * 2.12194440e-4f;
  const float p =
      1.0f + r * (1.0f + r * (0.5f + r * (1.0f / 6 + r * (1.0f / 24 + r * (1.0f / 120 + r * (1.0f / 720))))));
  return tiny ? 0.0f : p * std::bit_cast<float>(static_cast<uint32_t>(static_cast<int>(n) + 127) << 23);
}

constexpr uint32_t kDropped = 0xF149F2CAu;  // the float -1e30: marks a dropped entry

// a = sum_p w_p y_p with w = v / S, v_p = e_p f_p. S <= 0 (every entry dropped) falls back to
// the noise-free softmax, flagged by a negative normaliser for backward.
inline void soft_atom(const double* __restrict e, const float* __restrict f, const double* __restrict y,
                      uint32_t P, double* norm, double* atom) {
  double S = 0, A = 0;
#pragma omp simd reduction(+ : S, A)
  for (uint32_t p = 0; p < P; ++p) {
    const double v = e[p] * static_cast<double>(f[p]);
    S += v;
    A += v * y[p];
  }
  if (S > 0) {
    *norm = S;
    *atom = A / S;
    return;
  }
  S = 0, A = 0;
  for (uint32_t p = 0; p < P; ++p) S += e[p], A += e[p] * y[p];
  *norm = -S;
  *atom = A / S;
}

// exp for x <= 0 in double (x below -700 is taken as -700: e^-700 ~ 1e-304 is as good as 0
// next to the row maximum's 1). Branch-free so the row loops vectorise; ~1 ulp.
inline double exp_nonpos(double x) {
  x = x < -700.0 ? -700.0 : x;
  const double n = (x * 1.4426950408889634 + 6755399441055744.0) - 6755399441055744.0;  // round
  const double r = x - n * 0.6931471803691238 - n * 1.9082149292705877e-10;
  double p = 1.0 / 479001600;
  p = p * r + 1.0 / 39916800;
  p = p * r + 1.0 / 3628800;
  p = p * r + 1.0 / 362880;
  p = p * r + 1.0 / 40320;
  p = p * r + 1.0 / 5040;
  p = p * r + 1.0 / 720;
  p = p * r + 1.0 / 120;
  p = p * r + 1.0 / 24;
  p = p * r + 1.0 / 6;
  p = p * r + 0.5;
  p = p * r + 1.0;
  p = p * r + 1.0;
  return p * std::bit_cast<double>(static_cast<uint64_t>(static_cast<int64_t>(n) + 1023) << 52);
}

inline double row_max(const double* __restrict t, uint32_t P) {
  double m = t[0];
#pragma omp simd reduction(max : m)
  for (uint32_t p = 1; p < P; ++p) m = t[p] > m ? t[p] : m;
  return m;
}

inline void row_exp(const double* __restrict theta, uint32_t P, double tau, double* __restrict e) {
  const double m = row_max(theta, P), inv = 1.0 / tau;
#pragma omp simd
  for (uint32_t p = 0; p < P; ++p) e[p] = exp_nonpos((theta[p] - m) * inv);
}

// The first index of the row maximum (the hard choice); two vectorised passes.
inline uint32_t row_argmax(const double* __restrict theta, uint32_t P) {
  const double m = row_max(theta, P);
  uint32_t best = P;
#pragma omp simd reduction(min : best)
  for (uint32_t p = 0; p < P; ++p) best = (theta[p] == m && p < best) ? p : best;
  return best;
}

void exp_rows(const double* theta, uint32_t rows, uint32_t P, double tau, double* e) {
  for (uint32_t r = 0; r < rows; ++r) row_exp(theta + static_cast<size_t>(r) * P, P, tau, e + static_cast<size_t>(r) * P);
}

void softmax_rows(const double* theta, uint32_t rows, uint32_t P, double tau, double* wts) {
  for (uint32_t r = 0; r < rows; ++r) {
    double* w = wts + static_cast<size_t>(r) * P;
    row_exp(theta + static_cast<size_t>(r) * P, P, tau, w);
    double s = 0;
#pragma omp simd reduction(+ : s)
    for (uint32_t p = 0; p < P; ++p) s += w[p];
    const double inv = 1.0 / s;
#pragma omp simd
    for (uint32_t p = 0; p < P; ++p) w[p] *= inv;
  }
}

void argmax_rows(const double* theta, uint32_t rows, uint32_t P, uint32_t* out) {
  for (uint32_t r = 0; r < rows; ++r) out[r] = row_argmax(theta + static_cast<size_t>(r) * P, P);
}

// f = E^(-sigma / tau) per entry, zero where dropped out; the draw depends only on the keys and
// the entry, so backward regenerates it exactly.
void noise(const NoiseDraw& d, const double* theta, uint32_t rows, uint32_t P, float* __restrict f) {
  const uint32_t n = rows * P, k1 = d.k1, k2 = d.k2, drop = d.drop;
  const float a = d.a;
  if (a == 0.0f) {
#pragma omp simd
    for (uint32_t i = 0; i < n; ++i) {
      const uint32_t g = mix32(i * 0x9E3779B9u + k1);
      f[i] = (g >> 8) < drop ? 0.0f : 1.0f;
    }
    return;
  }
  // For a = sigma / tau <= 4, g = a G lies in [-2.8 a, 16.7 a] (G from a 24-bit uniform), so
  // f = exp(g) fits float's range and e * f is exact in double: one pass.
  if (!d.wide) {
#pragma omp simd
    for (uint32_t i = 0; i < n; ++i) {
      // Two hash rounds: the first decides dropout, the second gives the uniform.
      const uint32_t g = mix32(i * 0x9E3779B9u + k1), h = mix32(g ^ k2);
      const float u = (static_cast<float>(h >> 8) + 0.5f) * 5.9604645e-8f;  // (0, 1)
      const float v = fast_exp(-a * fast_log(-fast_log(u)));
      // Bitwise select (GCC turns a ?: around this into a branch and gives up vectorising).
      const uint32_t keep = 0u - static_cast<uint32_t>((g >> 8) >= drop);
      f[i] = std::bit_cast<float>(std::bit_cast<uint32_t>(v) & keep);
    }
    return;
  }
  // Wide noise: the whole exponent (theta - max theta) / tau + a G per entry, minus its row
  // maximum, then exp (e is read as 1); -1e30 marks dropped entries until the exp.
#pragma omp simd
  for (uint32_t i = 0; i < n; ++i) {
    const uint32_t g = mix32(i * 0x9E3779B9u + k1), h = mix32(g ^ k2);
    const float u = (static_cast<float>(h >> 8) + 0.5f) * 5.9604645e-8f;
    const float v = -a * fast_log(-fast_log(u));
    const uint32_t keep = 0u - static_cast<uint32_t>((g >> 8) >= drop);
    f[i] = std::bit_cast<float>((std::bit_cast<uint32_t>(v) & keep) | (kDropped & ~keep));
  }
  for (uint32_t r = 0; r < rows; ++r) {
    float* fr = f + static_cast<size_t>(r) * P;
    const double* tr = theta + static_cast<size_t>(r) * P;
    const float tm = static_cast<float>(row_max(tr, P));
    for (uint32_t p = 0; p < P; ++p)
      if (fr[p] > -1e29f) fr[p] += (static_cast<float>(tr[p]) - tm) * d.inv_tau;
    float m = fr[0];
    for (uint32_t p = 1; p < P; ++p) m = fr[p] > m ? fr[p] : m;
    for (uint32_t p = 0; p < P; ++p) fr[p] = fr[p] < -1e29f ? 0.0f : fast_exp(fr[p] - m);
  }
}

void train_atoms(const double* e, size_t e_stride, const float* f, const double* y, const double* ny, uint32_t K,
                 uint32_t P, double* norm, double* atoms) {
  for (uint32_t r = 0; r < 2 * K; ++r)
    soft_atom(e + r * e_stride, f + static_cast<size_t>(r) * P, negated_atom(r, K) ? ny : y, P, norm + r, atoms + r);
}

void backward_rows(const BackwardRows& b) {
  const uint32_t K = b.K, P = b.P;
  for (uint32_t k = 0; k < K; ++k) {
    const double go = b.g[k];
    if (go == 0) continue;
    const double a0 = b.atoms[2 * k], a1 = b.atoms[2 * k + 1];
    const bool is_and = and_quarter(k, K);
    const double gj[2] = {is_and ? go * a1 : go * (1 - a1), is_and ? go * a0 : go * (1 - a0)};
    for (uint32_t j = 0; j < 2; ++j) {
      const uint32_t r = 2 * k + j;
      if (gj[j] == 0) continue;
      const bool neg = negated_atom(r, K);
      const double* y = neg ? b.ny : b.y;
      const bool fallback = b.norm[r] < 0;
      const double s = std::fabs(b.norm[r]);
      // dL/dtheta_p = (g / tau) w_p (y_p - a);  dL/dx_p = +-g w_p;  w_p = v_p / S.
      // (A fully dropped row under wide noise fell back to uniform weights: no theta term.)
      const double c1 = fallback && b.wide ? 0.0 : gj[j] / (b.tau * s);
      const double c2 = (neg ? -gj[j] : gj[j]) / s, aj = b.atoms[r];
      const double* er = b.e + r * b.e_stride;
      const float* fr = b.f + static_cast<size_t>(r) * P;
      double* dr = b.dtheta + static_cast<size_t>(r) * P;
      double* gi = b.gin;
      if (fallback) {
#pragma omp simd
        for (uint32_t p = 0; p < P; ++p) dr[p] += c1 * er[p] * (y[p] - aj), gi[p] += c2 * er[p];
      } else {
#pragma omp simd
        for (uint32_t p = 0; p < P; ++p) {
          const double v = er[p] * static_cast<double>(fr[p]);
          dr[p] += c1 * v * (y[p] - aj);
          gi[p] += c2 * v;
        }
      }
    }
  }
}

void soft_layer(const double* wl, const double* y, const double* ny, uint32_t K, uint32_t P, double* out) {
  for (uint32_t k = 0; k < K; ++k) {
    double at[2];
    for (uint32_t j = 0; j < 2; ++j) {
      const uint32_t r = 2 * k + j;
      const double* w = wl + static_cast<size_t>(r) * P;
      const double* yr = negated_atom(r, K) ? ny : y;
      double A = 0;
#pragma omp simd reduction(+ : A)
      for (uint32_t p = 0; p < P; ++p) A += w[p] * yr[p];
      at[j] = A;
    }
    out[k] = combine(and_quarter(k, K), at[0], at[1]);
  }
}

}  // namespace

extern const Kernels kernels;
const Kernels kernels = {&exp_rows, &softmax_rows, &argmax_rows, &noise, &train_atoms, &backward_rows, &soft_layer};

}  // namespace hilorl::dlm::HILORL_TARGET
