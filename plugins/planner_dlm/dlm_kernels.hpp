// The DLM's row loops — the code that runs once per theta entry — compiled once per CPU target
// (dlm_kernels.cpp; see hilorl/cpu/dispatch.hpp). dlm_model.cpp keeps the layout and the
// bookkeeping and calls the selected table.
#pragma once

#include <cstddef>
#include <cstdint>

#include "hilorl/cpu/dispatch.hpp"

namespace hilorl::dlm {

// Predicate k of a layer of K: the quarters are AND (a0 a1), OR (a0 + a1 - a0 a1), AND-NOT,
// OR-NOT; atom 1 of the NOT quarters reads 1 - x~.
inline bool and_quarter(uint32_t k, uint32_t K) {
  const uint32_t q = k / (K / 4);
  return q == 0 || q == 2;
}
inline bool negated_atom(uint32_t r, uint32_t K) { return (r & 1u) && (r / 2) >= K / 2; }
inline double combine(bool is_and, double a0, double a1) { return is_and ? a0 * a1 : a0 + a1 - a0 * a1; }

// One sample's noise draw for one layer (see Model::noise_factors).
struct NoiseDraw {
  uint32_t k1 = 0, k2 = 0;  // the hash keys of (seed, sample, layer)
  float a = 0;              // sigma / tau
  uint32_t drop = 0;        // dropout threshold on a 24-bit uniform
  bool wide = false;        // the exponent is formed whole (sigma > 4 tau)
  float inv_tau = 1;
};

// The backward pass through the 2 K atoms of one layer for one sample.
struct BackwardRows {
  const double* g;      // K: d loss / d the layer's outputs
  const double* atoms;  // 2 K
  const double* norm;   // 2 K: the softmax normalisers (negative: the row fell back to noise-free)
  const double* y;      // P = C + 1: the layer's input [x, 1] ...
  const double* ny;     // ... and 1 - that
  const double* e;      // rows of exp(theta / tau), e_stride apart (0: one row of ones)
  size_t e_stride;
  const float* f;       // the noise factors, rows of P
  uint32_t K, P;
  double tau;
  bool wide;
  double* dtheta;       // 2 K rows of P: d loss / d theta, accumulated
  double* gin;          // P: d loss / d the layer's input, accumulated
};

struct Kernels {
  // e = exp((theta - row max) / tau), `rows` rows of P.
  void (*exp_rows)(const double* theta, uint32_t rows, uint32_t P, double tau, double* e);
  // w = softmax(theta / tau) per row.
  void (*softmax_rows)(const double* theta, uint32_t rows, uint32_t P, double tau, double* w);
  // The first index of each row's maximum (the hard choices).
  void (*argmax_rows)(const double* theta, uint32_t rows, uint32_t P, uint32_t* out);
  // The noise factors of `rows` rows of P (theta: the layer's, read under wide noise).
  void (*noise)(const NoiseDraw& d, const double* theta, uint32_t rows, uint32_t P, float* f);
  // The 2 K atoms of a training forward: a_r = sum_p w_rp y_p, w_r = e_r f_r / S_r (norm_r = S_r;
  // a fully dropped row falls back to the noise-free softmax, flagged by norm_r = -S_r).
  void (*train_atoms)(const double* e, size_t e_stride, const float* f, const double* y, const double* ny,
                      uint32_t K, uint32_t P, double* norm, double* atoms);
  void (*backward_rows)(const BackwardRows& b);
  // The K outputs of a soft layer from its softmax weights w (2 K rows of P).
  void (*soft_layer)(const double* w, const double* y, const double* ny, uint32_t K, uint32_t P, double* out);
};

// The table of a target (NULL when it is not built or this CPU does not run it), and the one in
// use (cpu::selected()).
const Kernels* kernels_for(cpu::Target t);
const Kernels& kernels();

}  // namespace hilorl::dlm
