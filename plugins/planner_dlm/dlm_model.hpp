// The nullary Differentiable Logic Machine (Zimmer et al. 2021) with HiLoRL's linear head:
// the model, its hand-written backward pass and the focused-predicate extraction. No ABI here:
// the plugin (plugin.cpp) wraps it, the tests drive it directly (input gradients included).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace hilorl::dlm {

struct Shape {
  uint32_t inputs = 0;   // C: input predicates
  uint32_t options = 0;  // n: one logit per option
  uint32_t depth = 3;    // D logic layers
  uint32_t width = 32;   // K predicates per layer (divisible by 4: AND, OR, AND-NOT, OR-NOT)
  bool residual = false; // concatenate each layer's input to its output
};

// The stochastic training model: w = softmax((theta + sigma G) / temperature), G ~ Gumbel(0, 1)
// per sample and entry, then dropout on w (renormalised).
struct Noise {
  double temperature = 1.0;
  double sigma = 0.0;
  double dropout = 0.0;
};

struct Explanation {
  std::vector<uint32_t> indices;  // focused input predicates P*, ascending
  std::string formula;            // over "p<i>", TRUE, FALSE, NOT, AND, OR and parentheses
  bool exact = true;              // false when the head needed more than max_channels channels
};

class Model {
 public:
  // Size every buffer for this shape; parameters are zero until init().
  void reshape(const Shape& s);
  const Shape& shape() const { return shape_; }
  // theta ~ N(0, 1 / (2 (C_l + 1))) per layer (dlm.md), head W ~ N(0, 1 / H), bias 0.
  void init(uint64_t seed);

  size_t param_count() const { return params_.size(); }
  double* params() { return params_.data(); }
  const double* params() const { return params_.data(); }
  double* grads() { return grads_.data(); }

  // Layout of the flat parameter vector: theta_l is width x 2 x (layer_inputs(l) + 1) from
  // theta_offset(l); the head is options x head_inputs() weights then options biases.
  uint32_t layer_inputs(uint32_t l) const { return cin_[l]; }
  uint32_t head_inputs() const { return head_in_; }
  size_t theta_offset(uint32_t l) const { return theta_off_[l]; }
  size_t head_offset() const { return head_off_; }

  // Training forward: keeps what backward needs (inputs, atoms, normalisers, noise seed).
  void forward_train(uint32_t batch, const double* x, uint64_t seed, const Noise& noise, double* logits);
  // Accumulate d loss / d params into grads() for the last forward_train; dx (batch x inputs,
  // overwritten) receives d loss / d inputs when not null.
  void backward(const double* dlogits, double* dx);
  bool has_train_state() const { return train_batch_ > 0; }
  // Evaluation: the hard circuit (one-hot argmax of theta per atom) ...
  void forward_hard(uint32_t batch, const double* x, double* logits);
  // ... or the noise-free soft model softmax(theta / temperature).
  void forward_soft(uint32_t batch, const double* x, double temperature, double* logits);

  // Keep the noise factors of a training forward for backward when they fit in `bytes`
  // (4 bytes per theta entry per sample); otherwise backward regenerates them.
  void set_noise_cache(double bytes) { noise_cache_bytes_ = bytes; }

  // Focused input predicates of `option` and the formula for "option is the argmax of the hard
  // logits" (see explain.cpp).
  Explanation explain(uint32_t option, uint32_t max_channels) const;

  // The hard choice (argmax of theta) of every atom of layer l, 2 per predicate.
  void hard_choices(uint32_t l, uint32_t* out) const;

 private:
  // The linear head over the last layer's outputs (head_in_ values) into options logits.
  void head(const double* last, double* out) const;
  void reserve(uint32_t batch);
  void noise_factors(uint32_t layer, uint32_t sample, float* f) const;
  // The head inputs of the hard circuit for one input vector x (C + 1 entries).
  void hard_head(const std::vector<std::vector<uint32_t>>& choice, std::vector<double>& x,
                 std::vector<double>& h) const;

  Shape shape_;
  std::vector<uint32_t> cin_;        // C_l, the inputs of layer l (its row length is C_l + 1)
  std::vector<size_t> theta_off_;    // into params
  std::vector<size_t> act_off_;      // into one sample's activations: layer inputs [x, 1], head input
  std::vector<size_t> atom_off_;     // into one sample's atoms / normalisers (2 K per layer)
  uint32_t head_in_ = 0, max_row_ = 0;
  size_t head_off_ = 0, act_stride_ = 0, atom_stride_ = 0;
  std::vector<double> params_, grads_;

  // Training state of the last forward_train.
  uint32_t train_batch_ = 0, capacity_ = 0;
  uint64_t train_seed_ = 0;
  Noise train_noise_;
  std::vector<double> act_, atoms_, norm_;  // per sample
  std::vector<double> expt_;                // exp((theta - row max) / tau), all layers
  std::vector<float> noise_cache_;          // per sample: the noise factors, laid out like theta
  double noise_cache_bytes_ = 32.0 * 1024 * 1024;
  bool cached_ = false;
  // Scratch.
  std::vector<float> f_;
  std::vector<double> neg_, g_, gin_, soft_, ones_;
  static constexpr double kMaxFactorised = 4.0;
  bool wide_noise() const { return train_noise_.sigma > kMaxFactorised * train_noise_.temperature; }
  std::vector<uint32_t> choice_;
  // Theta as of the last hard choices / soft weights (see theta_unchanged).
  std::vector<double> hard_theta_, soft_theta_;
  double soft_tau_ = 0;
  bool theta_unchanged(std::vector<double>& snapshot) const;
};

}  // namespace hilorl::dlm
