// hilorl::nn implementation: dense MLP forward / backward over flat buffers, MSE, Adam,
// running normaliser, Polyak averaging. See the header for the layout conventions. The loops
// over the numbers are in kernels.cpp, compiled once per CPU target; this file calls the table
// selected at start-up.
#include "hilorl/nn/nn.hpp"

#include <algorithm>
#include <cstring>

#include "kernels.hpp"

namespace hilorl::nn {

using sdk::Error;

HILORL_CPU_TABLES(Kernels, kTables);

const Kernels* kernels_for(cpu::Target t) { return kTables.get(t); }
const Kernels& kernels() {
  static const Kernels& k = kTables.selected();
  return k;
}

// A length-prefixed array in the format of sdk::Writer::put_vector / sdk::Reader::get_vector.
template <class V>
static void put_span(sdk::Writer& w, const V* data, size_t n) {
  w.put<uint64_t>(n);
  const auto* p = reinterpret_cast<const uint8_t*>(data);
  w.bytes.insert(w.bytes.end(), p, p + n * sizeof(V));
}

// ---------------------------------------------------------------- Rng
static uint64_t splitmix64(uint64_t& x) {
  uint64_t z = (x += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}
static inline uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

void Rng::seed_with(uint64_t seed) {
  uint64_t x = seed;
  for (auto& w : s) w = splitmix64(x);
}
uint64_t Rng::next() {
  const uint64_t result = rotl(s[1] * 5, 7) * 9;
  const uint64_t t = s[1] << 17;
  s[2] ^= s[0];
  s[3] ^= s[1];
  s[1] ^= s[2];
  s[0] ^= s[3];
  s[2] ^= t;
  s[3] = rotl(s[3], 45);
  return result;
}
double Rng::normal() {
  // Box-Muller, one value per call so the state stays just `s`.
  double u1 = 1.0 - uniform();  // (0, 1]
  double u2 = uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}
uint64_t Rng::below(uint64_t n) {
  if (n <= 1) return 0;
  const uint64_t limit = UINT64_MAX - UINT64_MAX % n;  // reject the biased tail
  uint64_t x;
  do x = next();
  while (x >= limit);
  return x % n;
}

// ---------------------------------------------------------------- activations
Activation activation_from_string(const std::string& name) {
  if (name == "identity" || name == "linear") return Activation::identity;
  if (name == "relu") return Activation::relu;
  if (name == "tanh") return Activation::tanh;
  throw Error(HLR_ERR_INVALID_ARGUMENT,
              "unknown activation '" + name + "' (expected identity, relu or tanh)");
}
const char* to_string(Activation a) {
  switch (a) {
    case Activation::identity: return "identity";
    case Activation::relu: return "relu";
    case Activation::tanh: return "tanh";
  }
  return "?";
}

// ---------------------------------------------------------------- Mlp
template <class S>
Mlp<S>::Mlp(std::vector<int> sizes, Activation hidden, Activation output)
    : sizes_(std::move(sizes)), hidden_(hidden), output_(output) {
  if (sizes_.size() < 2) throw Error(HLR_ERR_INVALID_ARGUMENT, "Mlp: need at least {in, out} sizes");
  for (size_t i = 0; i < sizes_.size(); ++i)
    if (sizes_[i] <= 0)
      throw Error(HLR_ERR_INVALID_ARGUMENT, "Mlp: size[" + std::to_string(i) + "] = " +
                                                std::to_string(sizes_[i]) + " must be > 0");
  layout();
}

template <class S>
Mlp<S>::Mlp(const Mlp& o)
    : sizes_(o.sizes_), hidden_(o.hidden_), output_(o.output_), w_off_(o.w_off_), b_off_(o.b_off_),
      params_(o.params_), grads_(o.grads_) {
  act_.resize(sizes_.size());
  reserve(o.capacity_);
}

template <class S>
Mlp<S>& Mlp<S>::operator=(const Mlp& o) {
  if (this != &o) {
    Mlp tmp(o);
    std::swap(sizes_, tmp.sizes_);
    hidden_ = tmp.hidden_, output_ = tmp.output_;
    std::swap(w_off_, tmp.w_off_);
    std::swap(b_off_, tmp.b_off_);
    std::swap(params_, tmp.params_);
    std::swap(grads_, tmp.grads_);
    std::swap(act_, tmp.act_);
    std::swap(delta_a_, tmp.delta_a_);
    std::swap(delta_b_, tmp.delta_b_);
    std::swap(nz_index_, tmp.nz_index_);
    std::swap(nz_value_, tmp.nz_value_);
    capacity_ = tmp.capacity_, batch_ = 0;
  }
  return *this;
}

template <class S>
void Mlp<S>::layout() {
  size_t off = 0;
  w_off_.clear(), b_off_.clear();
  for (int l = 0; l < layers(); ++l) {
    w_off_.push_back(off);
    off += static_cast<size_t>(sizes_[l]) * sizes_[l + 1];
    b_off_.push_back(off);
    off += sizes_[l + 1];
  }
  params_.assign(off, S(0));
  grads_.assign(off, S(0));
  act_.assign(sizes_.size(), Mat());
  capacity_ = 0;
  batch_ = 0;
}

template <class S>
void Mlp<S>::reserve(int batch) {
  if (batch <= capacity_) return;
  for (size_t i = 0; i < sizes_.size(); ++i) act_[i].resize(sizes_[i], batch);
  int widest = *std::max_element(sizes_.begin(), sizes_.end());
  delta_a_.resize(widest, batch);
  delta_b_.resize(widest, batch);
  nz_index_.resize(widest);
  nz_value_.resize(widest);
  capacity_ = batch;
}

template <class S>
void Mlp<S>::init(Rng& rng, double last_scale) {
  for (int l = 0; l < layers(); ++l) {
    double bound = 1.0 / std::sqrt(static_cast<double>(sizes_[l]));
    if (l == layers() - 1) bound *= last_scale;
    auto w = weight(l);
    for (Eigen::Index j = 0; j < w.cols(); ++j)
      for (Eigen::Index i = 0; i < w.rows(); ++i) w(i, j) = static_cast<S>(rng.uniform(-bound, bound));
    auto b = bias(l);
    for (Eigen::Index i = 0; i < b.size(); ++i) b(i) = static_cast<S>(rng.uniform(-bound, bound));
  }
}

template <class S>
void Mlp<S>::zero_grad() {
  std::fill(grads_.begin(), grads_.end(), S(0));
}

template <class S>
const S* Mlp<S>::forward(const S* x, int batch) {
  if (batch <= 0) throw Error(HLR_ERR_INVALID_ARGUMENT, "Mlp::forward: batch must be > 0");
  reserve(batch);
  batch_ = batch;
  std::memcpy(act_[0].data(), x, sizeof(S) * static_cast<size_t>(inputs()) * batch);
  const Ops<S>& k = kernels().ops<S>();
  for (int l = 0; l < layers(); ++l)
    k.forward(params_.data() + w_off_[l], params_.data() + b_off_[l], sizes_[l + 1], sizes_[l], act_[l].data(),
              batch, l == layers() - 1 ? output_ : hidden_, act_[l + 1].data(), nz_index_.data(), nz_value_.data());
  return act_.back().data();
}

template <class S>
void Mlp<S>::backward(const S* dy, S* dx, bool param_grads) {
  if (batch_ <= 0) throw Error(HLR_ERR_STATE, "Mlp::backward called before forward");
  const Ops<S>& k = kernels().ops<S>();
  const int n = batch_;
  S* cur = delta_a_.data();
  S* other = delta_b_.data();
  const size_t out_n = static_cast<size_t>(outputs()) * n;
  std::memcpy(cur, dy, sizeof(S) * out_n);
  k.times_derivative(output_, cur, act_.back().data(), out_n);
  for (int l = layers() - 1; l >= 0; --l) {
    S* dw = param_grads ? grads_.data() + w_off_[l] : nullptr;
    S* db = param_grads ? grads_.data() + b_off_[l] : nullptr;
    S* prev = l > 0 ? other : dx;
    k.backward(params_.data() + w_off_[l], cur, act_[l].data(), sizes_[l + 1], sizes_[l], n, dw, db, prev);
    if (l > 0) {
      k.times_derivative(hidden_, prev, act_[l].data(), static_cast<size_t>(sizes_[l]) * n);
      std::swap(cur, other);
    }
  }
}

static constexpr uint32_t kMlpMagic = 0x504c4d48;  // "HMLP"

template <class S>
void Mlp<S>::save(sdk::Writer& w) const {
  w.put<uint32_t>(kMlpMagic);
  w.put<uint32_t>(sizeof(S));
  w.put<uint32_t>(static_cast<uint32_t>(sizes_.size()));
  for (int s : sizes_) w.put<uint32_t>(static_cast<uint32_t>(s));
  w.put<uint32_t>(static_cast<uint32_t>(hidden_));
  w.put<uint32_t>(static_cast<uint32_t>(output_));
  put_span(w, params_.data(), params_.size());
}

template <class S>
void Mlp<S>::load(sdk::Reader& r, const std::string& what) {
  if (r.get<uint32_t>() != kMlpMagic) r.fail(what + ": not a network");
  if (r.get<uint32_t>() != sizeof(S)) r.fail(what + ": scalar type differs");
  uint32_t n = r.get<uint32_t>();
  if (n != sizes_.size()) r.fail(what + ": layer count differs");
  for (size_t i = 0; i < n; ++i)
    if (r.get<uint32_t>() != static_cast<uint32_t>(sizes_[i]))
      r.fail(what + ": size[" + std::to_string(i) + "] differs");
  if (r.get<uint32_t>() != static_cast<uint32_t>(hidden_) || r.get<uint32_t>() != static_cast<uint32_t>(output_))
    r.fail(what + ": activations differ");
  std::vector<S> p = r.get_vector<S>(params_.size());
  if (p.size() != params_.size()) r.fail(what + ": parameter count differs");
  params_.assign(p.begin(), p.end());
}

// ---------------------------------------------------------------- losses
template <class S>
S mse_loss(const S* y, const S* t, size_t n, S* dy, S scale) {
  double sum = 0;
  const S k = scale * S(2) / static_cast<S>(n);
  for (size_t i = 0; i < n; ++i) {
    const S e = y[i] - t[i];
    sum += static_cast<double>(e) * e;
    if (dy) dy[i] = k * e;
  }
  return static_cast<S>(sum / static_cast<double>(n));
}

// ---------------------------------------------------------------- Adam
template <class S>
Adam<S>::Adam(size_t n, AdamConfig cfg) : cfg_(cfg), m_(n, S(0)), v_(n, S(0)), p_(n), g_(n) {}

template <class S>
double Adam<S>::step(S* params, const S* grads) {
  const size_t n = m_.size();
  std::copy(params, params + n, p_.data());
  std::copy(grads, grads + n, g_.data());
  const Ops<S>& k = kernels().ops<S>();
  const double norm = std::sqrt(k.sum_squares(g_.data(), n));
  AdamStep<S> a;
  a.gscale = S(1);
  if (cfg_.max_grad_norm > 0 && norm > cfg_.max_grad_norm) a.gscale = static_cast<S>(cfg_.max_grad_norm / (norm + 1e-12));
  ++t_;
  a.b1 = static_cast<S>(cfg_.beta1), a.b2 = static_cast<S>(cfg_.beta2);
  const double bc1 = 1.0 - std::pow(cfg_.beta1, static_cast<double>(t_));
  const double bc2 = 1.0 - std::pow(cfg_.beta2, static_cast<double>(t_));
  a.step = static_cast<S>(cfg_.lr / bc1);
  a.inv_sqrt_bc2 = static_cast<S>(1.0 / std::sqrt(bc2));
  a.eps = static_cast<S>(cfg_.eps);
  a.decay = cfg_.weight_decay > 0 ? static_cast<S>(1.0 - cfg_.lr * cfg_.weight_decay) : S(1);
  k.adam(p_.data(), m_.data(), v_.data(), g_.data(), n, a);
  std::copy(p_.data(), p_.data() + n, params);
  return norm;
}

static constexpr uint32_t kAdamMagic = 0x4d444148;  // "HADM"

template <class S>
void Adam<S>::save(sdk::Writer& w) const {
  w.put<uint32_t>(kAdamMagic);
  w.put<uint32_t>(sizeof(S));
  w.put<uint64_t>(t_);
  put_span(w, m_.data(), m_.size());
  put_span(w, v_.data(), v_.size());
}

template <class S>
void Adam<S>::load(sdk::Reader& r, const std::string& what) {
  if (r.get<uint32_t>() != kAdamMagic) r.fail(what + ": not optimiser state");
  if (r.get<uint32_t>() != sizeof(S)) r.fail(what + ": scalar type differs");
  uint64_t t = r.get<uint64_t>();
  std::vector<S> m = r.get_vector<S>(m_.size()), v = r.get_vector<S>(v_.size());
  if (m.size() != m_.size() || v.size() != v_.size()) r.fail(what + ": moment size differs");
  t_ = t;
  m_.assign(m.begin(), m.end());
  v_.assign(v.begin(), v.end());
}

// ---------------------------------------------------------------- RunningNorm
RunningNorm::RunningNorm(int dim, double clip, double eps)
    : clip_(clip), eps_(eps), mean_(dim, 0.0), var_(dim, 1.0), m2_(dim, 0.0), inv_std_(dim, 1.0) {
  refresh();
}

void RunningNorm::refresh() {
  for (size_t i = 0; i < mean_.size(); ++i) {
    var_[i] = count_ > 0 ? m2_[i] / count_ : 1.0;
    inv_std_[i] = 1.0 / std::sqrt(var_[i] + eps_);
  }
}

template <class T>
void RunningNorm::update(const T* x, int batch) {
  if (batch <= 0) return;
  const int d = dim();
  const double nb = batch;
  for (int i = 0; i < d; ++i) {
    double bm = 0;
    for (int j = 0; j < batch; ++j) bm += static_cast<double>(x[static_cast<size_t>(j) * d + i]);
    bm /= nb;
    double bm2 = 0;
    for (int j = 0; j < batch; ++j) {
      const double e = static_cast<double>(x[static_cast<size_t>(j) * d + i]) - bm;
      bm2 += e * e;
    }
    // Chan et al.: combine (count, mean, M2) with the batch's.
    const double n = count_ + nb;
    const double delta = bm - mean_[i];
    mean_[i] += delta * nb / n;
    m2_[i] += bm2 + delta * delta * count_ * nb / n;
  }
  count_ += nb;
  refresh();
}

template <class T, class U>
void RunningNorm::normalize(const T* x, int batch, U* out) const {
  const int d = dim();
  for (int j = 0; j < batch; ++j)
    for (int i = 0; i < d; ++i) {
      const size_t k = static_cast<size_t>(j) * d + i;
      const double z = (static_cast<double>(x[k]) - mean_[i]) * inv_std_[i];
      out[k] = static_cast<U>(std::clamp(z, -clip_, clip_));
    }
}

static constexpr uint32_t kNormMagic = 0x4d524e48;  // "HNRM"

void RunningNorm::save(sdk::Writer& w) const {
  w.put<uint32_t>(kNormMagic);
  w.put<double>(clip_);
  w.put<double>(eps_);
  w.put<double>(count_);
  w.put_vector(mean_);
  w.put_vector(m2_);
}

void RunningNorm::load(sdk::Reader& r, const std::string& what) {
  if (r.get<uint32_t>() != kNormMagic) r.fail(what + ": not normaliser state");
  double clip = r.get<double>(), eps = r.get<double>(), count = r.get<double>();
  std::vector<double> mean = r.get_vector<double>(mean_.size()), m2 = r.get_vector<double>(m2_.size());
  if (mean.size() != mean_.size() || m2.size() != m2_.size()) r.fail(what + ": dimension differs");
  if (!(count >= 0) || !std::isfinite(count) || !(eps >= 0) || !(clip > 0)) r.fail(what + ": invalid values");
  for (size_t i = 0; i < mean.size(); ++i)
    if (!std::isfinite(mean[i]) || !(m2[i] >= 0) || !std::isfinite(m2[i])) r.fail(what + ": invalid statistics");
  clip_ = clip, eps_ = eps, count_ = count, mean_ = std::move(mean), m2_ = std::move(m2);
  refresh();
}

template void RunningNorm::update<float>(const float*, int);
template void RunningNorm::update<double>(const double*, int);
template void RunningNorm::normalize<float, float>(const float*, int, float*) const;
template void RunningNorm::normalize<double, float>(const double*, int, float*) const;
template void RunningNorm::normalize<double, double>(const double*, int, double*) const;
template void RunningNorm::normalize<float, double>(const float*, int, double*) const;

// ---------------------------------------------------------------- helpers
template <class S>
void polyak(S* target, const S* source, size_t n, S tau) {
  kernels().ops<S>().polyak(target, source, n, tau);
}

template class Mlp<float>;
template class Mlp<double>;
template class Adam<float>;
template class Adam<double>;
template float mse_loss<float>(const float*, const float*, size_t, float*, float);
template double mse_loss<double>(const double*, const double*, size_t, double*, double);
template void polyak<float>(float*, const float*, size_t, float);
template void polyak<double>(double*, const double*, size_t, double);

}  // namespace hilorl::nn
