// hilorl::nn — a small neural-network module for the runtime and its plugins (static, ABI-free).
//
// Layout: a batch is a contiguous array of `batch` samples, sample j at data + j * dim. That is a
// row-major batch x dim array (what the C ABI passes) and, equally, a column-major dim x batch
// Eigen matrix (what the code computes with: Y = W X + b).
//
// Parameters and gradients of a network live in ONE flat contiguous buffer each, so an optimiser,
// Polyak averaging and a serialiser treat a network as a plain vector. Per layer l, in order:
// W_l (out x in, column-major) then b_l (out).
//
//   nn::Mlp<float> net({obs, 256, 256, act}, nn::Activation::relu, nn::Activation::tanh);
//   nn::Rng rng(seed);  net.init(rng);
//   nn::Adam<float> opt(net.size(), {.lr = 1e-3f});
//   const float* y = net.forward(x, batch);          // act x batch, valid until the next forward
//   float loss = nn::mse_loss(y, target, n, dy);     // dy = dloss/dy
//   net.zero_grad();  net.backward(dy, nullptr);     // accumulates into net.grads()
//   opt.step(net.params(), net.grads());
//
// Workspaces are sized for the largest batch seen so far: after the first call at the largest
// batch, forward / backward / step allocate nothing. float is for speed, double for gradient
// checks; both are instantiated in the library.
#ifndef HILORL_NN_NN_HPP
#define HILORL_NN_NN_HPP

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/StdVector>

#include "hilorl/cpp/serial.hpp"

namespace hilorl::nn {

// ---------------------------------------------------------------- randomness
// xoshiro256** seeded through splitmix64, with our own uniform / normal so that numbers are the
// same on every platform (std::*_distribution is not). The whole state is `s`.
class Rng {
 public:
  explicit Rng(uint64_t seed = 0) { seed_with(seed); }
  void seed_with(uint64_t seed);
  uint64_t next();
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  double normal();                                                           // N(0, 1)
  uint64_t below(uint64_t n);                                                // [0, n), unbiased
  uint64_t s[4];
};

// Buffers aligned to Eigen's widest packet: element-wise kernels then split a buffer into scalar
// head / vector body at the same place every time, so results do not depend on where malloc
// put the buffer (bit-identical runs and save / load replays).
template <class S>
using AlignedVector = std::vector<S, Eigen::aligned_allocator<S>>;

// ---------------------------------------------------------------- layers and networks
enum class Activation : uint32_t { identity = 0, relu = 1, tanh = 2 };
Activation activation_from_string(const std::string& name);  // "identity" | "relu" | "tanh"
const char* to_string(Activation a);

// A multilayer perceptron: sizes = {in, h1, ..., out}; `hidden` after every layer but the last,
// `output` after the last. A single dense layer is Mlp({in, out}, any, act).
template <class S>
class Mlp {
 public:
  using Mat = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
  using MapM = Eigen::Map<Mat>;
  using MapV = Eigen::Map<Eigen::Matrix<S, Eigen::Dynamic, 1>>;

  Mlp() = default;
  Mlp(std::vector<int> sizes, Activation hidden, Activation output);
  Mlp(const Mlp&);
  Mlp& operator=(const Mlp&);

  int inputs() const { return sizes_.front(); }
  int outputs() const { return sizes_.back(); }
  int layers() const { return static_cast<int>(sizes_.size()) - 1; }
  const std::vector<int>& sizes() const { return sizes_; }
  Activation hidden_activation() const { return hidden_; }
  Activation output_activation() const { return output_; }

  // Flat parameter / gradient buffers (size() entries each).
  size_t size() const { return params_.size(); }
  S* params() { return params_.data(); }
  const S* params() const { return params_.data(); }
  S* grads() { return grads_.data(); }
  const S* grads() const { return grads_.data(); }
  // Views of layer l's weights (out x in) and bias (out) inside the flat buffers.
  MapM weight(int l) { return MapM(params_.data() + w_off_[l], sizes_[l + 1], sizes_[l]); }
  MapV bias(int l) { return MapV(params_.data() + b_off_[l], sizes_[l + 1]); }
  MapM weight_grad(int l) { return MapM(grads_.data() + w_off_[l], sizes_[l + 1], sizes_[l]); }
  MapV bias_grad(int l) { return MapV(grads_.data() + b_off_[l], sizes_[l + 1]); }

  // PyTorch's default init: W, b ~ U(-1/sqrt(fan_in), 1/sqrt(fan_in)); the last layer's range is
  // scaled by `last_scale` (small output layers help DDPG / PPO start near zero).
  void init(Rng& rng, double last_scale = 1.0);
  void zero_grad();
  // Make room for batches up to `batch` now (otherwise it happens on first use).
  void reserve(int batch);

  // y = net(x) for `batch` samples (x: inputs() x batch). The input is copied, so the caller's
  // buffer may change before backward. Returns outputs() x batch, valid until the next forward.
  const S* forward(const S* x, int batch);
  // Back-propagate dy (outputs() x batch, for the batch of the last forward).
  // Parameter gradients are ADDED to grads() when `param_grads`; dx (inputs() x batch), when not
  // NULL, receives dloss/dx (overwritten). Skipping what is not needed saves the products.
  void backward(const S* dy, S* dx, bool param_grads = true);
  int batch() const { return batch_; }
  const S* output() const { return act_.back().data(); }

  // Parameters only (shape header + values). load() requires the same shape and leaves the
  // network unchanged on failure (HLR_ERR_CORRUPT naming `what`).
  void save(sdk::Writer& w) const;
  void load(sdk::Reader& r, const std::string& what);

 private:
  void layout();
  std::vector<int> sizes_;
  Activation hidden_ = Activation::relu, output_ = Activation::identity;
  std::vector<size_t> w_off_, b_off_;
  AlignedVector<S> params_, grads_;
  int capacity_ = 0, batch_ = 0;
  std::vector<Mat> act_;     // act_[0] = input copy, act_[l+1] = output of layer l
  Mat delta_a_, delta_b_;    // ping-pong buffers for dloss/dz
  std::vector<int> nz_index_;  // batch-1 forward: the input's non-zero entries
  std::vector<S> nz_value_;
};

// ---------------------------------------------------------------- losses
// Mean squared error over n values: mean((y - t)^2); dy (may be NULL) = 2 (y - t) / n, times
// `scale` (e.g. to add two losses' gradients with weights).
template <class S>
S mse_loss(const S* y, const S* t, size_t n, S* dy, S scale = S(1));

// ---------------------------------------------------------------- optimiser
struct AdamConfig {
  double lr = 1e-3;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double eps = 1e-8;
  double weight_decay = 0;   // decoupled (AdamW): p -= lr * wd * p
  double max_grad_norm = 0;  // > 0: rescale the gradient to at most this global L2 norm
};

template <class S>
class Adam {
 public:
  Adam() = default;
  Adam(size_t n, AdamConfig cfg);
  // One step on n = size() parameters with their gradients (not modified). Returns the
  // gradient's L2 norm before clipping.
  double step(S* params, const S* grads);
  size_t size() const { return m_.size(); }
  uint64_t steps() const { return t_; }
  AdamConfig& config() { return cfg_; }
  const AdamConfig& config() const { return cfg_; }
  // Moments and step count (the hyper-parameters belong to the owner's config).
  void save(sdk::Writer& w) const;
  void load(sdk::Reader& r, const std::string& what);

 private:
  AdamConfig cfg_;
  AlignedVector<S> m_, v_;
  // The step works on aligned copies of the caller's parameters and gradients: vectorised code
  // peels up to the first aligned element and computes those in scalar code, so on the caller's
  // buffers (heap blocks are only 16-byte aligned) the numbers would depend on where they lie.
  AlignedVector<S> p_, g_;
  uint64_t t_ = 0;
};

// ---------------------------------------------------------------- normaliser
// Running mean / variance per feature (Chan et al.'s parallel update, in double), and
// normalise(x) = clip((x - mean) / sqrt(var + eps), -clip, clip). Before any data: mean 0, var 1.
class RunningNorm {
 public:
  RunningNorm() = default;
  RunningNorm(int dim, double clip = 5.0, double eps = 1e-8);
  int dim() const { return static_cast<int>(mean_.size()); }
  // Add `batch` samples (x: dim x batch).
  template <class T>
  void update(const T* x, int batch);
  template <class T, class U>
  void normalize(const T* x, int batch, U* out) const;
  double count() const { return count_; }
  const std::vector<double>& mean() const { return mean_; }
  const std::vector<double>& var() const { return var_; }  // population variance
  void save(sdk::Writer& w) const;
  void load(sdk::Reader& r, const std::string& what);

 private:
  void refresh();
  double clip_ = 5.0, eps_ = 1e-8, count_ = 0;
  std::vector<double> mean_, var_, m2_, inv_std_;
};

// ---------------------------------------------------------------- small helpers
// target = (1 - tau) target + tau source, element-wise over n values.
template <class S>
void polyak(S* target, const S* source, size_t n, S tau);

extern template class Mlp<float>;
extern template class Mlp<double>;
extern template class Adam<float>;
extern template class Adam<double>;

}  // namespace hilorl::nn

#endif
