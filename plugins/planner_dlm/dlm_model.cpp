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
// at C = 88, D = 7). The loops over theta's entries are in dlm_kernels.cpp, compiled once per
// CPU target; this file keeps the layout and calls the selected table.
#include "dlm_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "dlm_kernels.hpp"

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

}  // namespace

HILORL_CPU_TABLES(Kernels, kTables);

const Kernels* kernels_for(cpu::Target t) { return kTables.get(t); }
const Kernels& kernels() {
  static const Kernels& k = kTables.selected();
  return k;
}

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
void Model::noise_factors(uint32_t layer, uint32_t sample, float* f) const {
  const uint32_t P = cin_[layer] + 1, n = 2 * shape_.width * P;
  const Noise& nz = train_noise_;
  if (nz.sigma == 0 && nz.dropout == 0) {
    std::fill(f, f + n, 1.0f);
    return;
  }
  uint64_t s = train_seed_ ^ (0xD1B54A32D192ED03ull * (static_cast<uint64_t>(sample) * shape_.depth + layer + 1));
  const uint64_t key = splitmix64(s);
  NoiseDraw d;
  d.k1 = static_cast<uint32_t>(key), d.k2 = static_cast<uint32_t>(key >> 32);
  d.a = static_cast<float>(nz.sigma / nz.temperature);
  d.drop = static_cast<uint32_t>(std::min(nz.dropout, 1.0) * 16777216.0);
  d.wide = wide_noise();
  d.inv_tau = static_cast<float>(1.0 / nz.temperature);
  kernels().noise(d, params_.data() + theta_off_[layer], 2 * shape_.width, P, f);
}

void Model::forward_train(uint32_t batch, const double* x, uint64_t seed, const Noise& nz, double* logits) {
  if (!(nz.temperature > 0)) throw std::invalid_argument("DLM: temperature must be > 0");
  reserve(batch);
  train_batch_ = batch;
  train_seed_ = seed;
  train_noise_ = nz;
  const uint32_t K = shape_.width, D = shape_.depth, n = shape_.options;
  const Kernels& kern = kernels();
  for (uint32_t l = 0; l < D; ++l)
    kern.exp_rows(params_.data() + theta_off_[l], 2 * K, cin_[l] + 1, nz.temperature, expt_.data() + theta_off_[l]);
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
      kern.train_atoms(whole ? ones_.data() : e, whole ? 0 : P, f, xt, neg_.data(), K, P, S, a);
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
  const Kernels& kern = kernels();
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
      const bool wide = wide_noise();
      kern.backward_rows({g_.data(), a, S, xt, neg_.data(), wide ? ones_.data() : e, wide ? 0 : P, f, K, P, tau, wide,
                          dth, gin_.data()});
      std::swap(g_, gin_);
    }
    if (dx) std::copy(g_.begin(), g_.begin() + shape_.inputs, dx + static_cast<size_t>(b) * shape_.inputs);
  }
}

void Model::hard_choices(uint32_t l, uint32_t* out) const {
  const uint32_t P = cin_[l] + 1;
  const double* th = params_.data() + theta_off_[l];
  kernels().argmax_rows(th, 2 * shape_.width, P, out);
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
  const Kernels& kern = kernels();
  for (uint32_t l = 0; l < D && !same; ++l)
    kern.softmax_rows(params_.data() + theta_off_[l], 2 * K, cin_[l] + 1, temperature, soft_.data() + theta_off_[l]);
  double* cur = gin_.data();
  double* nxt = g_.data();
  for (uint32_t b = 0; b < batch; ++b) {
    std::copy(x + static_cast<size_t>(b) * shape_.inputs, x + static_cast<size_t>(b + 1) * shape_.inputs, cur);
    cur[shape_.inputs] = 1.0;
    for (uint32_t l = 0; l < D; ++l) {
      const uint32_t C = cin_[l], P = C + 1;
      for (uint32_t p = 0; p < P; ++p) neg_[p] = 1.0 - cur[p];
      kern.soft_layer(soft_.data() + theta_off_[l], cur, neg_.data(), K, P, nxt);
      if (shape_.residual) std::copy(cur, cur + C, nxt + K);
      if (l + 1 < D) nxt[cin_[l + 1]] = 1.0;
      std::swap(cur, nxt);
    }
    head(cur, logits + static_cast<size_t>(b) * n);
  }
}

}  // namespace hilorl::dlm
