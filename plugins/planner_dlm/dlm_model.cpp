// The nullary DLM: forward (training with per-sample Gumbel noise and dropout, hard and soft
// evaluation) and the hand-written backward pass. See ../../docs or dlm_model.hpp for the
// model; the equations are those of reference/dlm.md.
//
// Layer l reads x~ = [x, 1] (C_l + 1 entries). Predicate k has two atoms a_kj = sum_p w_kjp y_p
// with w_kj = softmax over p, y = x~, except that atom 1 of the NOT quarters reads 1 - x~. The
// quarters of K are AND (a0 a1), OR (a0 + a1 - a0 a1), AND-NOT, OR-NOT (the same on 1 - x~).
//
// Speed: the Gumbel factor enters the softmax multiplicatively,
//   exp((theta + sigma G) / tau) = exp(theta / tau) * exp(sigma G / tau),  G = -log(-log U),
// so exp(theta / tau) is computed once per forward (shared by the batch) and each sample only
// needs exp(sigma G / tau) (scaled by its row maximum), drawn in single precision from a
// counter-based hash (vectorised) and
// regenerated bit-identically in backward instead of being stored (a sample would need 147 KB
// at C = 88, D = 7).
#include "dlm_model.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace hilorl::dlm {

namespace {

uint64_t splitmix64(uint64_t& s) {
  uint64_t z = (s += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// Standard normal from two uniforms (Box-Muller); our own so numbers agree across platforms.
double normal(uint64_t& s) {
  double u1 = (static_cast<double>(splitmix64(s) >> 11) + 0.5) * 0x1.0p-53;
  double u2 = static_cast<double>(splitmix64(s) >> 11) * 0x1.0p-53;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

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

inline bool and_quarter(uint32_t k, uint32_t K) {
  const uint32_t q = k / (K / 4);
  return q == 0 || q == 2;
}
inline bool negated_atom(uint32_t r, uint32_t K) { return (r & 1u) && (r / 2) >= K / 2; }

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

inline double combine(bool is_and, double a0, double a1) { return is_and ? a0 * a1 : a0 + a1 - a0 * a1; }

}  // namespace

void Model::reshape(const Shape& s) {
  if (s.inputs == 0 || s.options == 0) throw std::invalid_argument("DLM: inputs and options must be > 0");
  if (s.depth == 0) throw std::invalid_argument("DLM: depth must be >= 1");
  if (s.width == 0 || s.width % 4) throw std::invalid_argument("DLM: width must be a positive multiple of 4");
  shape_ = s;
  const uint32_t K = s.width;
  cin_.assign(s.depth, 0);
  theta_off_.assign(s.depth, 0);
  act_off_.assign(s.depth + 1, 0);
  atom_off_.assign(s.depth, 0);
  size_t n = 0, a = 0;
  max_row_ = 0;
  for (uint32_t l = 0; l < s.depth; ++l) {
    cin_[l] = l == 0 ? s.inputs : K + (s.residual ? cin_[l - 1] : 0);
    theta_off_[l] = n;
    n += static_cast<size_t>(K) * 2 * (cin_[l] + 1);
    act_off_[l] = a;
    a += cin_[l] + 1;
    atom_off_[l] = static_cast<size_t>(l) * 2 * K;
    max_row_ = std::max(max_row_, cin_[l] + 1);
  }
  head_in_ = K + (s.residual ? cin_[s.depth - 1] : 0);
  act_off_[s.depth] = a;
  act_stride_ = a + head_in_;
  atom_stride_ = static_cast<size_t>(s.depth) * 2 * K;
  head_off_ = n;
  n += static_cast<size_t>(s.options) * head_in_ + s.options;
  params_.assign(n, 0.0);
  grads_.assign(n, 0.0);
  expt_.assign(head_off_, 0.0);
  soft_.assign(head_off_, 0.0);
  choice_.assign(static_cast<size_t>(s.depth) * 2 * K, 0);
  f_.assign(static_cast<size_t>(2) * K * max_row_, 1.0f);
  const size_t g = std::max<size_t>(head_in_, max_row_) + 1;
  neg_.assign(max_row_, 0.0);
  ones_.assign(max_row_, 1.0);
  g_.assign(g, 0.0);
  gin_.assign(g, 0.0);
  train_batch_ = 0;
  capacity_ = 0;
  act_.clear(), atoms_.clear(), norm_.clear();
  hard_theta_.clear(), soft_theta_.clear();
}

void Model::init(uint64_t seed) {
  uint64_t s = seed;
  const uint32_t K = shape_.width;
  for (uint32_t l = 0; l < shape_.depth; ++l) {
    const double sd = 1.0 / std::sqrt(2.0 * (cin_[l] + 1));
    double* th = params_.data() + theta_off_[l];
    for (size_t i = 0; i < static_cast<size_t>(K) * 2 * (cin_[l] + 1); ++i) th[i] = sd * normal(s);
  }
  const double sd = 1.0 / std::sqrt(static_cast<double>(head_in_));
  double* W = params_.data() + head_off_;
  for (size_t i = 0; i < static_cast<size_t>(shape_.options) * head_in_; ++i) W[i] = sd * normal(s);
  std::fill(W + static_cast<size_t>(shape_.options) * head_in_, W + static_cast<size_t>(shape_.options) * (head_in_ + 1), 0.0);
  std::fill(grads_.begin(), grads_.end(), 0.0);
  train_batch_ = 0;
}

void Model::reserve(uint32_t batch) {
  // Grows only: after the largest batch has been seen, forward allocates nothing.
  cached_ = static_cast<double>(batch) * head_off_ * sizeof(float) <= noise_cache_bytes_;
  if (cached_ && noise_cache_.size() < static_cast<size_t>(batch) * head_off_)
    noise_cache_.resize(static_cast<size_t>(batch) * head_off_);
  if (batch <= capacity_) return;
  act_.resize(static_cast<size_t>(batch) * act_stride_);
  atoms_.resize(static_cast<size_t>(batch) * atom_stride_);
  norm_.resize(static_cast<size_t>(batch) * atom_stride_);
  capacity_ = batch;
}

// f = E^(-sigma / tau) for every entry of layer l's 2 K rows, zero where dropped out. The draw
// depends only on (seed, sample, layer, entry), so backward regenerates it exactly.
void Model::noise_factors(uint32_t layer, uint32_t sample, float* __restrict f) const {
  const uint32_t n = 2 * shape_.width * (cin_[layer] + 1);
  const Noise& nz = train_noise_;
  if (nz.sigma == 0 && nz.dropout == 0) {
    std::fill(f, f + n, 1.0f);
    return;
  }
  uint64_t s = train_seed_ ^ (0xD1B54A32D192ED03ull * (static_cast<uint64_t>(sample) * shape_.depth + layer + 1));
  const uint64_t key = splitmix64(s);
  const uint32_t k1 = static_cast<uint32_t>(key), k2 = static_cast<uint32_t>(key >> 32);
  const float a = static_cast<float>(nz.sigma / nz.temperature);
  const uint32_t drop = static_cast<uint32_t>(std::min(nz.dropout, 1.0) * 16777216.0);
  if (a == 0.0f) {
#pragma omp simd
    for (uint32_t i = 0; i < n; ++i) {
      const uint32_t g = mix32(i * 0x9E3779B9u + k1);
      f[i] = (g >> 8) < drop ? 0.0f : 1.0f;
    }
    return;
  }
  // For a = sigma / tau <= kMaxFactorised, g = a G lies in [-2.8 a, 16.7 a] (G from a 24-bit
  // uniform), so f = exp(g) fits float's range and e * f is exact in double: one pass.
  if (!wide_noise()) {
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
  const uint32_t P = cin_[layer] + 1;
  const double* th = params_.data() + theta_off_[layer];
  const float inv_tau = static_cast<float>(1.0 / nz.temperature);
  for (uint32_t r = 0; r < 2 * shape_.width; ++r) {
    float* fr = f + static_cast<size_t>(r) * P;
    const double* tr = th + static_cast<size_t>(r) * P;
    const float tm = static_cast<float>(row_max(tr, P));
    for (uint32_t p = 0; p < P; ++p)
      if (fr[p] > -1e29f) fr[p] += (static_cast<float>(tr[p]) - tm) * inv_tau;
    float m = fr[0];
    for (uint32_t p = 1; p < P; ++p) m = fr[p] > m ? fr[p] : m;
    for (uint32_t p = 0; p < P; ++p) fr[p] = fr[p] < -1e29f ? 0.0f : fast_exp(fr[p] - m);
  }
}

void Model::forward_train(uint32_t batch, const double* x, uint64_t seed, const Noise& nz, double* logits) {
  if (!(nz.temperature > 0)) throw std::invalid_argument("DLM: temperature must be > 0");
  reserve(batch);
  train_batch_ = batch;
  train_seed_ = seed;
  train_noise_ = nz;
  const uint32_t K = shape_.width, D = shape_.depth, n = shape_.options;
  for (uint32_t l = 0; l < D; ++l) {
    const uint32_t P = cin_[l] + 1;
    for (uint32_t r = 0; r < 2 * K; ++r)
      row_exp(params_.data() + theta_off_[l] + static_cast<size_t>(r) * P, P, nz.temperature,
              expt_.data() + theta_off_[l] + static_cast<size_t>(r) * P);
  }
  const double* W = params_.data() + head_off_;
  const double* bias = W + static_cast<size_t>(n) * head_in_;
  for (uint32_t b = 0; b < batch; ++b) {
    double* act = act_.data() + static_cast<size_t>(b) * act_stride_;
    double* atoms = atoms_.data() + static_cast<size_t>(b) * atom_stride_;
    double* norm = norm_.data() + static_cast<size_t>(b) * atom_stride_;
    std::copy(x + static_cast<size_t>(b) * shape_.inputs, x + static_cast<size_t>(b + 1) * shape_.inputs, act);
    act[shape_.inputs] = 1.0;
    for (uint32_t l = 0; l < D; ++l) {
      const uint32_t C = cin_[l], P = C + 1;
      const double* xt = act + act_off_[l];
      float* f = cached_ ? noise_cache_.data() + static_cast<size_t>(b) * head_off_ + theta_off_[l] : f_.data();
      noise_factors(l, b, f);
      for (uint32_t p = 0; p < P; ++p) neg_[p] = 1.0 - xt[p];
      double* a = atoms + atom_off_[l];
      double* S = norm + atom_off_[l];
      const double* e = expt_.data() + theta_off_[l];
      const bool whole = wide_noise();
      for (uint32_t r = 0; r < 2 * K; ++r)
        soft_atom(whole ? ones_.data() : e + static_cast<size_t>(r) * P, f + static_cast<size_t>(r) * P,
                  negated_atom(r, K) ? neg_.data() : xt, P, S + r, a + r);
      double* out = act + act_off_[l + 1];
      for (uint32_t k = 0; k < K; ++k) out[k] = combine(and_quarter(k, K), a[2 * k], a[2 * k + 1]);
      if (shape_.residual) std::copy(xt, xt + C, out + K);
      if (l + 1 < D) out[cin_[l + 1]] = 1.0;
    }
    const double* h = act + act_off_[D];
    for (uint32_t o = 0; o < n; ++o) {
      double z = bias[o];
      const double* w = W + static_cast<size_t>(o) * head_in_;
      for (uint32_t i = 0; i < head_in_; ++i) z += w[i] * h[i];
      logits[static_cast<size_t>(b) * n + o] = z;
    }
  }
}

void Model::backward(const double* dlogits, double* dx) {
  if (!train_batch_) throw std::logic_error("DLM: backward without a preceding training forward");
  const uint32_t K = shape_.width, D = shape_.depth, n = shape_.options;
  const double tau = train_noise_.temperature;
  const double* W = params_.data() + head_off_;
  double* dW = grads_.data() + head_off_;
  double* dbias = dW + static_cast<size_t>(n) * head_in_;
  for (uint32_t b = 0; b < train_batch_; ++b) {
    const double* act = act_.data() + static_cast<size_t>(b) * act_stride_;
    const double* atoms = atoms_.data() + static_cast<size_t>(b) * atom_stride_;
    const double* norm = norm_.data() + static_cast<size_t>(b) * atom_stride_;
    const double* dl = dlogits + static_cast<size_t>(b) * n;
    const double* h = act + act_off_[D];
    std::fill(g_.begin(), g_.begin() + head_in_, 0.0);
    for (uint32_t o = 0; o < n; ++o) {
      const double d = dl[o];
      if (d == 0) continue;
      dbias[o] += d;
      double* dw = dW + static_cast<size_t>(o) * head_in_;
      const double* w = W + static_cast<size_t>(o) * head_in_;
      for (uint32_t i = 0; i < head_in_; ++i) dw[i] += d * h[i], g_[i] += d * w[i];
    }
    for (uint32_t l = D; l-- > 0;) {
      const uint32_t C = cin_[l], P = C + 1;
      const double* xt = act + act_off_[l];
      const double* a = atoms + atom_off_[l];
      const double* S = norm + atom_off_[l];
      const double* e = expt_.data() + theta_off_[l];
      double* dth = grads_.data() + theta_off_[l];
      const float* f = f_.data();
      if (cached_)
        f = noise_cache_.data() + static_cast<size_t>(b) * head_off_ + theta_off_[l];
      else
        noise_factors(l, b, f_.data());
      for (uint32_t p = 0; p < P; ++p) neg_[p] = 1.0 - xt[p];
      if (shape_.residual)
        std::copy(g_.begin() + K, g_.begin() + K + C, gin_.begin());
      else
        std::fill(gin_.begin(), gin_.begin() + P, 0.0);
      gin_[C] = 0.0;
      for (uint32_t k = 0; k < K; ++k) {
        const double go = g_[k];
        if (go == 0) continue;
        const double a0 = a[2 * k], a1 = a[2 * k + 1];
        const bool is_and = and_quarter(k, K);
        const double gj[2] = {is_and ? go * a1 : go * (1 - a1), is_and ? go * a0 : go * (1 - a0)};
        for (uint32_t j = 0; j < 2; ++j) {
          const uint32_t r = 2 * k + j;
          if (gj[j] == 0) continue;
          const bool neg = negated_atom(r, K);
          const double* y = neg ? neg_.data() : xt;
          const bool fallback = S[r] < 0;
          const double s = std::fabs(S[r]);
          // dL/dtheta_p = (g / tau) w_p (y_p - a);  dL/dx_p = +-g w_p;  w_p = v_p / S.
          // (A fully dropped row under wide noise fell back to uniform weights: no theta term.)
          const double c1 = fallback && wide_noise() ? 0.0 : gj[j] / (tau * s);
          const double c2 = (neg ? -gj[j] : gj[j]) / s, aj = a[r];
          const double* er = wide_noise() ? ones_.data() : e + static_cast<size_t>(r) * P;
          const float* fr = f + static_cast<size_t>(r) * P;
          double* dr = dth + static_cast<size_t>(r) * P;
          double* gi = gin_.data();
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
      std::swap(g_, gin_);
    }
    if (dx) std::copy(g_.begin(), g_.begin() + shape_.inputs, dx + static_cast<size_t>(b) * shape_.inputs);
  }
}

void Model::hard_choices(uint32_t l, uint32_t* out) const {
  const uint32_t P = cin_[l] + 1;
  const double* th = params_.data() + theta_off_[l];
  for (uint32_t r = 0; r < 2 * shape_.width; ++r) out[r] = row_argmax(th + static_cast<size_t>(r) * P, P);
}

// The core may write the parameters between any two calls, so derived tables (hard choices,
// soft weights) are reused only while theta is bitwise equal to the copy they were built from:
// a memcmp is ~10x cheaper than an argmax or exp pass over theta.
bool Model::theta_unchanged(std::vector<double>& snapshot) const {
  if (snapshot.size() == head_off_ && std::memcmp(snapshot.data(), params_.data(), head_off_ * sizeof(double)) == 0)
    return true;
  snapshot.assign(params_.begin(), params_.begin() + static_cast<std::ptrdiff_t>(head_off_));
  return false;
}

void Model::forward_hard(uint32_t batch, const double* x, double* logits) {
  const uint32_t K = shape_.width, D = shape_.depth, n = shape_.options;
  if (!theta_unchanged(hard_theta_))
    for (uint32_t l = 0; l < D; ++l) hard_choices(l, choice_.data() + atom_off_[l]);
  double* cur = gin_.data();  // scratch, sized max(P, H) + 1
  double* nxt = g_.data();
  for (uint32_t b = 0; b < batch; ++b) {
    std::copy(x + static_cast<size_t>(b) * shape_.inputs, x + static_cast<size_t>(b + 1) * shape_.inputs, cur);
    cur[shape_.inputs] = 1.0;
    for (uint32_t l = 0; l < D; ++l) {
      const uint32_t* ch = choice_.data() + atom_off_[l];
      for (uint32_t k = 0; k < K; ++k) {
        const double a0 = cur[ch[2 * k]];
        const double a1 = k >= K / 2 ? 1.0 - cur[ch[2 * k + 1]] : cur[ch[2 * k + 1]];
        nxt[k] = combine(and_quarter(k, K), a0, a1);
      }
      if (shape_.residual) std::copy(cur, cur + cin_[l], nxt + K);
      if (l + 1 < D) nxt[cin_[l + 1]] = 1.0;
      std::swap(cur, nxt);
    }
    head(cur, logits + static_cast<size_t>(b) * n);
  }
}

void Model::head(const double* last, double* out) const {
  const uint32_t n = shape_.options;
  const double* W = params_.data() + head_off_;
  const double* bias = W + static_cast<size_t>(n) * head_in_;
  for (uint32_t o = 0; o < n; ++o) {
    double z = bias[o];
    const double* w = W + static_cast<size_t>(o) * head_in_;
    for (uint32_t i = 0; i < head_in_; ++i) z += w[i] * last[i];
    out[o] = z;
  }
}

void Model::forward_soft(uint32_t batch, const double* x, double temperature, double* logits) {
  if (!(temperature > 0)) throw std::invalid_argument("DLM: temperature must be > 0");
  const uint32_t K = shape_.width, D = shape_.depth, n = shape_.options;
  const bool same = theta_unchanged(soft_theta_) && soft_tau_ == temperature;
  soft_tau_ = temperature;
  for (uint32_t l = 0; l < D && !same; ++l) {
    const uint32_t P = cin_[l] + 1;
    for (uint32_t r = 0; r < 2 * K; ++r) {
      double* w = soft_.data() + theta_off_[l] + static_cast<size_t>(r) * P;
      row_exp(params_.data() + theta_off_[l] + static_cast<size_t>(r) * P, P, temperature, w);
      double s = 0;
#pragma omp simd reduction(+ : s)
      for (uint32_t p = 0; p < P; ++p) s += w[p];
      const double inv = 1.0 / s;
#pragma omp simd
      for (uint32_t p = 0; p < P; ++p) w[p] *= inv;
    }
  }
  double* cur = gin_.data();
  double* nxt = g_.data();
  for (uint32_t b = 0; b < batch; ++b) {
    std::copy(x + static_cast<size_t>(b) * shape_.inputs, x + static_cast<size_t>(b + 1) * shape_.inputs, cur);
    cur[shape_.inputs] = 1.0;
    for (uint32_t l = 0; l < D; ++l) {
      const uint32_t C = cin_[l], P = C + 1;
      for (uint32_t p = 0; p < P; ++p) neg_[p] = 1.0 - cur[p];
      const double* wl = soft_.data() + theta_off_[l];
      for (uint32_t k = 0; k < K; ++k) {
        double at[2];
        for (uint32_t j = 0; j < 2; ++j) {
          const uint32_t r = 2 * k + j;
          const double* w = wl + static_cast<size_t>(r) * P;
          const double* y = negated_atom(r, K) ? neg_.data() : cur;
          double A = 0;
#pragma omp simd reduction(+ : A)
          for (uint32_t p = 0; p < P; ++p) A += w[p] * y[p];
          at[j] = A;
        }
        nxt[k] = combine(and_quarter(k, K), at[0], at[1]);
      }
      if (shape_.residual) std::copy(cur, cur + C, nxt + K);
      if (l + 1 < D) nxt[cin_[l + 1]] = 1.0;
      std::swap(cur, nxt);
    }
    head(cur, logits + static_cast<size_t>(b) * n);
  }
}

}  // namespace hilorl::dlm
