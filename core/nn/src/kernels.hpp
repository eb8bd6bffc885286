// The numeric kernels of hilorl::nn (dense layers, Adam, Polyak), compiled once per CPU target
// (kernels.cpp; see hilorl/cpu/dispatch.hpp). nn.cpp keeps the bookkeeping and calls the
// selected table. Buffers are column-major like the rest of the module: a batch of n samples
// of dimension d is a d x n matrix.
#ifndef HILORL_NN_KERNELS_HPP
#define HILORL_NN_KERNELS_HPP

#include <cstddef>
#include <type_traits>

#include "hilorl/cpu/dispatch.hpp"
#include "hilorl/nn/nn.hpp"

namespace hilorl::nn {

// Adam's per-step constants (see Adam<S>::step).
template <class S>
struct AdamStep {
  S decay;         // multiplies p first (decoupled weight decay); 1 for none
  S b1, b2;
  S gscale;        // gradient clipping factor; 1 for none
  S step;          // lr / (1 - beta1^t)
  S inv_sqrt_bc2;  // 1 / sqrt(1 - beta2^t)
  S eps;
};

template <class S>
struct Ops {
  // y = act(W x + b): W rows x cols, x cols x batch, y rows x batch. At batch 1 the columns whose
  // input is 0 are skipped (nz_index / nz_value: scratch for cols entries).
  void (*forward)(const S* w, const S* b, int rows, int cols, const S* x, int batch, Activation act, S* y,
                  int* nz_index, S* nz_value);
  // d *= f'(z) over n values, with f' written in terms of the output y = f(z).
  void (*times_derivative)(Activation act, S* d, const S* y, size_t n);
  // For dz (rows x n) at the layer's input x (cols x n): dw += dz x^T and db += rowsum(dz) when
  // dw is not NULL; dx = W^T dz (cols x n) when dx is not NULL.
  void (*backward)(const S* w, const S* dz, const S* x, int rows, int cols, int n, S* dw, S* db, S* dx);
  // sum of g^2 in double; then one Adam update of p, m, v (64-byte aligned, n values).
  double (*sum_squares)(const S* g, size_t n);
  void (*adam)(S* p, S* m, S* v, const S* g, size_t n, const AdamStep<S>& k);
  // t = (1 - tau) t + tau s
  void (*polyak)(S* t, const S* s, size_t n, S tau);
};

struct Kernels {
  Ops<float> f32;
  Ops<double> f64;
  template <class S>
  const Ops<S>& ops() const {
    if constexpr (std::is_same_v<S, float>) return f32;
    else return f64;
  }
};

// The table of a target (NULL when it is not built or this CPU does not run it), and the one in
// use (cpu::selected()).
const Kernels* kernels_for(cpu::Target t);
const Kernels& kernels();

}  // namespace hilorl::nn

#endif
